"""Drift of the pose sources over a simulated drive: KISS-ICP, KISS-ICP + wheels, wheel odometry vs truth.

    python benchmarks/lidar_odometry_drift.py [--world lab] [--duration-s 60] [--seed 0]
        [--kiss FIELD=VALUE ...] [--out outputs/lidar_odometry_drift.json]

The simulated HermesBot drives a fixed route of goals (planned with the tour's free-space grid and
Dijkstra planner, followed by pure pursuit on the true pose at 20 Hz, v <= 0.3 m/s, w <= 0.8 rad/s)
for ``--duration-s`` of simulated time. Every control cycle each pose source is updated; its pose is
compared with the simulator's truth in the odometry frame (the ``sim_truth`` source). Reported per
source: final position error (m), final yaw error (deg), maximum position error (m) and, for the
KISS-ICP sources, the wall time of each registration (median and p95, ms) with the process pinned to
one core (``--all-cores`` to lift that). The ``kiss_icp`` source's pose is that of the last scan, so its
errors include up to one control period of motion (1.5 cm at 0.3 m/s). The JSON adds a once-a-second
trace per source (time, true world x/y, position and yaw error) and the KISS-ICP settings used.
The target: KISS-ICP final position error < 0.10 m after 60 s in ``lab``.
In 60 s the route covers the workshop and the east corridor up to y = 10.35 m and back to y = 8.25 m
(17 m; the last two goals are not reached).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "TBB_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import numpy as np  # noqa: E402

# World-frame goals visited in turn. lab: across the open workshop between the benches and the assembly
# table, out through the east door, north up the 2 m wide east corridor (long parallel walls: the hard
# case for LiDAR odometry), back south down it. Goals the planner cannot reach are skipped.
ROUTES: dict[str, list[tuple[float, float]]] = {
    "lab": [(9.0, 4.3), (13.3, 5.0), (15.0, 6.0), (15.0, 10.5), (15.0, 2.0), (10.0, 4.5)],
}
CONTROL_PERIOD_S = 0.05
SOURCES = ("kiss_icp", "kiss_icp+wheel", "wheel_odometry")


def _angle(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _route(world, free, lo, start_xy, goals):
    """Dijkstra paths from goal to goal, concatenated; unreachable goals are skipped."""
    from anywherevla.sim.tour import plan_path

    legs, here = [], np.asarray(start_xy, dtype=float)
    for goal in goals:
        path = plan_path(free, lo, here, goal)
        if path is None:
            print(f"goal {goal} is not reachable: skipped")
            continue
        legs.append(path)
        here = path[-1]
    return legs


def run(args) -> dict:
    from anywherevla.navigation.localization import LocalizationConfig, make_pose_source
    from anywherevla.sim.config_hermesbot_sim import HermesBotSimConfig
    from anywherevla.sim.hermesbot_sim import HermesBotSim
    from anywherevla.sim.tour import free_space_grid

    robot = HermesBotSim(HermesBotSimConfig(world=args.world, camera_names=[], seed=args.seed))
    robot.connect()
    sim = robot.simulation
    config = LocalizationConfig(kiss_icp=parse_kiss_settings(args.kiss))
    truth = make_pose_source("sim_truth", robot, config)
    sources = {name: make_pose_source(name, robot, config) for name in SOURCES}
    goals = ROUTES.get(args.world)
    if goals is None:
        raise SystemExit(f"no route for world {args.world!r}; routes: {', '.join(ROUTES)}")
    free, _ = free_space_grid(sim.world)
    lo = sim.world.bounds()[0]
    start = sim.true_pose()
    legs = _route(sim.world, free, lo, (start.x, start.y), goals)

    errors = {name: [] for name in SOURCES}
    yaw_errors = {name: [] for name in SOURCES}
    times, where = [], []  # per cycle: simulated time, true world position
    reg_times = {name: [] for name in SOURCES if name.startswith("kiss")}
    distance, last_xy = 0.0, np.array([start.x, start.y])
    wall0 = time.perf_counter()

    def cycle():
        nonlocal distance, last_xy
        true_odom = truth.update()
        for name, source in sources.items():
            used_before = source.stats.get("scans_used", 0)
            pose = source.update()
            if name in reg_times and source.stats["scans_used"] > used_before:
                reg_times[name].append(source.last_registration_s)
            errors[name].append(math.hypot(pose.x - true_odom.x, pose.y - true_odom.y))
            yaw_errors[name].append(math.degrees(abs(_angle(pose.yaw - true_odom.yaw))))
        world_pose = sim.true_pose()
        xy = np.array([world_pose.x, world_pose.y])
        times.append(robot.clock.now())
        where.append(xy)
        distance += float(np.linalg.norm(xy - last_xy))
        last_xy = xy

    cycle()
    leg_index = 0
    while robot.clock.now() < args.duration_s and leg_index < len(legs):
        if _pursue(robot, sim, legs[leg_index]):
            leg_index += 1
        robot.clock.sleep(CONTROL_PERIOD_S)
        cycle()
    while robot.clock.now() < args.duration_s:  # route done early: turn in place for the rest of the time
        robot.send_base_velocity(0.0, 0.6)
        robot.clock.sleep(CONTROL_PERIOD_S)
        cycle()
    robot.stop_base()
    wall = time.perf_counter() - wall0

    results = {}
    for name, source in sources.items():
        e = np.asarray(errors[name])
        entry = {
            "final_position_error_m": round(float(e[-1]), 4),
            "final_yaw_error_deg": round(float(yaw_errors[name][-1]), 3),
            "max_position_error_m": round(float(e.max()), 4),
            "mean_position_error_m": round(float(e.mean()), 4),
            "stats": dict(source.stats),
        }
        # once a second: [t s, true world x m, true world y m, position error m, yaw error deg]
        every = max(1, round(1.0 / CONTROL_PERIOD_S))
        entry["trace_1hz"] = [
            [round(times[i], 2), round(float(where[i][0]), 2), round(float(where[i][1]), 2), round(float(e[i]), 4)]
            + [round(float(yaw_errors[name][i]), 3)]
            for i in range(0, len(e), every)
        ]
        if name in reg_times:
            ms = np.asarray(reg_times[name]) * 1000.0
            entry["registration_median_ms"] = round(float(np.median(ms)), 2)
            entry["registration_p95_ms"] = round(float(np.percentile(ms, 95)), 2)
            entry["registrations"] = len(ms)
        results[name] = entry
    out = {
        "world": args.world,
        "seed": args.seed,
        "sim_time_s": round(robot.clock.now(), 2),
        "wall_time_s": round(wall, 1),
        "distance_m": round(distance, 2),
        "route_goals_reached": leg_index,
        "route_goals": len(legs),
        "cores": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "kiss_icp_config": {k: v for k, v in config.kiss_icp.__dict__.items()},
        "target": {"kiss_icp_final_position_error_m": 0.10},
        # the target is stated for 60 s in lab; other runs report None
        "target_met": (
            results["kiss_icp"]["final_position_error_m"] < 0.10
            if args.world == "lab" and args.duration_s >= 60.0
            else None
        ),
        "sources": results,
    }
    robot.disconnect()
    return out


def parse_kiss_settings(settings: list[str]) -> dict:
    """``FIELD=VALUE`` strings -> KissIcpConfig keyword arguments (``none`` for an optional field)."""
    from dataclasses import fields

    from anywherevla.navigation.localization import KissIcpConfig

    known = {f.name: f for f in fields(KissIcpConfig)}
    out = {}
    for item in settings:
        name, sep, value = item.partition("=")
        if not sep or name not in known:
            raise SystemExit(f"--kiss {item!r}: expected FIELD=VALUE with FIELD one of {', '.join(known)}")
        if value.lower() == "none":
            out[name] = None
        elif known[name].type in ("int", int):
            out[name] = int(value)
        else:
            out[name] = float(value)
    return out


def _pursue(robot, sim, path, lookahead_m=0.5, v_max=0.3, w_max=0.8) -> bool:
    """One pure-pursuit command along ``path`` on the true pose; True when its end is reached."""
    pose = sim.true_pose()
    xy = np.array([pose.x, pose.y])
    goal = path[-1]
    if np.linalg.norm(goal - xy) < 0.15:
        return True
    nearest = int(np.argmin(np.linalg.norm(path - xy, axis=1)))
    ahead = path[nearest:]
    far = np.nonzero(np.linalg.norm(ahead - xy, axis=1) >= lookahead_m)[0]
    target = ahead[far[0]] if len(far) else goal
    err = _angle(math.atan2(target[1] - xy[1], target[0] - xy[0]) - pose.yaw)
    v = v_max * max(0.0, math.cos(err)) if abs(err) < 1.0 else 0.0
    robot.send_base_velocity(v, float(np.clip(2.0 * err, -w_max, w_max)))
    return False


def print_table(out: dict) -> None:
    print(
        f"world {out['world']} seed {out['seed']}: {out['sim_time_s']} s simulated, {out['distance_m']} m driven, "
        f"{out['wall_time_s']} s wall, {out['cores']} core(s)"
    )
    header = f"{'source':<16}{'final pos (m)':>14}{'final yaw (deg)':>16}{'max pos (m)':>13}{'reg med/p95 (ms)':>19}"
    print(header)
    print("-" * len(header))
    for name, r in out["sources"].items():
        reg = f"{r['registration_median_ms']:.1f} / {r['registration_p95_ms']:.1f}" if "registrations" in r else "-"
        print(
            f"{name:<16}{r['final_position_error_m']:>14.3f}{r['final_yaw_error_deg']:>16.2f}"
            f"{r['max_position_error_m']:>13.3f}{reg:>19}"
        )
    met = {True: "met", False: "MISSED", None: "not applicable (60 s in lab)"}[out["target_met"]]
    print(f"target: KISS-ICP final position error < 0.10 m: {met}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--world", default="lab", choices=sorted(ROUTES))
    parser.add_argument("--duration-s", type=float, default=60.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--kiss",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override a KissIcpConfig field (repeatable), e.g. --kiss voxel_size_m=0.3",
    )
    parser.add_argument("--all-cores", action="store_true", help="do not pin the process to one core")
    parser.add_argument("--out", default="outputs/lidar_odometry_drift.json")
    args = parser.parse_args()
    if not args.all_cores and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})  # one core
    out = run(args)
    print_table(out)
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
