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
import time
from pathlib import Path

import numpy as np

from anywherevla.eval.timing import latency_stats  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--out", default="outputs/bench_frontiers.json")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    from anywherevla.navigation.exploration.frontiers import FrontierConfig, select_frontier_goal
    from anywherevla.navigation.mapping.grids import FREE, OCCUPIED, GridSnapshot
    from anywherevla.navigation.motion.costmap import Costmap
    from anywherevla.navigation.motion.planner import GlobalPlanner
    from anywherevla.sim.ground_truth import floor_grid
    from anywherevla.sim.world import load_world

    world = load_world("lab")
    floor, centers = floor_grid(world, 0.08)
    occupancy = np.where(floor, FREE, OCCUPIED).astype(np.int8)
    seen = (centers[..., 1] < 12.0) & (centers[..., 0] < 14.0)  # workshop and north corridor
    lo = world.bounds()[0]
    grid = GridSnapshot(occupancy, np.full(floor.shape, 0.5, np.float32), seen, (float(lo[0]), float(lo[1])), 0.08)
    robot = np.array(world.robot.xy)
    config = FrontierConfig(exploration_radius_m=10.0)
    planner = GlobalPlanner()
    results = {}
    samples = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        selection = select_frontier_goal(grid, robot, robot, config)
        samples.append(time.perf_counter() - t)
    results["frontier_selection_no_path_check"] = {
        **latency_stats(samples),
        "candidates": len(selection.candidates),
        "target_ms": 20,
    }
    samples = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        costmap = Costmap.from_snapshot(grid, include_xy=robot)
        field = planner.distance_field(costmap, robot)
        selection = select_frontier_goal(grid, robot, robot, config, path_check=field.reachable)
        samples.append(time.perf_counter() - t)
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
