"""Speed of the motion stack on a lab-sized map, on one core.

    python benchmarks/motion_speed.py [--world lab] [--repeats 50] [--out outputs/bench_motion.json]

The occupancy grid is drawn from the world file's geometry (walls, furniture) at 0.08 m, known inside
the rooms and unknown around, on a lattice as large as the mapping grids grow to (the LiDAR's 12 m
clearing range plus the 4 m growth margin on every side), so the costmap's crop is measured too.

Targets (DESIGN.md: every module >= 10 Hz): a global plan across the map <= 30 ms median; a follower
step <= 1 ms median. Reported as well: the costmap build, the distance field from the start (one
Dijkstra, what the explorer's frontier checks cost), and the path lengths to 15 candidates from it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402

from anywherevla.eval.timing import latency_stats  # noqa: E402

# The mapping grids' extent beyond what the robot has seen: clearing range + growth margin (grids.py).
GRID_PADDING_M = 12.0 + 4.0


def timed(fn, repeats: int) -> tuple[list[float], object]:
    out = fn()  # warm-up
    samples = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        samples.append(time.perf_counter() - t)
    return samples, out


def world_snapshot(world, resolution_m: float = 0.08):
    """A GridSnapshot of the world file: walls and furniture occupied, rooms free, the rest unknown."""
    from anywherevla.navigation.mapping.grids import FREE, OCCUPIED, UNKNOWN, GridSnapshot

    lo, hi = world.bounds()
    lo, hi = lo - GRID_PADDING_M, hi + GRID_PADDING_M
    shape = tuple(np.ceil((hi - lo) / resolution_m).astype(int)[::-1])
    ys, xs = (np.indices(shape) + 0.5) * resolution_m
    xs, ys = xs + lo[0], ys + lo[1]
    occupancy = np.full(shape, UNKNOWN, dtype=np.int8)
    for room in world.rooms:
        inside = (xs >= room.min[0]) & (xs <= room.max[0]) & (ys >= room.min[1]) & (ys <= room.max[1])
        occupancy[inside] = FREE
    for wall in world.walls():
        c, h = wall.box()
        occupancy[(np.abs(xs - c[0]) <= h[0] + resolution_m / 2) & (np.abs(ys - c[1]) <= h[1] + resolution_m / 2)] = (
            OCCUPIED
        )
    for f in world.furniture:
        yaw = math.radians(f.yaw_deg)
        lx = (xs - f.center[0]) * math.cos(yaw) + (ys - f.center[1]) * math.sin(yaw)
        ly = -(xs - f.center[0]) * math.sin(yaw) + (ys - f.center[1]) * math.cos(yaw)
        occupancy[(np.abs(lx) <= f.size_m[0] / 2) & (np.abs(ly) <= f.size_m[1] / 2)] = OCCUPIED
    probability = np.where(occupancy == OCCUPIED, 0.9, np.where(occupancy == FREE, 0.2, 0.5)).astype(np.float32)
    return GridSnapshot(occupancy, probability, np.zeros(shape, bool), (float(lo[0]), float(lo[1])), resolution_m)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--world", default="lab")
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--out", default="outputs/bench_motion.json")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})

    from anywherevla.navigation.motion import Costmap, GlobalPlanner, RegulatedPurePursuit
    from anywherevla.robots.interface import Pose2D
    from anywherevla.sim.world import load_world

    world = load_world(args.world)
    snap = world_snapshot(world)
    lo, hi = world.bounds()
    planner = GlobalPlanner()
    results: dict[str, dict] = {}

    samples, costmap = timed(lambda: Costmap.from_snapshot(snap, include_xy=world.robot.xy), args.repeats)
    results["costmap_build"] = {
        **latency_stats(samples),
        "grid_cells": int(snap.occupancy.size),
        "costmap_cells": int(costmap.cost.size),
    }

    # across the map: the two free cells farthest apart by straight line, from the far corners inward
    free = np.argwhere(~costmap.lethal & costmap.known)
    xy = costmap.cell_to_world(free)
    start = xy[np.argmin(np.linalg.norm(xy - lo, axis=1))]
    goal = xy[np.argmin(np.linalg.norm(xy - hi, axis=1))]

    def cold_plan():  # as on a new map: the search graph is built as well (a planner caches one per costmap)
        return GlobalPlanner().plan(costmap, start, goal)

    samples, plan = timed(cold_plan, args.repeats)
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
    rng = np.random.default_rng(0)
    candidates = xy[rng.choice(len(xy), size=15, replace=False)]
    samples, lengths = timed(lambda: field.path_lengths_m(candidates), args.repeats)
    results["path_lengths_15_candidates"] = {**latency_stats(samples), "reachable": int(np.isfinite(lengths).sum())}

    follower = RegulatedPurePursuit()
    path = plan.path
    poses = [
        Pose2D(float(p[0]) + 0.03, float(p[1]) - 0.02, math.atan2(*(q - p)[::-1]))
        for p, q in zip(path[:-10:7], path[10::7], strict=False)
    ]
    samples = []
    for _ in range(max(1, args.repeats // 10)):
        follower.reset()
        for pose in poses:
            t = time.perf_counter()
            follower.step(pose, path, costmap)
            samples.append(time.perf_counter() - t)
    results["follower_step"] = {**latency_stats(samples), "target_ms": 1, "path_points": len(path)}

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
