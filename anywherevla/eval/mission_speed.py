"""How fast the simulated mission runs against the simulated clock: its real-time factor on one core.

The loop timed is the mission's own while it explores: ``open_session`` builds the simulated HermesBot
with the mission's mapper (KISS-ICP + wheel pose source, grids, semantic map, simulated detector),
navigator and explorer, the command's detector queries are added, and the mission's explorer runs for
``simulated_s`` seconds of the robot's clock. Every control cycle is then what the mission does: the pose
update, a LiDAR scan, a navigation RGB-D frame and its detections every ``camera_period_s``, the
frontier goals, the navigator's plan and follower, and the physics of one control period. The real-time
factor is simulated seconds per wall second of that whole loop, robot side and simulator together
(above 1: faster than real time). The simulator's share (physics, ray casting, rendering, simulated
detection) is timed apart as well.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, replace

import numpy as np

DEFAULT_INSTRUCTION = "Pick up the bottle and place it in the blue box. And bring the bottle to me."


@dataclass(frozen=True)
class MissionSpeed:
    """One timed run of the mission's exploration loop (wall seconds on this machine)."""

    world: str
    seed: int
    simulated_s: float
    wall_s: float  # robot side and simulator together
    cpu_s: float  # the process's CPU time over the same loop (all its threads): the work, without waiting for a core
    simulator_wall_s: float  # physics, LiDAR, cameras and the simulated detector
    control_cycles: int
    camera_frames: int

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall second of the whole loop."""
        return self.simulated_s / self.wall_s if self.wall_s > 0 else float("inf")

    @property
    def cpu_real_time_factor(self) -> float:
        """Simulated seconds per CPU second: the real-time factor of a core this process has to itself."""
        return self.simulated_s / self.cpu_s if self.cpu_s > 0 else float("inf")

    @property
    def robot_side_wall_s(self) -> float:
        return self.wall_s - self.simulator_wall_s

    def to_dict(self) -> dict:
        return {
            **asdict(self),
            "real_time_factor": round(self.real_time_factor, 3),
            "cpu_real_time_factor": round(self.cpu_real_time_factor, 3),
            "robot_side_wall_s": round(self.robot_side_wall_s, 3),
        }


def mission_real_time_factor(
    world: str = "apartment",
    simulated_s: float = 30.0,
    seed: int = 0,
    instruction: str = DEFAULT_INSTRUCTION,
    initial_turn: bool = True,
) -> MissionSpeed:
    """Run the mission's exploration loop for ``simulated_s`` seconds of the robot's clock and time it.

    The explorer checks its timeout between navigation steps, so a run lasts up to about a second longer
    (``simulated_s`` of the result is what ran). It first turns once in place (about 10.5 simulated s,
    whatever ``simulated_s``); ``initial_turn=False`` goes to the frontier goals at once, for short runs.

    Runs on the threads and cores the caller allows (wrap it in ``anywherevla.eval.timing.one_core`` or
    run the process under ``taskset -c 0`` for the one-core figure). The session is built and the camera's
    GL context created before the clock starts.
    """
    if not simulated_s > 0:
        raise ValueError(f"simulated_s must be > 0 simulated seconds, got {simulated_s}")
    from anywherevla.config import AnywhereVLAConfig
    from anywherevla.eval.episode import open_session
    from anywherevla.eval.timing import simulator_stopwatch
    from anywherevla.task.parser import parse_instruction

    config = AnywhereVLAConfig()
    config.mission.explorer = replace(config.mission.explorer, initial_turn=initial_turn)
    session = open_session(world, seed=seed, config=config)
    try:
        sim = session.robot.simulation
        mission = session.mission
        graph = parse_instruction(instruction, [room.name for room in sim.world.rooms])
        mission.mapper.add_classes(graph.detector_queries)
        sim.renderer  # noqa: B018 - the GL context, outside the timing
        watch = simulator_stopwatch(sim, mission.mapper.detector)
        frames_before = mission.mapper.stats["camera_frames"]
        cycles = 0

        def count(_mapper) -> None:
            nonlocal cycles
            cycles += 1

        mission.mapper.listeners.append(count)
        start_s, wall, cpu = sim.time_s, time.perf_counter(), time.process_time()
        try:
            mission.explorer.explore(target_class=None, radius_m=session.radius_m, timeout_s=simulated_s)
        finally:
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            watch.restore()
            mission.mapper.listeners.remove(count)
        return MissionSpeed(
            world=world,
            seed=seed,
            simulated_s=round(sim.time_s - start_s, 3),
            wall_s=wall,
            cpu_s=cpu,
            simulator_wall_s=watch.total_s,
            control_cycles=cycles,
            camera_frames=mission.mapper.stats["camera_frames"] - frames_before,
        )
    finally:
        session.close()


def mission_speed(
    repetitions: int = 3,
    world: str = "apartment",
    simulated_s: float = 30.0,
    seed: int = 0,
    pin_one_core: bool = True,
) -> dict:
    """``repetitions`` runs of :func:`mission_real_time_factor` on one core: the real-time factor's median
    and 95th percentile, the wall time per simulated second split into robot side and simulator, and the runs.
    """
    if repetitions < 1:
        raise ValueError(f"repetitions must be >= 1, got {repetitions}")
    from anywherevla.eval.timing import one_core

    with one_core(pin_one_core):
        runs = [mission_real_time_factor(world, simulated_s, seed) for _ in range(repetitions)]
    factors = np.array([r.real_time_factor for r in runs])
    cpu_factors = np.array([r.cpu_real_time_factor for r in runs])
    per_sim_s = np.array([[r.robot_side_wall_s, r.simulator_wall_s] for r in runs]) / np.array(
        [[r.simulated_s] for r in runs]
    )
    return {
        "world": world,
        "simulated_s": simulated_s,
        "repetitions": repetitions,
        "real_time_factor_median": round(float(np.median(factors)), 3),
        # the slow end: the factor that 95 % of the runs reach
        "real_time_factor_p95": round(float(np.percentile(factors, 5)), 3),
        "cpu_real_time_factor_median": round(float(np.median(cpu_factors)), 3),
        "cpu_real_time_factor_p95": round(float(np.percentile(cpu_factors, 5)), 3),
        "robot_side_ms_per_sim_s": round(float(np.median(per_sim_s[:, 0])) * 1000.0, 1),
        "simulator_ms_per_sim_s": round(float(np.median(per_sim_s[:, 1])) * 1000.0, 1),
        "runs": [r.to_dict() for r in runs],
    }
