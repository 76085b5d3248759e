"""Speed of the motion stack on a lab-sized map, on one core.

    python benchmarks/motion_speed.py [--world lab] [--repeats 50] [--out outputs/bench_motion.json]

The occupancy grid is drawn from the world file's geometry (walls, furniture) at 0.08 m, known inside
the rooms and unknown around, on a lattice as large as the mapping grids grow to (the LiDAR's 12 m
clearing range plus the 4 m growth margin on every side), so the costmap's crop is measured too.

Targets (the paper runs every module at 10 Hz or more): a global plan across the map <= 30 ms median; a follower
step <= 1 ms median. Reported as well: the costmap build, the distance field from the start (one
Dijkstra, what the explorer's frontier checks cost), the path lengths to 15 candidates from it, and
the navigator's sensing per control cycle (costmap; with a person walking, its timed keep-out too).
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path
from types import SimpleNamespace

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402

from anywherevla.eval.scenes import across_map, cold_plan_samples, follower_samples, world_snapshot  # noqa: E402
from anywherevla.eval.timing import latency_stats, timed  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--world", default="lab")
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--out", default="outputs/bench_motion.json")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})

    from anywherevla.navigation.motion import Costmap, GlobalPlanner
    from anywherevla.navigation.motion.moving_obstacles import KeepOut
    from anywherevla.navigation.motion.navigator import NavigationRun, Navigator
    from anywherevla.robots.interface import Pose2D
    from anywherevla.sim.world import load_world

    world = load_world(args.world)
    snap = world_snapshot(world)
    planner = GlobalPlanner()
    results: dict[str, dict] = {}

    samples, costmap = timed(lambda: Costmap.from_snapshot(snap, include_xy=world.robot.xy), args.repeats)
    results["costmap_build"] = {
        **latency_stats(samples),
        "grid_cells": int(snap.occupancy.size),
        "costmap_cells": int(costmap.cost.size),
    }

    start, goal = across_map(costmap, world)
    samples, plan = cold_plan_samples(costmap, start, goal, args.repeats)
    if not plan.ok:
        raise SystemExit(f"benchmark set-up: no plan across the map ({plan.reason})")
    results["global_plan_across_map"] = {
        **latency_stats(samples),
        "target_ms": 30,
        "path_length_m": round(plan.length_m, 2),
        "straight_line_m": round(float(np.linalg.norm(goal - start)), 2),
    }
    samples, _ = timed(lambda: planner.plan(costmap, start, goal), args.repeats)
    results["global_plan_same_costmap"] = latency_stats(samples)

    def cold_field():
        return GlobalPlanner().distance_field(costmap, start)

    samples, field = timed(cold_field, args.repeats)
    results["distance_field_from_start"] = latency_stats(samples)
    xy = costmap.cell_to_world(np.argwhere(~costmap.lethal & costmap.known))  # free cells
    rng = np.random.default_rng(0)
    candidates = xy[rng.choice(len(xy), size=15, replace=False)]
    samples, lengths = timed(lambda: field.path_lengths_m(candidates), args.repeats)
    results["path_lengths_15_candidates"] = {**latency_stats(samples), "reachable": int(np.isfinite(lengths).sum())}

    path = plan.path
    samples = follower_samples(path, costmap, args.repeats // 10)
    results["follower_step"] = {**latency_stats(samples), "target_ms": 1, "path_points": len(path)}

    # the navigator's sensing per control cycle: costmap, and with a person walking the north corridor
    # (lab's walker) its timed keep-out (turn at the wall, deadlines, two timing searches)
    robot = SimpleNamespace(clock=SimpleNamespace(now=lambda: 0.0))
    mapper = SimpleNamespace(snapshot=lambda: snap, step=lambda: True, pose=Pose2D(7.0, 9.4, math.pi / 2))
    navigator = Navigator(robot, mapper)
    walker = KeepOut(np.array([3.0, 11.0]), np.array([9.0, 11.0]), 0.55, 0.8, np.array([3.0, 11.0]), 0.2)
    for name, keep_outs in (("navigator_sense", []), ("navigator_sense_one_walker", [walker])):
        navigator.track_moving_obstacles = lambda snapshot, keep_outs=keep_outs: list(keep_outs)
        run = NavigationRun(navigator, np.array([4.0, 13.0]), None, 60.0)
        samples, _ = timed(run.sense, args.repeats)
        results[name] = {**latency_stats(samples), "target_ms": 100}

    print(
        f"world {world.name}: {snap.shape[1]} x {snap.shape[0]} grid, costmap {costmap.shape[1]} x {costmap.shape[0]}"
    )
    print(f"{'benchmark':<30}{'median ms':>11}{'p95 ms':>10}{'target ms':>11}")
    for name, r in results.items():
        print(f"{name:<30}{r['median_ms']:>11}{r['p95_ms']:>10}{r.get('target_ms', ''):>11}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"cores": 1, "world": world.name, "results": results}, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
