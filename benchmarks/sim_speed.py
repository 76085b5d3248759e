"""Speed of the simulator on one core: LiDAR scan, camera frames and simulated driving.

    python benchmarks/sim_speed.py [--world apartment] [--repeats 30] [--out outputs/bench_sim.json]

Targets: a LiDAR scan <= 10 ms, a 640x480 RGB frame <= 40 ms, one simulated second of driving with
10 scans and 2 navigation frames <= 0.5 s of wall time.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "TBB_NUM_THREADS"):
    os.environ.setdefault(var, "1")


from anywherevla.eval.scenes import lidar_scan_samples  # noqa: E402
from anywherevla.eval.timing import latency_stats  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--world", default="apartment")
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--out", default="outputs/bench_sim.json")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})  # one core

    from anywherevla.sim.simulator import HermesBotSimulation
    from anywherevla.sim.world import load_world

    sim = HermesBotSimulation(load_world(args.world))
    sim.render("wrist")  # create the GL context outside the timings
    results: dict[str, dict] = {}

    samples, scan = lidar_scan_samples(sim, args.repeats)
    results["lidar_scan"] = {**latency_stats(samples), "points": len(scan), "target_ms": 10}

    for camera in ("wrist", "base", "third_person", "nav"):
        samples = []
        for _ in range(args.repeats):
            t = time.perf_counter()
            sim.render(camera)
            samples.append(time.perf_counter() - t)
        results[f"rgb_640x480_{camera}"] = {**latency_stats(samples), "target_ms": 40}

    samples = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        sim.nav_frame()
        samples.append(time.perf_counter() - t)
    results["nav_rgbd_frame"] = latency_stats(samples)

    samples = []
    for k in range(max(5, args.repeats // 3)):
        sim.reset()
        t = time.perf_counter()
        for step in range(10):  # 1 simulated second: 10 scans, 2 navigation frames
            sim.set_base_velocity(0.3, 0.4 if k % 2 else -0.4)
            sim.step(0.1)
            sim.scan()
            if step % 5 == 4:
                sim.nav_frame()
        samples.append(time.perf_counter() - t)
    results["sim_second_driving_10_scans_2_nav_frames"] = {**latency_stats(samples), "target_ms": 500}

    samples = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        sim.step(1.0)
        samples.append(time.perf_counter() - t)
    results["sim_second_physics_only"] = latency_stats(samples)
    sim.close()

    print(f"{'benchmark':<44}{'median ms':>10}{'p95 ms':>10}{'target ms':>11}")
    for name, r in results.items():
        print(f"{name:<44}{r['median_ms']:>10}{r['p95_ms']:>10}{r.get('target_ms', ''):>11}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"world": args.world, "cores": 1, "results": results}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
