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

import numpy as np  # noqa: E402

from anywherevla.eval.timing import latency_stats  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--out", default="outputs/bench_mapping.json")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})

    from anywherevla.navigation.mapping.grids import NavigationGrids
    from anywherevla.navigation.mapping.semantic_map import SemanticFrame, SemanticMap, _ClassPoints
    from anywherevla.perception.detection import Detection
    from anywherevla.sim.simulator import HermesBotSimulation
    from anywherevla.sim.world import parse_world

    # A room with five objects on two tables in front of the robot: five detections a frame.
    world = parse_world(
        {
            "name": "bench",
            "rooms": [{"name": "r", "min": [0, 0], "max": [10, 8]}],
            "furniture": [
                {"name": "t1", "type": "table", "center": [4.0, 3.3], "size_m": [1.2, 0.8, 0.75]},
                {"name": "t2", "type": "table", "center": [4.0, 4.7], "size_m": [1.2, 0.8, 0.75]},
            ],
            "objects": [
                {"class": "bottle", "on": "t1", "offset_m": [-0.3, 0.0]},
                {"class": "cup", "on": "t1", "offset_m": [0.3, 0.1]},
                {"class": "can", "on": "t2", "offset_m": [-0.3, 0.0]},
                {"class": "bowl", "on": "t2", "offset_m": [0.3, 0.0]},
                {"class": "box", "on": "t2", "offset_m": [0.0, 0.2]},
            ],
            "robot": {"start": {"xy": [2.0, 4.0], "yaw_deg": 0}},
        }
    )
    sim = HermesBotSimulation(world)
    camera = sim.nav_frame()
    scan = sim.scan()
    instances = sim.last_nav_instances
    detections = []
    for k in range(1, len(world.objects) + 1):
        ys, xs = np.nonzero(instances == k)
        if len(xs):
            detections.append(
                Detection(world.objects[k - 1].cls, 0.8, (xs.min(), ys.min(), xs.max() + 1.0, ys.max() + 1.0))
            )
    frame = SemanticFrame.from_sensors(scan, camera, detections, sim.true_pose())
    results = {}

    semantic = SemanticMap()
    semantic.config.aggregation_period_s = 1e9  # time the frame update alone
    semantic.update(frame)
    samples = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        semantic.update(frame)
        samples.append(time.perf_counter() - t)
    results["semantic_frame_update"] = {
        **latency_stats(samples),
        "scan_points": len(scan),
        "detections": len(detections),
        "target_ms": 10,
    }

    # 25 000 stored points of one class: ten objects seen over many frames, 2 cm sensor noise.
    rng = np.random.default_rng(0)
    centers = rng.uniform([0, 0, 0.7], [10, 8, 1.0], size=(10, 3))
    store = _ClassPoints(25_000)
    for frame_id in range(1250):
        c = centers[frame_id % 10]
        store.add(
            c + rng.normal(0, [0.02, 0.02, 0.06], size=(20, 3)), rng.uniform(0, 6.28), 0.8, frame_id * 0.1, frame_id
        )
    samples = []
    for _ in range(max(10, args.repeats // 5)):
        semantic_25k = SemanticMap()
        semantic_25k._points["bottle"] = store
        semantic_25k._dirty = True
        t = time.perf_counter()
        found = semantic_25k.aggregate()
        samples.append(time.perf_counter() - t)
    results["aggregation_25k_points_one_class"] = {
        **latency_stats(samples),
        "objects_found": len(found),
        "target_ms": 50,
    }

    grids = NavigationGrids()
    lidar_to_world = sim.true_pose().as_matrix() @ scan.lidar_to_base
    grids.update_scan(scan, lidar_to_world)
    samples = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        grids.update_scan(scan, lidar_to_world)
        samples.append(time.perf_counter() - t)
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
