"""Exploration in simulation: how much of the reachable floor the navigation camera sees, how fast.

    python benchmarks/exploration_coverage.py --world apartment --radius 5 --seeds 0 1 2 3 4 --max-time 300

Per seed: camera coverage of the reachable floor within R_e (world-file truth), simulated time, wall
time, distance driven, robot-world contact steps (collisions), goals reached / blacklisted. The
targets: apartment R_e = 5 m, >= 90 % in under 5 simulated minutes; lab R_e = 10 m, in under 12.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")


def run_one(world: str, seed: int, radius_m: float, max_time_s: float, pose_source: str, overrides: dict) -> dict:
    from anywherevla.navigation.exploration.explorer import Explorer, ExplorerConfig
    from anywherevla.navigation.localization import make_pose_source
    from anywherevla.navigation.mapping.mapper import Mapper, MapperConfig
    from anywherevla.navigation.motion.navigator import Navigator
    from anywherevla.sim.config_hermesbot_sim import HermesBotSimConfig
    from anywherevla.sim.floor_coverage import camera_coverage
    from anywherevla.sim.hermesbot_sim import HermesBotSim
    from anywherevla.sim.simulated_detector import SimulatedDetector
    from anywherevla.sim.true_pose_source import start_pose_in_world
    from anywherevla.vocabulary import OBJECT_CLASSES

    robot = HermesBotSim(HermesBotSimConfig(world=world, seed=seed, spawn_radius_m=radius_m, camera_names=[]))
    robot.connect()
    sim = robot.simulation
    mapper = Mapper(
        robot,
        SimulatedDetector(sim),
        make_pose_source(pose_source, robot),
        sorted(OBJECT_CLASSES),
        MapperConfig(camera_period_s=0.2),
    )
    explorer = Explorer(robot, mapper, Navigator(robot, mapper), ExplorerConfig(max_time_s=max_time_s, **overrides))
    wall = time.perf_counter()
    result = explorer.explore(target_class=None, radius_m=radius_m)
    wall = time.perf_counter() - wall
    coverage = camera_coverage(sim.world, mapper.snapshot(), start_pose_in_world(sim).as_matrix(), radius_m)
    out = {
        "world": world,
        "seed": seed,
        "radius_m": radius_m,
        "coverage": round(coverage, 4),
        "sim_time_s": round(result.time_s, 1),
        "wall_time_s": round(wall, 1),
        "collision_steps": sim.collision_steps,
        "evasions": explorer.navigator.evasions,
        **{k: v for k, v in result.to_dict().items() if k != "target"},
    }
    robot.disconnect()
    return out


def main() -> None:
    from anywherevla.navigation.exploration.frontiers import FrontierConfig

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--world", default="apartment")
    parser.add_argument("--radius", type=float, default=FrontierConfig().exploration_radius_m, help="R_e, metres")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    parser.add_argument("--max-time", type=float, default=300.0, help="simulated seconds per run")
    parser.add_argument("--pose-source", default="sim_truth")
    parser.add_argument(
        "--explorer",
        nargs="*",
        default=[],
        metavar="FIELD=VALUE",
        help="ExplorerConfig overrides, e.g. goal_timeout_s=30",
    )
    parser.add_argument("--out", default=None)
    parser.add_argument(
        "--log", action="store_true", help="the explorer's and navigator's log (goals, blacklist) on stderr"
    )
    args = parser.parse_args()
    if args.log:
        logging.basicConfig(format="%(asctime)s %(name)s: %(message)s")
        logging.getLogger("anywherevla.navigation").setLevel(logging.INFO)
    overrides = {k: float(v) for k, v in (item.split("=", 1) for item in args.explorer)}
    rows = []
    for seed in args.seeds:
        row = run_one(args.world, seed, args.radius, args.max_time, args.pose_source, overrides)
        rows.append(row)
        print(
            json.dumps(
                {
                    k: row[k]
                    for k in (
                        "world",
                        "seed",
                        "coverage",
                        "sim_time_s",
                        "wall_time_s",
                        "collision_steps",
                        "evasions",
                        "reason",
                        "goals_reached",
                        "goals_failed",
                    )
                }
            )
        )
    out = Path(args.out or f"outputs/exploration_{args.world}_{args.radius:g}m.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(rows, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
