"""Per-module latency on this machine, beside the paper's throughput figures (``anywherevla bench``).

``run_bench()`` times every module of the mission on one core and returns one row per module:
``module``, ``median_ms``, ``p95_ms``, ``n`` (samples), ``rate_hz`` (1000 / median; for the mission
loop, control cycles per second of robot-side wall time), ``paper`` (the paper's figure for that
module, or None), ``meets_10hz``, ``on_robot`` (False for the simulator's own work) and ``note``.

What is timed, and on what:

- LiDAR scan simulation: one VLP-16 ray cast in ``apartment`` (the simulator, not the robot).
- semantic-map frame update (Alg. 1): a full scan and five detections (LiDAR and depth points) of
  objects on two tables; aggregation: DBSCAN + trim + confidence over 25 000 stored points of a class;
  grid update: the traversability / occupancy grids from one scan.
- frontier selection (Alg. 2) with its path checks (costmap, one Dijkstra distance field, 15
  candidates), global plan across the ``lab`` floor plan (corner to corner, about 30 m), follower step
  (regulated pure pursuit).
- scripted policy: its ``step`` (per control period) and ``prepare`` (close look + IK plan, once a grasp).
- SmolVLA step: a tiny SmolVLA with random weights but SmolVLA's real inputs (three 480x640 cameras,
  state 6, action 6) through its saved pre/post processors, one network inference a step, on the CPU.
- mission loop: the explorer on the simulated robot in ``apartment`` (KISS-ICP + wheel pose source,
  mapper, frontier goals, navigator) for some simulated seconds; one control cycle is one period of
  the robot's clock (0.1 s). The simulator's physics, ray casting, rendering and truth-based detector
  are timed apart and subtracted; they are reported as "simulator (not on the robot)", per cycle.
  SLAM (the pose source's update on each new scan) is timed inside the same run.

The benchmark scripts in ``benchmarks/`` use the set-ups defined here (``mapping_scene``,
``world_snapshot``, ``lab_frontier_grid``, ...), so their numbers and these agree.
"""

from __future__ import annotations

import math
import os
import platform
import sys
import tempfile
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from anywherevla.eval.timing import latency_stats

# The paper's throughput figures (DESIGN.md section 4): SLAM on an Intel NUC, the semantic map and
# SmolVLA on a Jetson Orin NX.
PAPER_SEMANTIC_MAP = "45 ms @ 15 Hz"
PAPER_SLAM = "25 ms @ 10 Hz"
PAPER_VLA = "20 ms @ 15 Hz"
TARGET_RATE_HZ = 10.0

# The rows every run produces, in order (``run_bench`` checks it gives all of them).
ROW_NAMES = (
    "LiDAR scan simulation",
    "SLAM: KISS-ICP + wheel odometry, per scan",
    "semantic map: frame update (5 detections)",
    "semantic map: aggregation (25 000 points)",
    "grid update per scan",
    "frontier selection (with path checks)",
    "global plan across the map",
    "follower step",
    "scripted policy step",
    "scripted plan (once per grasp)",
    "SmolVLA step (tiny, CPU)",
    "mission loop (one control cycle)",
    "simulator (not on the robot)",
)
VLA_ROW = "SmolVLA step (tiny, CPU)"
SIMULATOR_ROW = "simulator (not on the robot)"
TASK = "Pick up the bottle and place it in the blue box"

# The mapping grids' extent beyond what the robot has seen: clearing range + growth margin (grids.py).
GRID_PADDING_M = 12.0 + 4.0

# A room with five objects on two tables in front of the robot: five detections a frame.
MAPPING_BENCH_WORLD = {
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


# ----- timing helpers -----------------------------------------------------------------------------------


def timed(fn: Callable[[], object], repeats: int, warmup: int = 1) -> tuple[list[float], object]:
    """Call ``fn`` ``warmup`` times untimed, then ``repeats`` times; the durations (s) and the last result."""
    out = None
    for _ in range(warmup):
        out = fn()
    samples = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        samples.append(time.perf_counter() - t)
    return samples, out


class Stopwatch:
    """Accumulates the wall time spent in wrapped methods (outermost calls only, so nesting counts once).

    Used to take the simulator's own work (physics, ray casting, rendering, simulated detection) out of
    the robot-side timings: ``wrap(sim, "step")`` replaces the instance's method; ``restore()`` undoes it.
    """

    def __init__(self) -> None:
        self.total_s = 0.0
        self._depth = 0
        self._wrapped: list[tuple[object, str]] = []

    def wrap(self, obj, name: str) -> None:
        original = getattr(obj, name)

        def timed_call(*args, **kwargs):
            if self._depth:
                return original(*args, **kwargs)
            self._depth += 1
            start = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                self.total_s += time.perf_counter() - start
                self._depth -= 1

        setattr(obj, name, timed_call)
        self._wrapped.append((obj, name))

    def restore(self) -> None:
        for obj, name in reversed(self._wrapped):
            try:
                delattr(obj, name)  # the class's method shows through again
            except AttributeError:
                pass
        self._wrapped.clear()


def simulator_stopwatch(simulation, detector=None) -> Stopwatch:
    """A stopwatch on the simulator's physics, LiDAR, cameras and (when given) the simulated detector."""
    watch = Stopwatch()
    for name in ("step", "scan", "nav_frame", "render"):
        watch.wrap(simulation, name)
    if detector is not None:
        watch.wrap(detector, "detect")
    return watch


@contextmanager
def one_core(pin: bool = True):
    """Run on one core: this thread pinned to the first allowed CPU, one torch / BLAS / OpenMP thread.

    Everything is restored on exit. Threads started before (a BLAS pool) keep their affinity, but the
    thread limits keep them idle; ``taskset -c 0`` around the whole process pins those too.
    """
    saved_affinity = os.sched_getaffinity(0) if pin and hasattr(os, "sched_getaffinity") else None
    if saved_affinity is not None:
        os.sched_setaffinity(0, {min(saved_affinity)})
    torch_threads = None
    try:
        import torch

        torch_threads = torch.get_num_threads()
        torch.set_num_threads(1)
    except ImportError:
        torch = None
    try:
        from threadpoolctl import threadpool_limits

        limits = threadpool_limits(1)
    except ImportError:
        limits = None
    try:
        yield
    finally:
        if limits is not None:
            limits.restore_original_limits()
        if torch is not None and torch_threads is not None:
            torch.set_num_threads(torch_threads)
        if saved_affinity is not None:
            os.sched_setaffinity(0, saved_affinity)


# ----- rows ---------------------------------------------------------------------------------------------


@dataclass
class BenchRow:
    module: str
    median_ms: float
    p95_ms: float
    n: int
    rate_hz: float
    paper: str | None
    meets_10hz: bool
    on_robot: bool = True
    periodic: bool = True  # runs in a loop (False: once per grasp, not held to the 10 Hz target)
    note: str = ""

    def to_dict(self) -> dict:
        return asdict(self)


def make_row(
    module: str,
    samples_s,
    paper: str | None = None,
    note: str = "",
    on_robot: bool = True,
    rate_hz: float | None = None,
    periodic: bool = True,
) -> BenchRow:
    """A row from durations in seconds; the rate is 1000 / median unless given (a loop's measured rate)."""
    stats = latency_stats(samples_s)
    if stats["median_ms"] < 1.0:  # sub-millisecond steps: three decimals, so they do not round to 0
        ms = np.asarray(samples_s, dtype=np.float64) * 1000.0
        stats.update(median_ms=round(float(np.median(ms)), 3), p95_ms=round(float(np.percentile(ms, 95)), 3))
    if rate_hz is None:  # from the unrounded median
        median_s = float(np.median(np.asarray(samples_s, dtype=np.float64)))
        rate_hz = 1.0 / median_s if median_s > 0 else math.inf
    return BenchRow(
        module=module,
        median_ms=stats["median_ms"],
        p95_ms=stats["p95_ms"],
        n=stats["n"],
        rate_hz=float(f"{rate_hz:.3g}") if rate_hz >= 1000 else round(float(rate_hz), 1),
        paper=paper,
        meets_10hz=bool(rate_hz >= TARGET_RATE_HZ),
        on_robot=on_robot,
        periodic=periodic,
        note=note,
    )


# ----- set-ups shared with benchmarks/ ------------------------------------------------------------------


def lidar_scan_samples(simulation, repeats: int) -> tuple[list[float], object]:
    """Ray-cast a fresh VLP-16 scan ``repeats`` times (the scan cache cleared each time)."""

    def cast():
        simulation._scan_cache = None
        return simulation.scan()

    return timed(cast, repeats, warmup=0)


def mapping_scene():
    """The mapping benchmark's scene: (simulation, world, frame, scan, camera, detections).

    Five objects on two tables in front of the robot, seen by one navigation frame and one scan; the
    detections are the objects' boxes from the simulator's instance image. The caller closes the
    simulation.
    """
    from anywherevla.navigation.mapping.semantic_map import SemanticFrame
    from anywherevla.perception.detection import Detection
    from anywherevla.sim.simulator import HermesBotSimulation
    from anywherevla.sim.world import parse_world

    world = parse_world(MAPPING_BENCH_WORLD)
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
    return sim, world, frame, scan, camera, detections


def semantic_update_samples(frame, repeats: int) -> list[float]:
    """Semantic-map frame updates (Alg. 1 without the 2 Hz aggregation)."""
    from anywherevla.navigation.mapping.semantic_map import SemanticMap

    semantic = SemanticMap()
    semantic.config.aggregation_period_s = 1e9  # time the frame update alone
    samples, _ = timed(lambda: semantic.update(frame), repeats)
    return samples


def aggregation_store(points: int = 25_000, objects: int = 10, seed: int = 0):
    """A class's point store filled to ``points``: ``objects`` objects seen over many frames, 2 cm noise."""
    from anywherevla.navigation.mapping.semantic_map import _ClassPoints

    rng = np.random.default_rng(seed)
    centers = rng.uniform([0, 0, 0.7], [10, 8, 1.0], size=(objects, 3))
    store = _ClassPoints(points)
    for frame_id in range(points // 20):
        c = centers[frame_id % objects]
        store.add(
            c + rng.normal(0, [0.02, 0.02, 0.06], size=(20, 3)), rng.uniform(0, 6.28), 0.8, frame_id * 0.1, frame_id
        )
    return store


def aggregation_samples(store, repeats: int) -> tuple[list[float], list]:
    """Aggregations (DBSCAN, trim, confidence) of one class's store, each on a fresh map."""
    from anywherevla.navigation.mapping.semantic_map import SemanticMap

    samples, found = [], []
    for _ in range(repeats):
        semantic = SemanticMap()
        semantic._points["bottle"] = store
        semantic._dirty = True
        t = time.perf_counter()
        found = semantic.aggregate()
        samples.append(time.perf_counter() - t)
    return samples, found


def grid_update_samples(scan, lidar_to_world, repeats: int, grids=None) -> list[float]:
    """Occupancy / traversability grid updates from one scan."""
    from anywherevla.navigation.mapping.grids import NavigationGrids

    grids = grids if grids is not None else NavigationGrids()
    samples, _ = timed(lambda: grids.update_scan(scan, lidar_to_world), repeats)
    return samples


def world_snapshot(world, resolution_m: float = 0.08):
    """A GridSnapshot of the world file: walls and furniture occupied, rooms free, the rest unknown.

    The lattice is as large as the mapping grids grow to (``GRID_PADDING_M`` on every side), so the
    costmap's crop is part of what the motion benchmarks measure.
    """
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


def across_map(costmap, world) -> tuple[np.ndarray, np.ndarray]:
    """Start and goal across the map: the free cells nearest the world's two far corners."""
    lo, hi = world.bounds()
    free = np.argwhere(~costmap.lethal & costmap.known)
    xy = costmap.cell_to_world(free)
    start = xy[np.argmin(np.linalg.norm(xy - lo, axis=1))]
    goal = xy[np.argmin(np.linalg.norm(xy - hi, axis=1))]
    return start, goal


def cold_plan_samples(costmap, start, goal, repeats: int) -> tuple[list[float], object]:
    """Plans on a new planner each time (its search graph built too, as on a new map)."""
    from anywherevla.navigation.motion import GlobalPlanner

    return timed(lambda: GlobalPlanner().plan(costmap, start, goal), repeats)


def follower_samples(path: np.ndarray, costmap, passes: int) -> list[float]:
    """Follower steps along ``path`` (a pose every 7 points, slightly off the path), ``passes`` times."""
    from anywherevla.navigation.motion import RegulatedPurePursuit
    from anywherevla.robots.interface import Pose2D

    follower = RegulatedPurePursuit()
    poses = [
        Pose2D(float(p[0]) + 0.03, float(p[1]) - 0.02, math.atan2(*(q - p)[::-1]))
        for p, q in zip(path[:-10:7], path[10::7], strict=False)
    ]
    samples = []
    for _ in range(max(1, passes)):
        follower.reset()
        for pose in poses:
            t = time.perf_counter()
            follower.step(pose, path, costmap)
            samples.append(time.perf_counter() - t)
    return samples


def lab_frontier_grid():
    """The frontier benchmark's map: ``lab``'s floor plan, the workshop and north corridor seen.

    Returns (grid snapshot, robot xy, FrontierConfig with R_e = 10 m).
    """
    from anywherevla.navigation.exploration.frontiers import FrontierConfig
    from anywherevla.navigation.mapping.grids import FREE, OCCUPIED, GridSnapshot
    from anywherevla.sim.ground_truth import floor_grid
    from anywherevla.sim.world import load_world

    world = load_world("lab")
    floor, centers = floor_grid(world, 0.08)
    occupancy = np.where(floor, FREE, OCCUPIED).astype(np.int8)
    seen = (centers[..., 1] < 12.0) & (centers[..., 0] < 14.0)  # workshop and north corridor
    lo = world.bounds()[0]
    grid = GridSnapshot(occupancy, np.full(floor.shape, 0.5, np.float32), seen, (float(lo[0]), float(lo[1])), 0.08)
    return grid, np.array(world.robot.xy), FrontierConfig(exploration_radius_m=10.0)


def frontier_selection_samples(grid, robot_xy, config, repeats: int, path_checks: bool) -> tuple[list[float], object]:
    """Algorithm 2 on ``grid``; with ``path_checks`` the costmap, one distance field and the path lengths
    the candidates are ranked by are included."""
    from anywherevla.navigation.exploration.frontiers import select_frontier_goal
    from anywherevla.navigation.motion.costmap import Costmap
    from anywherevla.navigation.motion.planner import GlobalPlanner

    planner = GlobalPlanner()

    def select():
        if not path_checks:
            return select_frontier_goal(grid, robot_xy, robot_xy, config)
        costmap = Costmap.from_snapshot(grid, include_xy=robot_xy)
        field = planner.distance_field(costmap, robot_xy)
        return select_frontier_goal(grid, robot_xy, robot_xy, config, path_lengths=field.path_lengths_m)

    return timed(select, repeats, warmup=0)


# ----- the benchmark's sections -------------------------------------------------------------------------


def _bench_lidar(repeats: int) -> list[BenchRow]:
    from anywherevla.sim.simulator import HermesBotSimulation
    from anywherevla.sim.world import load_world

    sim = HermesBotSimulation(load_world("apartment"))
    try:
        samples, scan = lidar_scan_samples(sim, repeats)
    finally:
        sim.close()
    return [
        make_row(
            "LiDAR scan simulation",
            samples,
            note=f"VLP-16 ray cast in apartment, {len(scan)} points (the real sensor gives this)",
            on_robot=False,
        )
    ]


def _bench_mapping(repeats: int) -> list[BenchRow]:
    sim, _, frame, scan, _, detections = mapping_scene()
    try:
        update = semantic_update_samples(frame, repeats)
        lidar_to_world = sim.true_pose().as_matrix() @ scan.lidar_to_base
        grids = grid_update_samples(scan, lidar_to_world, repeats)
    finally:
        sim.close()
    aggregation, found = aggregation_samples(aggregation_store(), max(3, repeats // 3))
    return [
        make_row(
            "semantic map: frame update (5 detections)",
            update,
            PAPER_SEMANTIC_MAP,
            f"{len(scan)} scan points, {len(detections)} detections",
        ),
        make_row(
            "semantic map: aggregation (25 000 points)",
            aggregation,
            note=f"one class, {len(found)} objects; runs at 2 Hz",
        ),
        make_row("grid update per scan", grids, note="occupancy and traversability from one scan"),
    ]


def _bench_motion(repeats: int) -> list[BenchRow]:
    from anywherevla.navigation.motion import Costmap
    from anywherevla.sim.world import load_world

    world = load_world("lab")
    costmap = Costmap.from_snapshot(world_snapshot(world), include_xy=world.robot.xy)
    start, goal = across_map(costmap, world)
    plan_samples, plan = cold_plan_samples(costmap, start, goal, repeats)
    if not plan.ok:
        raise RuntimeError(f"benchmark set-up: no plan across the lab map ({plan.reason})")
    follow = follower_samples(plan.path, costmap, max(1, repeats // 10))
    grid, robot_xy, config = lab_frontier_grid()
    frontier, selection = frontier_selection_samples(grid, robot_xy, config, repeats, path_checks=True)
    return [
        make_row(
            "frontier selection (with path checks)",
            frontier,
            note=f"lab, R_e 10 m, {len(selection.candidates)} candidates; every T_u = 4 s",
        ),
        make_row("global plan across the map", plan_samples, note=f"lab, {plan.length_m:.1f} m path; about 1 Hz"),
        make_row("follower step", follow, note="regulated pure pursuit, every control cycle"),
    ]


def _bench_scripted(repeats: int) -> list[BenchRow]:
    from anywherevla.policies.pick_place import base_frame
    from anywherevla.policies.scripted import ScriptedGraspPolicy
    from anywherevla.sim import HermesBotSim, HermesBotSimConfig
    from anywherevla.sim.detector import SimulatedDetector

    robot = HermesBotSim(
        HermesBotSimConfig(world="apartment", seed=0, scene="pickplace", use_base=False, camera_names=[])
    )
    robot.connect()
    try:
        sim, scene = robot.simulation, robot.pickplace
        detector = SimulatedDetector(sim)
        policy = ScriptedGraspPolicy(robot, detector)
        # Set-up only: the target where the simulator has it, 2 cm off, as a map's estimate would be.
        estimate = base_frame(sim.object_positions()[scene.target_index], sim.true_pose()) + [0.02, -0.01, 0.0]
        watch = simulator_stopwatch(sim, detector)
        plans = []
        try:
            policy.prepare(scene.target.cls, estimate)  # warm-up
            for _ in range(max(3, repeats // 3)):
                before, t = watch.total_s, time.perf_counter()
                policy.prepare(scene.target.cls, estimate)
                plans.append(time.perf_counter() - t - (watch.total_s - before))
        finally:
            watch.restore()
        steps = []
        observation = robot.get_observation()
        for _ in range(max(30, 3 * repeats)):
            t = time.perf_counter()
            action = policy.step(observation, TASK)
            steps.append(time.perf_counter() - t)
            robot.send_action(action)
            observation = robot.get_observation()
    finally:
        robot.disconnect()
    return [
        make_row("scripted policy step", steps, note="trajectory sample, every control period (15 Hz)"),
        make_row(
            "scripted plan (once per grasp)",
            plans,
            note="depth refinement + IK plan; the nav frame render and simulated detection excluded",
            periodic=False,
        ),
    ]


def build_tiny_smolvla_checkpoint(folder: str | Path, seed: int = 0) -> Path:
    """A tiny SmolVLA checkpoint with random weights and SmolVLA's real features, and its processors.

    Inputs: ``observation.state`` (6,) and cameras ``wrist``, ``base``, ``third_person`` at 3x480x640;
    output ``action`` (6,); normalisation stats of a joint range of about +-100 degrees. Returns the
    checkpoint folder (``folder/checkpoint``), loadable by ``LeRobotPolicyRunner``.
    """
    import torch
    from lerobot.configs.types import FeatureType, PolicyFeature
    from lerobot.policies import make_pre_post_processors
    from lerobot.policies.smolvla.modeling_smolvla import SmolVLAPolicy

    from anywherevla.policies.smolvla import CAMERA_SHAPE, SO101_JOINT_KEYS, VLA_CAMERAS
    from anywherevla.policies.tiny_vlm import build_tiny_vlm, tiny_smolvla_config

    folder = Path(folder)
    cfg = tiny_smolvla_config(build_tiny_vlm(folder / "tiny_vlm"))
    height, width, channels = CAMERA_SHAPE
    joints = len(SO101_JOINT_KEYS)
    cfg.input_features = {
        "observation.state": PolicyFeature(FeatureType.STATE, (joints,)),
        **{
            f"observation.images.{camera}": PolicyFeature(FeatureType.VISUAL, (channels, height, width))
            for camera in VLA_CAMERAS
        },
    }
    cfg.output_features = {"action": PolicyFeature(FeatureType.ACTION, (joints,))}
    torch.manual_seed(seed)
    policy = SmolVLAPolicy(cfg)
    stats = {
        key: {
            "mean": np.zeros(joints, np.float32),
            "std": np.full(joints, 30.0, np.float32),
            "min": np.full(joints, -100.0, np.float32),
            "max": np.full(joints, 100.0, np.float32),
        }
        for key in ("observation.state", "action")
    }
    preprocessor, postprocessor = make_pre_post_processors(cfg, dataset_stats=stats)
    checkpoint = folder / "checkpoint"
    policy.save_pretrained(checkpoint)
    preprocessor.save_pretrained(checkpoint)
    postprocessor.save_pretrained(checkpoint)
    return checkpoint


def _bench_smolvla(repeats: int) -> list[BenchRow]:
    from anywherevla.policies.smolvla import CAMERA_SHAPE, SO101_JOINT_KEYS, VLA_CAMERAS, LeRobotPolicyRunner

    with tempfile.TemporaryDirectory(prefix="anywherevla_bench_") as folder:
        checkpoint = build_tiny_smolvla_checkpoint(folder)
        # n_action_steps=1: the network runs at every step (no replay from an action chunk)
        runner = LeRobotPolicyRunner(checkpoint, "cpu", n_action_steps=1)
        rng = np.random.default_rng(0)
        observation = {key: float(v) for key, v in zip(SO101_JOINT_KEYS, rng.uniform(-30, 30, 6), strict=True)}
        observation.update({c: rng.integers(0, 256, CAMERA_SHAPE, dtype=np.uint8) for c in VLA_CAMERAS})
        runner.reset()
        samples = []
        for k in range(repeats + 2):
            runner.step(observation, TASK)
            if k >= 2:  # two warm-up steps
                samples.append(runner.last_step_s)
        parameters = sum(p.numel() for p in runner.policy.parameters())
    return [
        make_row(
            VLA_ROW,
            samples,
            PAPER_VLA,
            f"{parameters / 1e6:.2f} M parameters, random weights, 3 x 480x640 cameras, one inference a step "
            "(the paper: 450 M on a Jetson GPU)",
        )
    ]


def _bench_mission(sim_seconds: float, initial_turn: bool = True) -> tuple[list[BenchRow], dict]:
    from anywherevla.navigation.exploration.explorer import Explorer, ExplorerConfig
    from anywherevla.navigation.localization import KissIcpConfig, LocalizationConfig, make_pose_source
    from anywherevla.navigation.mapping.mapper import Mapper
    from anywherevla.navigation.motion.navigator import Navigator
    from anywherevla.sim import HermesBotSim, HermesBotSimConfig
    from anywherevla.sim.detector import SimulatedDetector
    from anywherevla.vocabulary import OBJECT_CLASSES

    robot = HermesBotSim(HermesBotSimConfig(world="apartment", seed=0, camera_names=[]))
    robot.connect()
    sim = robot.simulation
    try:
        localization = LocalizationConfig(kiss_icp=KissIcpConfig(max_threads=1))
        pose_source = make_pose_source(localization.source, robot, localization)
        detector = SimulatedDetector(sim)
        mapper = Mapper(robot, detector, pose_source, sorted(OBJECT_CLASSES))
        explorer = Explorer(
            robot,
            mapper,
            Navigator(robot, mapper),
            ExplorerConfig(max_time_s=sim_seconds, initial_turn=initial_turn),
        )

        watch = simulator_stopwatch(sim, detector)
        # SLAM: the pose source's update when it registers a new scan, the ray cast taken out
        slam: list[float] = []
        update = pose_source.update

        def timed_update():
            used, before, t = pose_source.stats.get("scans_used", 0), watch.total_s, time.perf_counter()
            pose = update()
            if pose_source.stats.get("scans_used", 0) > used:
                slam.append(time.perf_counter() - t - (watch.total_s - before))
            return pose

        pose_source.update = timed_update
        # Control cycles: from the end of one physics period to the end of the next
        cycles: list[float] = []
        simulator: list[float] = []
        periods: list[float] = []  # simulated seconds of each cycle
        mark = {"wall": None, "watch": 0.0, "clock": 0.0}
        physics = sim.step  # the stopwatch's wrapper

        def step_and_mark(duration_s):
            physics(duration_s)
            now = time.perf_counter()
            if mark["wall"] is not None:
                in_sim = watch.total_s - mark["watch"]
                cycles.append(now - mark["wall"] - in_sim)
                simulator.append(in_sim)
                periods.append(sim.time_s - mark["clock"])
            mark["wall"], mark["watch"], mark["clock"] = now, watch.total_s, sim.time_s

        sim.step = step_and_mark
        try:
            result = explorer.explore(target_class=None, radius_m=5.0)
        finally:
            del sim.step
            watch.restore()
            del pose_source.update
    finally:
        robot.disconnect()
    if not cycles or not slam:
        raise RuntimeError(f"the mission loop ran no control cycle ({result.reason} after {result.time_s:.1f} s)")
    robot_side_s = float(np.sum(cycles))
    mission = {
        "world": "apartment",
        "initial_turn": initial_turn,
        "reason": result.reason,
        "goals_reached": result.goals_reached,
        "distance_m": round(result.distance_m, 2),
        "cycles": len(cycles),
        "simulated_s": round(float(np.sum(periods)), 3),
        "control_period_s": round(float(np.median(periods)), 4),
        "robot_side_wall_s": round(robot_side_s, 3),
        "simulator_wall_s": round(float(np.sum(simulator)), 3),
        "slam_registrations": len(slam),
    }
    rows = [
        make_row("SLAM: KISS-ICP + wheel odometry, per scan", slam, PAPER_SLAM, "inside the mission run, one thread"),
        make_row(
            "mission loop (one control cycle)",
            cycles,
            note=(
                f"explorer in apartment, {result.time_s:.0f} simulated s ({result.reason}); pose, grids, semantic "
                "map, frontiers, navigator; rate = cycles / robot-side wall time"
            ),
            rate_hz=len(cycles) / robot_side_s,
        ),
        make_row(
            SIMULATOR_ROW,
            simulator,
            note="per control cycle: physics, LiDAR ray cast, nav RGB-D render, simulated detector",
            on_robot=False,
            rate_hz=len(simulator) / float(np.sum(simulator)),
        ),
    ]
    return rows, mission


# ----- entry points -------------------------------------------------------------------------------------


def machine_info() -> dict:
    """What the numbers were measured on."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    affinity = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    return {
        "cpu": cpu,
        "logical_cpus": os.cpu_count(),
        "cpus_used": affinity,
        "load_average_1min_at_start": None if load is None else round(load, 2),
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


def run_bench(repetitions: int = 30, quick: bool = False, pin_one_core: bool = True) -> dict:
    """Time every module on one core; returns {"machine", "repetitions", "quick", "rows", "summary"}.

    ``repetitions`` samples per module (the aggregation and the scripted plan take a third of it, the
    follower many steps per pass). The mission loop explores for 30 simulated seconds (10.5 s of them the
    initial turn in place); ``quick`` explores for 3 s without the turn, for a smoke test. The rows are
    the same either way.
    """
    if repetitions < 1:
        raise ValueError(f"repetitions must be >= 1, got {repetitions}")
    os.environ.setdefault("MUJOCO_GL", "egl")
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    started = time.perf_counter()
    with one_core(pin_one_core):
        machine = machine_info()
        # quick: 3 s of exploring without the initial 10.5 s turn in place
        mission_rows, mission = _bench_mission(3.0, initial_turn=False) if quick else _bench_mission(30.0)
        rows = [
            *_bench_lidar(repetitions),
            *mission_rows,
            *_bench_mapping(repetitions),
            *_bench_motion(repetitions),
            *_bench_scripted(repetitions),
            *_bench_smolvla(repetitions),
        ]
        import torch

        machine["torch_threads"] = torch.get_num_threads()
    order = {name: k for k, name in enumerate(ROW_NAMES)}
    rows.sort(key=lambda r: order[r.module])
    missing = set(ROW_NAMES) - {r.module for r in rows}
    if missing:
        raise RuntimeError(f"benchmark rows missing: {sorted(missing)}")
    checked = [r for r in rows if r.on_robot and r.periodic and r.module != VLA_ROW]
    slow = [r.module for r in checked if not r.meets_10hz]
    return {
        "machine": machine,
        "repetitions": repetitions,
        "quick": quick,
        "mission": mission,
        "wall_s": round(time.perf_counter() - started, 1),
        "rows": [r.to_dict() for r in rows],
        "summary": {
            "robot_modules_at_10hz_except_vla": not slow,
            "below_10hz": slow,
            "not_periodic": [r.module for r in rows if not r.periodic],
        },
    }


def print_table(report: dict, console=None) -> None:
    """The rows as a rich table, the paper's figures beside them."""
    from rich.console import Console
    from rich.table import Table

    if console is None:  # piped or captured: wide enough for one line a row
        console = Console() if sys.stdout.isatty() else Console(width=170)
    machine = report["machine"]
    cpus = machine.get("cpus_used")
    load = machine.get("load_average_1min_at_start")
    title = (
        f"anywherevla bench: {machine['cpu']}, CPUs {cpus} of {machine['logical_cpus']}, torch threads "
        f"{machine.get('torch_threads')}, load {load}, {report['repetitions']} repetitions"
        f"{' (quick)' if report['quick'] else ''}"
    )
    table = Table(title=title)
    for name, justify in (
        ("module", "left"),
        ("median ms", "right"),
        ("p95 ms", "right"),
        ("n", "right"),
        ("rate Hz", "right"),
        (">= 10 Hz", "center"),
        ("paper", "left"),
    ):
        table.add_column(name, justify=justify)
    for r in report["rows"]:
        digits = 3 if r["median_ms"] < 1 else 2
        ok = "yes" if r["meets_10hz"] else "no"
        if not r["on_robot"]:
            ok = f"({ok}, sim)"
        elif not r["periodic"]:
            ok = f"({ok}, once)"
        table.add_row(
            r["module"],
            f"{r['median_ms']:.{digits}f}",
            f"{r['p95_ms']:.{digits}f}",
            str(r["n"]),
            f"{r['rate_hz']:.1f}" if r["rate_hz"] < 1000 else f"{r['rate_hz']:.0f}",
            ok,
            r["paper"] or "",
        )
    console.print(table)
    summary = report["summary"]
    once = " and ".join(summary["not_periodic"])
    if summary["robot_modules_at_10hz_except_vla"]:
        console.print(
            "Every periodic module on the robot runs at 10 Hz or faster on one core "
            f"(not counted: the SmolVLA step; {once}, which runs once, not in a loop)."
        )
    else:
        console.print(f"Below 10 Hz: {', '.join(summary['below_10hz'])}")
