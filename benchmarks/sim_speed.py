"""Speed of the simulator on one core: the mission's loop against the simulated clock, and its parts.

    python benchmarks/sim_speed.py [--world apartment] [--repeats 30] [--mission-runs 3] [--mission-seconds 30]
                                   [--out outputs/bench_sim.json]

The headline is the mission's real-time factor: simulated seconds per wall second of the loop the mission
runs while it explores (robot side and simulator together, at the mission's rates: a LiDAR scan and a
navigation RGB-D frame with detections every 0.1 s), median and slow end (5th percentile) over
``--mission-runs`` runs, with the CPU-time factor beside it (what a core of its own would give on a shared
machine). Then the parts: a LiDAR scan, a 640x480 RGB frame per camera, the navigation frame as the
simulated detector uses it (depth and instances) and with its RGB image read, and one simulated second of
physics alone.

Targets: the mission at least 3x faster than real time, a LiDAR scan <= 10 ms, a 640x480 RGB frame <= 40 ms.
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


from anywherevla.eval.mission_speed import mission_speed  # noqa: E402
from anywherevla.eval.scenes import lidar_scan_samples  # noqa: E402
from anywherevla.eval.timing import latency_stats  # noqa: E402

MISSION_TARGET_REAL_TIME_FACTOR = 3.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--world", default="apartment")
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--mission-runs", type=int, default=3)
    parser.add_argument("--mission-seconds", type=float, default=30.0)
    parser.add_argument("--out", default="outputs/bench_sim.json")
    args = parser.parse_args()
    if args.repeats < 1 or args.mission_runs < 1 or not args.mission_seconds > 0:
        parser.error("--repeats and --mission-runs must be >= 1 and --mission-seconds > 0")
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})  # one core

    mission = mission_speed(args.mission_runs, args.world, args.mission_seconds)

    from anywherevla.sim.detector import SimulatedDetector
    from anywherevla.sim.simulator import HermesBotSimulation
    from anywherevla.sim.world import load_world

    sim = HermesBotSimulation(load_world(args.world))
    detector = SimulatedDetector(sim)
    sim.render("wrist")  # create the GL context outside the timings
    results: dict[str, dict] = {}

    def timed(fn) -> list[float]:
        samples = []
        for _ in range(args.repeats):
            t = time.perf_counter()
            fn()
            samples.append(time.perf_counter() - t)
        return samples

    samples, scan = lidar_scan_samples(sim, args.repeats)
    results["lidar_scan"] = {**latency_stats(samples), "points": len(scan), "target_ms": 10}
    for camera in ("wrist", "base", "third_person", "nav"):
        results[f"rgb_640x480_{camera}"] = {**latency_stats(timed(lambda c=camera: sim.render(c))), "target_ms": 40}
    results["nav_frame_depth_instances_detect"] = latency_stats(
        timed(lambda: detector.detect_frame(sim.nav_frame(), ["bottle", "cup"]))
    )
    results["nav_frame_rgbd_read"] = latency_stats(timed(lambda: sim.nav_frame().rgb))
    results["sim_second_physics_only"] = latency_stats(timed(lambda: sim.step(1.0)))
    sim.close()

    print(
        f"mission loop in {args.world}, {args.mission_seconds:g} simulated s x {args.mission_runs}: real-time factor "
        f"median {mission['real_time_factor_median']} (slow end {mission['real_time_factor_p95']}; CPU time "
        f"{mission['cpu_real_time_factor_median']}), target >= {MISSION_TARGET_REAL_TIME_FACTOR:g}; per simulated s: "
        f"robot side {mission['robot_side_ms_per_sim_s']} ms, simulator {mission['simulator_ms_per_sim_s']} ms"
    )
    print(f"{'benchmark':<44}{'median ms':>10}{'p95 ms':>10}{'target ms':>11}")
    for name, r in results.items():
        print(f"{name:<44}{r['median_ms']:>10}{r['p95_ms']:>10}{r.get('target_ms', ''):>11}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    report = {
        "world": args.world,
        "cores": 1,
        "mission": {**mission, "target_real_time_factor": MISSION_TARGET_REAL_TIME_FACTOR},
        "results": results,
    }
    out.write_text(json.dumps(report, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
