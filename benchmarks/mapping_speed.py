"""Speed of the semantic map and the grids on one core.

    python benchmarks/mapping_speed.py [--repeats 50] [--out outputs/bench_mapping.json]

Targets (the paper's semantic map: 45 ms on a Jetson Orin NX): a frame update with a full VLP-16 scan
and 5 detections <= 10 ms median; aggregation over 25 000 points of a class <= 50 ms; a grid update
per scan <= 5 ms.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

from anywherevla.eval.scenes import (  # noqa: E402
    aggregation_samples,
    aggregation_store,
    grid_update_samples,
    mapping_scene,
    semantic_update_samples,
)
from anywherevla.eval.timing import latency_stats  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--out", default="outputs/bench_mapping.json")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})

    from anywherevla.navigation.mapping.grids import NavigationGrids

    sim, _, frame, scan, camera, detections = mapping_scene()
    results = {}

    samples = semantic_update_samples(frame, args.repeats)
    results["semantic_frame_update"] = {
        **latency_stats(samples),
        "scan_points": len(scan),
        "detections": len(detections),
        "target_ms": 10,
    }

    # 25 000 stored points of one class: ten objects seen over many frames, 2 cm sensor noise.
    samples, found = aggregation_samples(aggregation_store(25_000), max(10, args.repeats // 5))
    results["aggregation_25k_points_one_class"] = {
        **latency_stats(samples),
        "objects_found": len(found),
        "target_ms": 50,
    }

    grids = NavigationGrids()
    lidar_to_world = sim.true_pose().as_matrix() @ scan.lidar_to_base
    samples = grid_update_samples(scan, lidar_to_world, args.repeats, grids)
    results["grid_update_per_scan"] = {**latency_stats(samples), "target_ms": 5}
    samples = []
    camera_to_world = sim.true_pose().as_matrix() @ camera.camera_to_base
    for _ in range(args.repeats):
        t = time.perf_counter()
        grids.update_camera(camera_to_world)
        samples.append(time.perf_counter() - t)
    results["coverage_update_per_camera_frame"] = latency_stats(samples)
    sim.close()

    print(f"{'benchmark':<36}{'median ms':>10}{'p95 ms':>10}{'target ms':>11}")
    for name, r in results.items():
        print(f"{name:<36}{r['median_ms']:>10}{r['p95_ms']:>10}{r.get('target_ms', ''):>11}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"cores": 1, "results": results}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
