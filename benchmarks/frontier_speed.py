"""Speed of frontier goal selection (Algorithm 2) on a lab-sized map, one core.

    python benchmarks/frontier_speed.py [--repeats 30] [--out outputs/bench_frontiers.json]

Targets: <= 20 ms without path checks, <= 60 ms with them (15 candidates, one Dijkstra distance field).
The map is the `lab` world's floor plan; the camera has seen the workshop and the north corridor, so
frontiers run along the doors and the unseen rooms.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

from anywherevla.eval.scenes import frontier_selection_samples, lab_frontier_grid
from anywherevla.eval.timing import latency_stats


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--out", default="outputs/bench_frontiers.json")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    grid, robot, config = lab_frontier_grid()
    results = {}
    samples, selection = frontier_selection_samples(grid, robot, config, args.repeats, path_checks=False)
    results["frontier_selection_no_path_check"] = {
        **latency_stats(samples),
        "candidates": len(selection.candidates),
        "target_ms": 20,
    }
    samples, selection = frontier_selection_samples(grid, robot, config, args.repeats, path_checks=True)
    results["frontier_selection_with_path_checks"] = {
        **latency_stats(samples),
        "candidates": len(selection.candidates),
        "target_ms": 60,
    }
    print(f"{'benchmark':<40}{'median ms':>10}{'p95 ms':>10}{'candidates':>11}{'target ms':>10}")
    for name, r in results.items():
        print(f"{name:<40}{r['median_ms']:>10}{r['p95_ms']:>10}{r['candidates']:>11}{r['target_ms']:>10}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"world": "lab", "cores": 1, "results": results}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
