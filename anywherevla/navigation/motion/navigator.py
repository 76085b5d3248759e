"""Navigate to a pose: costmap, global plan, path following, replanning and recovery on the robot's clock.

What Nav2's ``NavigateToPose`` did for the paper's authors (NavFn + DWB), on the common robot
interface only, so it runs on the real HermesBot and in the simulator alike::

    navigator = Navigator(robot, mapper)
    result = navigator.navigate_to(Pose2D(3.0, 1.5, 0.0), timeout_s=120)
    result.success, result.reason        # True, "reached"

Each control cycle (0.1 s on ``robot.clock``):

1. ``mapper.step()`` integrates the new scan and gives the pose (``mapper.pose``);
2. the costmap is rebuilt from the grids; people and other moving obstacles tracked in the LiDAR
   scans (:mod:`.moving_obstacles`) add their keep-outs, timed: a cell is lethal only where the robot
   would not be through it well before the obstacle gets there (walking on, or back from a wall);
   a robot caught in an obstacle's way with no such way out steps aside to a refuge it reaches in time,
   preferring one that gives up little of the way to its goal;
3. replan every ``replan_period_s``, and at once when the path ahead crosses the lethal zone;
4. the follower turns pose + path into ``robot.send_base_velocity(v, w)``;
5. no progress for ``stuck_timeout_s``: a recovery (back off, rotate: chosen by name in the config),
   then a replan; after ``max_recoveries`` the navigation gives up. When replanning fails (a new
   obstacle closes the way, or the goal turns out to be in an obstacle), the robot stands still,
   mapping, and retries; after ``planning_patience_s`` a goal problem ends the navigation and any
   other failure runs a recovery.

The base is stopped (``robot.stop_base()``) however the navigation ends. Results carry a short
reason: ``"reached"``, ``"timeout"``, ``"stuck"``, or the planner's (``"no path"``,
``"goal in collision"``, ``"goal outside map"``, ...).

Planner, follower and recoveries are interchangeable (Nav2's plugins): pass any object with the
planner's ``plan(costmap, start_xy, goal_xy) -> Plan`` or the follower's
``reset()`` / ``step(pose, path, costmap, goal_yaw) -> (v, w, status)``; recoveries are looked up by
name in :data:`RECOVERIES` (add one with :func:`register_recovery`).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Protocol

import numpy as np

from anywherevla.navigation.motion.costmap import Costmap, CostmapConfig
from anywherevla.navigation.motion.follower import FollowerConfig, FollowStatus, RegulatedPurePursuit
from anywherevla.navigation.motion.moving_obstacles import (
    KeepOut,
    MovingObstacleConfig,
    MovingObstacleTracker,
    cell_centres,
    keep_out_deadlines,
    keep_out_mask,
    with_turns,
)
from anywherevla.navigation.motion.planner import (
    GOAL_IN_COLLISION,
    GOAL_IN_UNKNOWN,
    GOAL_OUTSIDE_MAP,
    DistanceField,
    GlobalPlanner,
    Plan,
    PlannerConfig,
)
from anywherevla.robots.interface import Pose2D, angle_wrap

logger = logging.getLogger(__name__)

REACHED = "reached"
TIMEOUT = "timeout"
STUCK = "stuck"
NO_MAP = "no map"
# Planning fails only because of a moving obstacle's keep-out (the static map has a way): wait.
MOVING_OBSTACLE = "moving obstacle in the way"
# Planning failures that moving the robot does not cure.
GOAL_FAILURES = frozenset({GOAL_IN_COLLISION, GOAL_IN_UNKNOWN, GOAL_OUTSIDE_MAP})


# ----- configuration and result -------------------------------------------------------------------------


@dataclass
class NavigatorConfig:
    """The navigation loop's settings (units in the names) and those of its parts."""

    # Control cycle on the robot's clock (the LiDAR's 10 Hz).
    control_period_s: float = 0.1
    # Replan this often even when the path stays clear (Nav2's 1 Hz replanning).
    replan_period_s: float = 1.0
    # A blocked path is replanned at once, but not more often than this.
    min_replan_interval_s: float = 0.3
    # A periodic replan replaces the path only when its cost is lower by this fraction (or the path is
    # blocked): no flip-flopping between two ways round a person.
    replan_improvement_ratio: float = 0.15
    # When replanning keeps failing this long (the robot standing still meanwhile): a goal problem
    # ("goal in collision", "goal outside map", "goal in unknown space") ends the navigation, any
    # other ("no path": a person in a door?) runs a recovery.
    planning_patience_s: float = 5.0
    # The path this far ahead of the robot is checked against the lethal zone every cycle.
    blocked_check_distance_m: float = 3.0
    # navigate_to's time limit when none is given.
    timeout_s: float = 180.0
    # Progress: the robot must move this far within stuck_timeout_s (turning to the goal's yaw at the
    # end counts as progress, turning elsewhere does not).
    progress_distance_m: float = 0.15
    stuck_timeout_s: float = 8.0
    # Recoveries when stuck, run in this order each time (names in RECOVERIES); then a replan.
    recovery_behaviors: tuple[str, ...] = ("back_off", "spin")
    # Give up after this many recoveries (reason: the last planning failure, else "stuck").
    max_recoveries: int = 3
    # back_off: drive backwards this far at this speed (skipped where the rear is blocked).
    backoff_distance_m: float = 0.20
    backoff_speed_mps: float = 0.10
    # spin: rotate in place this much (alternating direction) at this rate.
    spin_angle_rad: float = 1.57
    spin_speed_radps: float = 0.6
    # wait: stand still this long (a person may walk away).
    wait_s: float = 2.0
    # At the start, wait this long at most for the first scan to reach the grids.
    map_wait_s: float = 2.0
    # Evasion: a refuge from a moving obstacle's keep-out lies at least this much outside it, and at
    # most this far (path cost, metres) away; cells toward the obstacle cost this much more per metre.
    refuge_margin_m: float = 0.04
    refuge_max_cost_m: float = 6.0
    refuge_toward_penalty: float = 3.0
    # A refuge across the obstacle's line of travel (the robot would pass in front of it) costs this more
    refuge_cross_penalty_m: float = 6.0
    # The refuge is kept until a keep-out covers it by more than this (estimates jitter)
    refuge_hysteresis_m: float = 0.04
    # Timing against a moving obstacle: when the robot gets to a cell, on the cheapest way there (steps
    # costed at timing_cost_weight: the planner's 4 would overstate the time through a door, 0 hugs the
    # walls), at this speed (the follower slows near walls) after turning at this rate (forward or
    # backward, whichever is the smaller turn) and this reaction time.
    timing_speed_mps: float = 0.2
    timing_turn_speed_radps: float = 0.6
    timing_reaction_s: float = 0.5
    timing_cost_weight: float = 1.0
    # A walker is expected to turn round at the first wall on its line and come back along it.
    turns_at_walls: bool = True
    # Timed keep-out: a cell of a keep-out, or one an obstacle covers within the horizon (walking on, or
    # back from the wall it walks at), is lethal for planning only where the robot would get there less
    # than the margin before the obstacle does (the robot may cross a corridor ahead of a person, not in
    # front of it); off (0 passes), the whole keep-out is lethal. The cells the robot gets to too late
    # are closed and its arrival recomputed this many times (closing cells only delays the others).
    timed_keep_out_margin_s: float = 2.0
    timed_keep_out_horizon_s: float = 15.0
    timed_keep_out_passes: int = 2
    # Following a walker: a cell the obstacle walks through is open again to a robot that gets there at
    # least this long after the obstacle's keep-out has left it (arriving at the follower's top speed,
    # straight there) and the margin before it comes back from the wall. None: a cell stays lethal from the
    # moment the obstacle gets there (the robot waits for the walker to come back and pass).
    timed_keep_out_follow_margin_s: float | None = 1.0
    # Time-aware refuge: a cell no obstacle's line will cross, reached before the obstacle reaches any
    # cell on the way, with this much time to spare.
    refuge_time_margin_s: float = 1.0
    # A refuge less than this outside an obstacle's way (a strip along a corridor wall beside a person)
    # costs this many metres of path more: a doorway or a room beside the corridor is better.
    refuge_comfort_m: float = 0.3
    refuge_uncomfortable_penalty_m: float = 3.0
    # A refuge farther from the goal than the robot is now (path length on the costmap without keep-outs)
    # costs this many metres more per metre it gives up: of two refuges, the one ahead on the way keeps the
    # ground won (a doorway beside a corridor the robot must pass a walker in, rather than the one behind)
    refuge_goal_loss_weight: float = 1.0
    # A refuge the robot stalls short of (stuck_timeout_s without progress) is given up, and with it the
    # cells this close to it, for the rest of the navigation
    refuge_failed_radius_m: float = 0.3
    # Guard, the last word on every command whatever the plan (as Nav2's collision monitor stops a base
    # whose stop zone holds a point): the base does not drive toward a tracked walker (one that walks or
    # has walked) whose body is nearer its own than this, within this angle of the way it drives. A
    # refuge path is followed on the costmap without keep-outs: without the guard a robot backing up to a
    # refuge hit a person who had stopped behind it.
    walker_guard_m: float = 0.15
    walker_guard_half_angle_deg: float = 60.0
    costmap: CostmapConfig = field(default_factory=CostmapConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    follower: FollowerConfig = field(default_factory=FollowerConfig)
    moving_obstacles: MovingObstacleConfig = field(default_factory=MovingObstacleConfig)

    def __post_init__(self) -> None:
        subs = (
            ("costmap", CostmapConfig),
            ("planner", PlannerConfig),
            ("follower", FollowerConfig),
            ("moving_obstacles", MovingObstacleConfig),
        )
        for name, sub in subs:
            if isinstance(getattr(self, name), dict):
                setattr(self, name, sub(**getattr(self, name)))
        positive = (
            "control_period_s",
            "replan_period_s",
            "timeout_s",
            "stuck_timeout_s",
            "progress_distance_m",
            "timing_speed_mps",
            "timing_turn_speed_radps",
        )
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"NavigatorConfig.{name} must be a positive number, got {value!r}")
        if self.timed_keep_out_passes < 0:
            raise ValueError(
                f"NavigatorConfig.timed_keep_out_passes must be >= 0 (0: no timing), got {self.timed_keep_out_passes!r}"
            )
        follow = self.timed_keep_out_follow_margin_s
        if follow is not None and not (math.isfinite(follow) and follow >= 0):
            raise ValueError(
                "NavigatorConfig.timed_keep_out_follow_margin_s must be seconds >= 0 or None (never follow), "
                f"got {follow!r}"
            )
        if not (math.isfinite(self.walker_guard_m) and self.walker_guard_m >= 0):
            raise ValueError(f"NavigatorConfig.walker_guard_m must be metres >= 0, got {self.walker_guard_m!r}")
        if not 0 <= self.walker_guard_half_angle_deg <= 180:
            raise ValueError(
                "NavigatorConfig.walker_guard_half_angle_deg must be degrees in [0, 180], "
                f"got {self.walker_guard_half_angle_deg!r}"
            )
        if not (math.isfinite(self.refuge_goal_loss_weight) and self.refuge_goal_loss_weight >= 0):
            raise ValueError(
                f"NavigatorConfig.refuge_goal_loss_weight must be a number >= 0, got {self.refuge_goal_loss_weight!r}"
            )
        if not (math.isfinite(self.refuge_failed_radius_m) and self.refuge_failed_radius_m >= 0):
            raise ValueError(
                f"NavigatorConfig.refuge_failed_radius_m must be metres >= 0, got {self.refuge_failed_radius_m!r}"
            )
        if self.max_recoveries < 0:
            raise ValueError(f"NavigatorConfig.max_recoveries must be >= 0, got {self.max_recoveries!r}")
        self.recovery_behaviors = tuple(self.recovery_behaviors)
        unknown = [name for name in self.recovery_behaviors if name not in RECOVERIES]
        if unknown:
            raise ValueError(f"NavigatorConfig.recovery_behaviors: unknown {unknown}; known: {', '.join(RECOVERIES)}")


@dataclass(frozen=True)
class NavigationResult:
    """How a navigation ended.

    success: the goal was reached within the tolerances; reason: ``"reached"`` or why not;
    path_length_m: length of the first global plan (0 when none); time_s: on the robot's clock;
    replans: plans made after the first; recoveries: recovery runs; distance_travelled_m: what the
    base drove (by the pose); final_pose: the pose at the end (map frame).
    """

    success: bool
    reason: str
    path_length_m: float
    time_s: float
    replans: int
    recoveries: int
    distance_travelled_m: float = 0.0
    final_pose: Pose2D | None = None
    evasions: int = 0  # times the robot stepped out of a moving obstacle's way
    yielded_s: float = 0.0  # of time_s, spent stepping out of a walking obstacle's way or waiting for it

    def to_dict(self) -> dict:
        out = asdict(self)
        pose = self.final_pose
        out["final_pose"] = None if pose is None else {"x": pose.x, "y": pose.y, "yaw": pose.yaw}
        return out


class PathPlanner(Protocol):
    def plan(self, costmap: Costmap, start_xy, goal_xy) -> Plan: ...


class PathFollower(Protocol):
    def reset(self) -> None: ...

    def step(self, pose: Pose2D, path, costmap: Costmap | None = None, goal_yaw: float | None = None): ...


# ----- recoveries ---------------------------------------------------------------------------------------

Recovery = Callable[["NavigationRun"], None]
RECOVERIES: dict[str, Recovery] = {}


def register_recovery(name: str) -> Callable[[Recovery], Recovery]:
    """Decorator: make ``fn(run)`` a recovery behaviour called ``name`` (``run``: a :class:`NavigationRun`)."""

    def decorate(fn: Recovery) -> Recovery:
        RECOVERIES[name] = fn
        return fn

    return decorate


@register_recovery("back_off")
def back_off(run: NavigationRun) -> None:
    """Drive straight back ``backoff_distance_m``, checking the rear every cycle: it stops (or does not
    start) where that would go deeper into the lethal zone or into a moving obstacle's keep-out (a
    person standing behind a robot that got stuck before them)."""
    c = run.config
    start = run.pose
    limit = c.backoff_distance_m / max(c.backoff_speed_mps, 1e-3) * 2.0
    t0 = run.now()
    while run.now() - t0 < limit and not run.timed_out():
        pose = run.pose
        done = math.hypot(pose.x - start.x, pose.y - start.y)
        if done >= c.backoff_distance_m:
            break
        if _rear_blocked(run.costmap, pose, c.backoff_distance_m - done + 0.1):
            logger.debug("back_off stopped: the rear is blocked")
            break
        run.drive(-c.backoff_speed_mps, 0.0)
    run.drive_stop()


def _rear_blocked(costmap: Costmap, pose: Pose2D, distance_m: float) -> bool:
    """Whether backing straight up ``distance_m`` from ``pose`` enters a keep-out cell, or a lethal cell
    nearer an obstacle than the robot is now (from inside the lethal zone, moving away is allowed)."""
    heading = np.array([math.cos(pose.yaw), math.sin(pose.yaw)])
    behind = np.array([pose.x, pose.y]) - heading[None, :] * np.linspace(0.05, max(distance_m, 0.05), 6)[:, None]
    here_clearance = float(costmap.clearance_at([pose.x, pose.y]))
    deeper = costmap.is_lethal(behind) & (costmap.clearance_at(behind) < here_clearance)
    return bool(deeper.any() or costmap.in_keep_out(behind).any())


@register_recovery("spin")
def spin(run: NavigationRun) -> None:
    """Rotate in place ``spin_angle_rad``, alternating the direction from one recovery to the next."""
    c = run.config
    direction = 1.0 if run.recoveries % 2 == 0 else -1.0
    turned, last = 0.0, run.pose.yaw
    limit = c.spin_angle_rad / max(c.spin_speed_radps, 1e-3) * 2.0
    t0 = run.now()
    while turned < c.spin_angle_rad and run.now() - t0 < limit and not run.timed_out():
        run.drive(0.0, direction * c.spin_speed_radps)
        yaw = run.pose.yaw
        turned += abs(angle_wrap(yaw - last))
        last = yaw
    run.drive_stop()


@register_recovery("wait")
def wait(run: NavigationRun) -> None:
    """Stand still for ``wait_s``, mapping (a person in the way may walk on)."""
    t0 = run.now()
    while run.now() - t0 < run.config.wait_s and not run.timed_out():
        run.drive(0.0, 0.0)


# ----- the navigator ------------------------------------------------------------------------------------


class Navigator:
    """Drives the robot to goal poses on the mapper's grids; see the module docstring."""

    def __init__(
        self,
        robot,
        mapper,
        pose_source=None,
        config: NavigatorConfig | None = None,
        planner: PathPlanner | None = None,
        follower: PathFollower | None = None,
    ):
        """robot: the robot interface (``clock``, ``send_base_velocity``, ``stop_base``); mapper: anything
        with ``step()``, ``snapshot() -> GridSnapshot`` and ``pose`` (the map-frame pose after a step).

        pose_source: by default the pose is the mapper's; pass one (``update() -> Pose2D``, in the
        grids' frame) to drive on another. planner / follower: replace the default Dijkstra planner
        and regulated pure pursuit.
        """
        self.robot = robot
        self.mapper = mapper
        self.pose_source = pose_source
        self.config = config or NavigatorConfig()
        self.planner = planner if planner is not None else GlobalPlanner(self.config.planner)
        self.follower = follower if follower is not None else RegulatedPurePursuit(self.config.follower)
        self.tracker = MovingObstacleTracker(self.config.moving_obstacles, self.config.costmap.robot_radius_m)
        # the timing searches' own planner (timed keep-out, refuge): its costs are path lengths to time
        self.timing_planner = GlobalPlanner(PlannerConfig(cost_weight=self.config.timing_cost_weight))
        self.last_plan: Plan | None = None
        self.last_costmap: Costmap | None = None
        self.evasions = 0  # times the robot stepped out of a moving obstacle's way (all navigations)

    def navigate_to(
        self, goal, timeout_s: float | None = None, should_stop: Callable[[NavigationRun], str | None] | None = None
    ) -> NavigationResult:
        """Drive to ``goal``: a :class:`Pose2D` or ``(x, y, yaw | None)`` / ``(x, y)`` in the map frame.

        With a yaw, the robot turns in place to it at the end (0.16 rad); without, any heading will do.
        Returns when the goal is reached, the time runs out (``timeout_s``, default the config's), or
        planning or recovery gives up. The base is always stopped on return.

        should_stop(run) is called every control cycle; a returned string ends the run with that reason
        (the explorer uses it to stop when the target is found or a better frontier appears).
        """
        goal_xy, goal_yaw = _parse_goal(goal)
        timeout = self.config.timeout_s if timeout_s is None else float(timeout_s)
        if not (math.isfinite(timeout) and timeout > 0):
            raise ValueError(f"timeout_s must be a positive number, got {timeout_s!r}")
        run = NavigationRun(self, goal_xy, goal_yaw, timeout, should_stop)
        try:
            reason = run.execute()
        finally:
            self.robot.stop_base()
        result = run.result(reason)
        logger.info(
            "navigation to (%.2f, %.2f): %s after %.1f s, %d replans, %d recoveries",
            goal_xy[0],
            goal_xy[1],
            result.reason,
            result.time_s,
            result.replans,
            result.recoveries,
        )
        return result

    def plan_to(self, goal) -> Plan:
        """A plan from the current pose on the current map, without moving (calls ``mapper.step()`` once)."""
        goal_xy, _ = _parse_goal(goal)
        self.mapper.step()
        pose = self._read_pose()
        costmap = self.build_costmap(pose)
        return self.planner.plan(costmap, (pose.x, pose.y), goal_xy)

    def build_costmap(self, pose: Pose2D, snapshot=None) -> Costmap:
        """The costmap of the mapper's current grids, cropped around the known cells and the robot."""
        snapshot = self.mapper.snapshot() if snapshot is None else snapshot
        costmap = Costmap.from_snapshot(snapshot, self.config.costmap, include_xy=[pose.x, pose.y])
        self.last_costmap = costmap
        return costmap

    def track_moving_obstacles(self, snapshot) -> list[KeepOut]:
        """Feed the latest scan to the moving-obstacle tracker; the keep-outs now (none without a scan)."""
        read_scan = getattr(self.robot, "read_scan", None)
        pose = getattr(self.mapper, "pose", None)
        if not self.config.moving_obstacles.enabled or read_scan is None or pose is None:
            return []
        scan = read_scan()
        self.tracker.update(scan, pose.as_matrix() @ scan.lidar_to_base, snapshot, self.robot.clock.now())
        return self.tracker.keep_outs(self.robot.clock.now())

    def walkways(self, costmap: Costmap) -> np.ndarray | None:
        """The cells of ``costmap`` in a tracked moving obstacle's way: its keep-out disc's sweep along its
        line, walking on (and back from the wall it walks at, with ``turns_at_walls``); None when no
        obstacle is tracked. A goal there is one the robot cannot stand at for long. (A navigation run has
        the same for its static costmap as :attr:`NavigationRun.walkway`.)"""
        keep_outs = self.tracker.keep_outs(self.robot.clock.now()) if self.config.moving_obstacles.enabled else []
        if not keep_outs:
            return None
        return np.isfinite(keep_out_deadlines(self.turning(keep_outs, costmap), costmap))

    def turning(self, keep_outs: list[KeepOut], costmap: Costmap) -> list[KeepOut]:
        """The keep-outs as the navigator judges them: walkers turn at the first wall on their line, with
        ``turns_at_walls``."""
        return with_turns(keep_outs, costmap) if self.config.turns_at_walls else keep_outs

    def _read_pose(self) -> Pose2D:
        pose = self.pose_source.update() if self.pose_source is not None else self.mapper.pose
        if pose is None:
            raise RuntimeError("Navigator: no pose yet (the mapper has not stepped and no pose source is given)")
        return pose


class NavigationRun:
    """The state of one ``navigate_to`` call, and what a recovery behaviour may use.

    Read: ``pose`` (map frame), ``costmap`` (both refreshed every cycle), ``config`` (the navigator's),
    ``goal_xy`` / ``goal_yaw``, ``recoveries`` (done so far), ``yielded_s`` (the time spent so far stepping
    out of a walking obstacle's way or waiting for it to pass), ``remaining_path_length_m()``. Act:
    ``drive(v, w)`` commands the base for one control cycle (then maps and refreshes the pose),
    ``drive_stop()``; ``now()`` and ``timed_out()`` tell the time on the robot's clock.
    """

    def __init__(
        self,
        navigator: Navigator,
        goal_xy: np.ndarray,
        goal_yaw: float | None,
        timeout_s: float,
        should_stop: Callable[[NavigationRun], str | None] | None = None,
    ):
        self.navigator = navigator
        self.config = navigator.config
        self.robot = navigator.robot
        self.clock = navigator.robot.clock
        self.goal_xy, self.goal_yaw = goal_xy, goal_yaw
        self.timeout_s = timeout_s
        self.t0 = self.clock.now()
        self.next_tick = self.t0
        self.replans = 0
        self.recoveries = 0
        self.first_length_m = 0.0
        self.travelled_m = 0.0
        self.pose: Pose2D | None = None
        self.costmap: Costmap | None = None
        self.path: np.ndarray | None = None
        self.last_failure: str | None = None
        self.last_plan_s = -math.inf
        self.should_stop = should_stop
        # moving obstacles: keep-outs now, the costmap without them, and the refuge path while evading
        self.keep_outs: list[KeepOut] = []
        self.deadlines: np.ndarray | None = None  # per static-costmap cell: seconds until an obstacle covers it
        self.static_costmap: Costmap | None = None
        self.refuge_path: np.ndarray | None = None
        self.refuge_safe = False  # the refuge was chosen clear of every obstacle's way (not just outside)
        self.refuge_reverse = False  # the robot backs up to it (it lies behind)
        self.refuge_progress: tuple[Pose2D, float] | None = None  # where and when the robot last got on
        self.failed_refuges: list[np.ndarray] = []  # refuges the robot stalled on the way to
        self.evasions = 0
        self.yielded_s = 0.0  # time spent evading or waiting while a walking obstacle is tracked
        self.guarding = False  # the walker guard held the base back on the last command

    # -- the loop --
    def now(self) -> float:
        return self.clock.now()

    def timed_out(self) -> bool:
        return self.now() - self.t0 >= self.timeout_s

    def sense(self) -> None:
        """Map the latest scan, read the pose, track moving obstacles and rebuild the costmap (their
        keep-outs lethal in ``costmap``, not in ``static_costmap``)."""
        navigator = self.navigator
        navigator.mapper.step()
        pose = navigator._read_pose()
        if self.pose is not None:
            self.travelled_m += math.hypot(pose.x - self.pose.x, pose.y - self.pose.y)
        self.pose = pose
        snapshot = navigator.mapper.snapshot()
        keep_outs = navigator.track_moving_obstacles(snapshot)
        self.static_costmap = navigator.build_costmap(pose, navigator.tracker.without_trails(snapshot))
        self.keep_outs = navigator.turning(keep_outs, self.static_costmap)
        self.deadlines = keep_out_deadlines(self.keep_outs, self.static_costmap) if self.keep_outs else None
        self.costmap = self.static_costmap.with_keep_out(self._timed_keep_out())
        navigator.last_costmap = self.costmap

    @property
    def walkway(self) -> np.ndarray | None:
        """The static costmap's cells in a tracked moving obstacle's way (:meth:`Navigator.walkways`), from
        this cycle's deadlines; None when no obstacle is tracked."""
        return None if self.deadlines is None else np.isfinite(self.deadlines)

    def tick(self) -> None:
        """Wait for the next control cycle, then sense."""
        self.next_tick += self.config.control_period_s
        self.clock.sleep(max(0.0, self.next_tick - self.now()))
        self.next_tick = max(self.next_tick, self.now() - self.config.control_period_s)  # never catch up a backlog
        self.sense()

    def drive(self, v: float, w: float) -> None:
        """Command (v, w) for one control cycle (recoveries use this), through the walker guard
        (:func:`guarded_speed`): no driving at a walker close by, turning is left alone."""
        held = False
        if v != 0.0 and self.pose is not None:
            walkers = [
                t
                for t in self.navigator.tracker.tracks
                if t.walk_velocity is not None or t.speed_mps >= self.config.moving_obstacles.moving_speed_mps
            ]
            if walkers:
                now = self.now()
                guarded = guarded_speed(
                    self.pose,
                    v,
                    np.array([t.predicted(now) for t in walkers]),
                    np.array([t.radius_m for t in walkers]) + self.config.costmap.robot_radius_m,
                    self.config.walker_guard_m,
                    math.radians(self.config.walker_guard_half_angle_deg),
                )
                held = guarded == 0.0
                if held and not self.guarding:
                    logger.info("navigation: a walker close ahead of the way the base drives; not driving on")
                v = guarded
        self.guarding = held
        self.robot.send_base_velocity(float(v), float(w))
        self.tick()

    def drive_stop(self) -> None:
        self.robot.stop_base()

    def replan(self, blocked: bool = True) -> bool:
        """Plan from the current pose; False (and ``last_failure``) when the planner fails.

        blocked=False (a periodic replan of a clear path): the new path replaces the old one only
        when it is cheaper by ``replan_improvement_ratio``, when the planner can cost paths.
        """
        planner = self.navigator.planner
        plan = planner.plan(self.costmap, (self.pose.x, self.pose.y), self.goal_xy)
        self.navigator.last_plan = plan
        self.last_plan_s = self.now()
        if self.path is not None:
            self.replans += 1
        if not plan:
            self.last_failure = plan.reason
            if self._moving_obstacle_to_blame(plan.reason):
                self.last_failure = MOVING_OBSTACLE  # the way is there once the person has passed
            return False
        self.last_failure = None
        if self.path is None:
            self.first_length_m = plan.length_m
        elif not blocked and hasattr(planner, "path_cost"):
            ahead = self._path_ahead()
            current = planner.path_cost(self.costmap, np.concatenate([[[self.pose.x, self.pose.y]], ahead]))
            if plan.cost >= (1.0 - self.config.replan_improvement_ratio) * current:
                return True  # keep following the current path
        self.path = plan.path
        self.navigator.follower.reset()
        return True

    def execute(self) -> str:
        c = self.config
        # a new goal: the follower's latch from the last one ("position reached, turning to the yaw") would
        # hold off every replan while the first one fails for a walker, and the robot would stand till timeout
        self.navigator.follower.reset()
        self.sense()
        while not self.costmap.known.any() and self.now() - self.t0 < c.map_wait_s:
            self.tick()
        if not self.costmap.known.any():
            return NO_MAP
        if not self.replan() and self.last_failure != MOVING_OBSTACLE:
            return self.last_failure
        follower = self.navigator.follower
        checkpoint, checkpoint_s = self.pose, self.now()
        failing_since: float | None = None  # replanning has failed since then: the robot stands still
        blocked = False
        while True:
            if self.timed_out():
                return TIMEOUT
            if self.should_stop is not None:
                reason = self.should_stop(self)
                if reason:
                    return reason
            if self._endangered() or (self.refuge_path is not None and self._threatened()):
                started, walker = self.now(), self._walker_in_view()
                self.evade()
                self.yielded_s += (self.now() - started) if walker else 0.0
                checkpoint, checkpoint_s, failing_since = self.pose, self.now(), None
                continue
            if self.refuge_path is not None:  # the obstacle has passed: back to the goal
                self.refuge_path = None
                follower.reset()  # not "reached" (the refuge) while a replan to the goal fails
                if not self.replan():
                    failing_since = None if self.last_failure == MOVING_OBSTACLE else self.now()
            since_plan = self.now() - self.last_plan_s
            urgent = failing_since is not None or blocked or self._path_blocked()
            turning_at_goal = getattr(follower, "position_reached", False)  # only the goal yaw is left
            due = (urgent and since_plan >= c.min_replan_interval_s) or since_plan >= c.replan_period_s
            if due and not turning_at_goal:
                if self.replan(blocked=urgent):
                    failing_since = None
                elif self.last_failure == MOVING_OBSTACLE:
                    failing_since = None  # not the map's fault: stand and wait, however long
                elif failing_since is None:
                    failing_since = self.now()
            if self.last_failure == MOVING_OBSTACLE:
                started, walker = self.now(), self._walker_in_view()
                self.drive(0.0, 0.0)
                self.yielded_s += (self.now() - started) if walker else 0.0
                checkpoint, checkpoint_s = self.pose, self.now()
                continue
            if failing_since is not None:
                if self.now() - failing_since >= c.planning_patience_s:
                    if self.last_failure in GOAL_FAILURES or self.recoveries >= c.max_recoveries:
                        return self.last_failure
                    self.recover()
                    failing_since = None if self.last_failure is None else self.now()
                else:
                    self.drive(0.0, 0.0)
                checkpoint, checkpoint_s = self.pose, self.now()
                continue
            v, w, status = follower.step(self.pose, self.path, self.costmap, self.goal_yaw)
            if status == FollowStatus.REACHED:
                return REACHED
            blocked = status == FollowStatus.BLOCKED
            self.drive(v, w)
            if turning_at_goal or _moved(checkpoint, self.pose, c.progress_distance_m):
                checkpoint, checkpoint_s = self.pose, self.now()
            elif self.now() - checkpoint_s >= c.stuck_timeout_s:
                if self.recoveries >= c.max_recoveries:
                    return self.last_failure or STUCK
                self.recover()
                failing_since = None if self.last_failure is None else self.now()
                checkpoint, checkpoint_s = self.pose, self.now()

    # -- moving obstacles --
    def _walker_in_view(self) -> bool:
        """Whether a tracked obstacle walks (or has just stopped walking): time spent making way for one is
        ``yielded_s``; a standing one (a chair the tracker cannot tell from a person) does not count."""
        return any(k.speed_mps > 0.0 for k in self.keep_outs)

    def _endangered(self) -> bool:
        """Whether the robot stands in a moving obstacle's way without a way out ahead of it.

        In the way: inside a keep-out, or (timed) where an obstacle gets within ``timed_keep_out_horizon_s``.
        No way out: no path, the last replan failed, or the path ahead (``blocked_check_distance_m``)
        enters a keep-out cell it would reach too late (:meth:`_timed_keep_out`). Without timing, being
        inside a keep-out is enough."""
        c = self.config
        here = np.array([self.pose.x, self.pose.y])
        timed = c.timed_keep_out_passes > 0
        reach_s = np.array([float(k.time_to_reach(here)) for k in self.keep_outs])
        in_way = any(bool(k.contains(here)) for k in self.keep_outs) or (
            timed and bool(np.any(reach_s <= c.timed_keep_out_horizon_s))
        )
        if not in_way:
            return False
        # covered now (a standing person's disc, or one walking at it that close): no timing helps
        if not timed or np.any(reach_s <= 0.0) or self.path is None or self.last_failure is not None:
            return True
        return bool(self.costmap.in_keep_out(self._path_ahead(self.config.blocked_check_distance_m)).any())

    def evade(self) -> None:
        """One control cycle out of a moving obstacle's way: follow the path to a refuge (:meth:`_refuge`:
        one reached in time and clear of every obstacle's way, else the nearest cell outside the
        keep-outs), backing up when it lies behind, or wait there. A refuge the robot stalls short of, or
        whose way the walker guard closed (a person stopped on it), is given up for another; so is one the
        robot has got to that lies in an obstacle's way after all (:meth:`_in_way_at_refuge`)."""
        navigator = self.navigator
        follower = navigator.follower
        if self.refuge_path is not None and (self.guarding or self._refuge_stalled()):
            end = self.refuge_path[-1]
            logger.info("navigation: no way on to the refuge (%.2f, %.2f); choosing another", end[0], end[1])
            self.failed_refuges.append(end.copy())
            self.refuge_path = None
        elif self.refuge_path is not None and self._in_way_at_refuge():
            end = self.refuge_path[-1]
            logger.info("navigation: the refuge (%.2f, %.2f) is in a walker's way; choosing another", end[0], end[1])
            self.failed_refuges.append(end.copy())
            self.refuge_path = None
        if self.refuge_path is None or self._refuge_unsafe():
            self.refuge_path = self._refuge()
            follower.reset()
            self.refuge_reverse = self.refuge_path is not None and _behind(self.pose, self.refuge_path)
            self.refuge_progress = (self.pose, self.now())
            if self.refuge_path is not None:
                self.evasions += 1
                navigator.evasions += 1
                end = self.refuge_path[-1]
                logger.info(
                    "navigation: stepping out of a moving obstacle's way, (%.2f, %.2f) -> (%.2f, %.2f)",
                    self.pose.x,
                    self.pose.y,
                    end[0],
                    end[1],
                )
        if self.refuge_path is None:
            self.drive(0.0, 0.0)  # nowhere to go: stand still (the obstacle sees a still robot)
            return
        if self.refuge_reverse:  # backing up is a unicycle facing the other way: follow as that one
            pose = self.pose
            backward = Pose2D(pose.x, pose.y, pose.yaw + math.pi)
            v, w, status = follower.step(backward, self.refuge_path, self.static_costmap)
            v = -v
        else:
            v, w, status = follower.step(self.pose, self.refuge_path, self.static_costmap, None)
        if status in (FollowStatus.REACHED, FollowStatus.BLOCKED):
            v, w = 0.0, 0.0
        self.drive(v, w)
        self.last_plan_s = -math.inf  # replan to the goal as soon as the way is clear

    def _moving_obstacle_to_blame(self, reason: str) -> bool:
        """Whether a planning failure is a moving obstacle's doing: its keep-out closes the way the static
        map leaves open, or it stands on (or has just walked over) the goal."""
        if not self.keep_outs and not self.navigator.tracker.tracks:
            return False
        if reason == GOAL_IN_COLLISION:
            reach = self.static_costmap.lethal_distance_m + self.config.refuge_margin_m
            for track in self.navigator.tracker.tracks:
                trail = np.array(track.positions)
                if np.min(np.linalg.norm(trail - self.goal_xy, axis=1)) < track.radius_m + reach:
                    return True
        if not self.keep_outs:
            return False
        return bool(self.navigator.planner.plan(self.static_costmap, (self.pose.x, self.pose.y), self.goal_xy))

    def _refuge_stalled(self) -> bool:
        """Whether the robot, short of its refuge, has not moved ``progress_distance_m`` for
        ``stuck_timeout_s`` (the follower finds the last stretch blocked: a refuge squeezed against a wall)."""
        c = self.config
        pose, since = self.refuge_progress
        if _moved(pose, self.pose, c.progress_distance_m):
            self.refuge_progress = (self.pose, self.now())
            return False
        end = self.refuge_path[-1]
        short = math.hypot(self.pose.x - end[0], self.pose.y - end[1]) > 2 * c.follower.goal_tolerance_m
        return short and self.now() - since >= c.stuck_timeout_s

    def _in_way_at_refuge(self) -> bool:
        """Whether the robot stands at its refuge (within twice the goal tolerance) inside a keep-out.

        A refuge is kept while a keep-out covers it by less than ``refuge_hysteresis_m``, so that estimates
        jittering about its edge do not swap refuges every cycle; a person's line shifts by more than that
        as it walks on. One chosen 0.59 m beside a person's line (0.53 m keep-out) was 0.47 m beside it,
        when the person had stopped for the robot standing there: a person stops for a robot within
        0.48 m of its way. Both stood until the navigation gave up."""
        end = self.refuge_path[-1]
        here = np.array([self.pose.x, self.pose.y])
        if float(np.hypot(*(here - end))) > 2 * self.config.follower.goal_tolerance_m:
            return False
        return any(bool(k.contains(here)) for k in self.keep_outs)

    def _not_failed(self, costmap: Costmap) -> np.ndarray:
        """Cells farther than ``refuge_failed_radius_m`` from every refuge the robot stalled on the way to."""
        ok = np.ones(costmap.shape, dtype=bool)
        centres = cell_centres(costmap) if self.failed_refuges else None
        for end in self.failed_refuges:
            ok &= np.linalg.norm(centres - end, axis=-1) > self.config.refuge_failed_radius_m
        return ok

    def _refuge_unsafe(self) -> bool:
        """Whether the refuge is no place to stand any more: a keep-out covers it (by more than the
        hysteresis), an obstacle's way now crosses it (one chosen clear of them), or the static map's
        lethal zone has grown over it (a wall's cells sharpen as the robot comes near: the follower stops
        short, blocked, where it stands in the walker's way)."""
        c = self.config
        end = self.refuge_path[-1]
        if bool(self.static_costmap.is_lethal(end)):
            return True
        if any(bool(k.contains(end, -c.refuge_hysteresis_m)) for k in self.keep_outs):
            return True
        if self.refuge_safe:  # chosen clear of every obstacle's way: is it still?
            widened = self._widened(c.refuge_margin_m - c.refuge_hysteresis_m)
            return any(bool(np.isfinite(k.time_to_reach(end))) for k in widened)
        return False

    def _refuge(self) -> np.ndarray | None:
        """The path to a refuge: one no obstacle's way will cross, reached in time
        (:meth:`_safe_refuge`); failing that the nearest cell outside every keep-out (cells toward the
        obstacle cost more, those across its way more still, and those farther from the goal more too)."""
        loss = self._goal_loss()  # one distance field from the goal serves both searches
        path = self._safe_refuge(loss)
        self.refuge_safe = path is not None
        if path is not None:
            return path
        c = self.config
        costmap = self.static_costmap
        field_ = self.navigator.planner.distance_field(costmap, (self.pose.x, self.pose.y))
        if not field_.ok:
            return None
        costs = field_.costs
        unsafe = costmap.lethal | keep_out_mask(self.keep_outs, costmap, c.refuge_margin_m) | ~self._not_failed(costmap)
        score = np.where(np.isfinite(costs) & ~unsafe & (costs <= c.refuge_max_cost_m), costs, np.inf)
        if not np.isfinite(score).any():
            return None
        rows, cols = np.nonzero(np.isfinite(score))
        xy = costmap.cell_to_world(np.stack([rows, cols], axis=1))
        here = np.array([self.pose.x, self.pose.y])
        penalty = np.zeros(len(xy))
        for k in self.keep_outs:
            if k.contains(here):  # moving toward the obstacle that comes is worse than moving away
                penalty += c.refuge_toward_penalty * np.maximum(k.along(here) - k.along(xy), 0.0)
                side = float(k.across(here))
                if abs(side) > c.refuge_margin_m:  # and crossing in front of it worse still
                    penalty += np.where(np.sign(k.across(xy)) != np.sign(side), c.refuge_cross_penalty_m, 0.0)
        if loss is not None:
            penalty += loss[rows, cols]
        best = int(np.argmin(score[rows, cols] + penalty))
        plan = field_.path_to(xy[best])
        return plan.path if plan else None

    def _safe_refuge(self, loss: np.ndarray | None = None) -> np.ndarray | None:
        """The path to the cheapest cell that no obstacle walking on along its line will come within its
        keep-out radius (+ ``refuge_margin_m``) of, on a way whose every cell the robot reaches before
        the obstacle does (:meth:`_too_late`, with ``refuge_time_margin_s`` to spare); None when there is
        none within ``refuge_max_cost_m``. Cheapest: path length, plus the penalties for a refuge close
        beside an obstacle's way and ``loss``, for one farther from the goal (:meth:`_goal_loss`)."""
        c = self.config
        costmap = self.static_costmap
        late, field_ = self._too_late(self.deadlines, c.refuge_time_margin_s, passes=4)
        if field_ is None:
            return None
        clear = np.isinf(keep_out_deadlines(self._widened(c.refuge_margin_m), costmap))
        comfortable = np.isinf(keep_out_deadlines(self._widened(c.refuge_comfort_m), costmap))
        costs = field_.costs
        ok = np.isfinite(costs) & clear & ~costmap.lethal & ~late & (costs <= c.refuge_max_cost_m)
        ok &= self._not_failed(costmap)
        if not ok.any():
            return None
        score = np.where(ok, costs + np.where(comfortable, 0.0, c.refuge_uncomfortable_penalty_m), np.inf)
        if loss is not None:
            score += loss
        best = np.unravel_index(int(np.argmin(score)), score.shape)
        plan = field_.path_to(costmap.cell_to_world(np.array(best)))
        return plan.path if plan else None

    def _goal_loss(self) -> np.ndarray | None:
        """Per static-costmap cell: ``refuge_goal_loss_weight`` times how much farther from the goal (path
        length without keep-outs) a refuge there is than the robot's cell; None when the weight is 0 or the
        goal or the robot is off the goal's distance field."""
        weight = self.config.refuge_goal_loss_weight
        if weight <= 0:
            return None
        field_ = self.navigator.timing_planner.distance_field(self.static_costmap, self.goal_xy)
        if not field_.ok:
            return None
        here = self.static_costmap.world_to_cell(np.array([self.pose.x, self.pose.y]))
        if not self.static_costmap.contains_cell(here) or not np.isfinite(field_.costs[here[0], here[1]]):
            return None
        return weight * np.maximum(field_.costs - field_.costs[here[0], here[1]], 0.0)

    def _timed_keep_out(self) -> np.ndarray | None:
        """The keep-out cells lethal for planning: all of them, or with ``timed_keep_out_passes`` those of
        the keep-outs and of what the obstacles cover within ``timed_keep_out_horizon_s`` (walking on, and
        back from a wall) that the robot would reach less than ``timed_keep_out_margin_s`` before the
        obstacle does, and, with ``timed_keep_out_follow_margin_s``, not after it has passed and before
        it comes back (:meth:`_too_late`)."""
        mask = keep_out_mask(self.keep_outs, self.static_costmap)
        c = self.config
        if mask is None or c.timed_keep_out_passes <= 0:
            return mask
        mask |= self.deadlines <= c.timed_keep_out_horizon_s
        deadlines = np.where(mask, self.deadlines, np.inf)
        windows = None
        if c.timed_keep_out_follow_margin_s is not None:
            xy = cell_centres(self.static_costmap)
            windows = []
            for k in self.keep_outs:
                enter, leave, back = k.passes(xy)
                windows.append((np.where(mask, enter, np.inf), leave, np.where(mask, back, np.inf)))
        late, field_ = self._too_late(deadlines, c.timed_keep_out_margin_s, c.timed_keep_out_passes, windows)
        return mask if field_ is None else mask & late

    def _too_late(
        self, deadlines: np.ndarray, margin_s: float, passes: int, windows: list[tuple] | None = None
    ) -> tuple[np.ndarray, DistanceField | None]:
        """The cells of the static costmap the robot would reach later than ``margin_s`` before their
        ``deadlines`` (seconds until an obstacle covers them), and the distance field that avoids them
        (None when the robot's cell is off the map).

        With ``windows`` (per obstacle, per cell: when it enters, leaves and comes back, :meth:`KeepOut.passes`,
        in place of the deadlines), a cell is also open to a robot that gets there, at the earliest,
        ``timed_keep_out_follow_margin_s`` after the obstacle has left it, and, at the latest, ``margin_s``
        before it comes back: behind a walker. The earliest arrival is the straight line at the follower's
        top speed, with no reaction and no turn.

        Arrival: ``timing_reaction_s``, the turn toward the cell at ``timing_turn_speed_radps`` (forward or
        backward, :meth:`evade` reverses), then the cheapest way at ``timing_speed_mps``. Dijkstra with
        deadlines, by passes: the cells reached too late are closed and the search repeated (closing cells
        only delays the others), until nothing changes or ``passes`` searches have been made. The robot's
        own cell is never late.
        """
        c = self.config
        costmap = self.static_costmap
        here = np.array([self.pose.x, self.pose.y])
        root = costmap.world_to_cell(here)
        to_cells = cell_centres(costmap) - here
        off = np.abs(angle_wrap(np.arctan2(to_cells[..., 1], to_cells[..., 0]) - self.pose.yaw))
        turn_s = np.minimum(off, math.pi - off) / c.timing_turn_speed_radps
        if windows is not None:
            earliest = np.hypot(to_cells[..., 0], to_cells[..., 1]) / c.follower.max_linear_speed_mps
        planner = self.navigator.timing_planner
        late = np.zeros(costmap.shape, dtype=bool)
        for _ in range(passes):
            field_ = planner.distance_field(costmap.with_keep_out(late), here)
            if not field_.ok:
                return late, None
            arrival = c.timing_reaction_s + turn_s + field_.costs / c.timing_speed_mps
            if windows is None:
                unsafe = arrival > deadlines - margin_s
            else:
                unsafe = np.zeros(costmap.shape, dtype=bool)
                for enter, leave, back in windows:
                    behind = (earliest > leave + c.timed_keep_out_follow_margin_s) & (arrival < back - margin_s)
                    unsafe |= (arrival > np.minimum(enter, back) - margin_s) & ~behind
            now_late = late | (np.isfinite(arrival) & unsafe)
            if costmap.contains_cell(root):
                now_late[root[0], root[1]] = False
            if np.array_equal(now_late, late):
                return late, field_
            late = now_late
        field_ = planner.distance_field(costmap.with_keep_out(late), here)
        return late, field_ if field_.ok else None

    def _widened(self, extra_m: float) -> list[KeepOut]:
        return [replace(k, radius_m=k.radius_m + extra_m) for k in self.keep_outs]

    def _threatened(self) -> bool:
        """Whether an obstacle walking on will still pass within its keep-out radius (+ ``refuge_comfort_m``)
        of the robot (on its way back from a wall: within ``timed_keep_out_horizon_s``): an evasion under
        way goes on to its refuge until then."""
        here = np.array([self.pose.x, self.pose.y])
        horizon_s = self.config.timed_keep_out_horizon_s
        for k in self._widened(self.config.refuge_comfort_m):
            t = float(replace(k, turn_m=math.inf).time_to_reach(here))
            if math.isfinite(t) or float(k.time_to_reach(here)) <= horizon_s:
                return True
        return False

    def recover(self) -> None:
        """Run the configured recovery behaviours, then replan."""
        logger.info("navigation stuck at (%.2f, %.2f): recovery %d", self.pose.x, self.pose.y, self.recoveries + 1)
        self.robot.stop_base()
        for name in self.config.recovery_behaviors:
            if self.timed_out():
                break
            RECOVERIES[name](self)
        self.recoveries += 1
        self.replan()

    def remaining_path_length_m(self) -> float | None:
        """Metres left along the current path, from the robot (None while there is no path)."""
        ahead = self._path_ahead()
        if len(ahead) == 0:
            return None
        to_path = math.hypot(ahead[0, 0] - self.pose.x, ahead[0, 1] - self.pose.y)
        return to_path + float(np.linalg.norm(np.diff(ahead, axis=0), axis=1).sum())

    def _path_ahead(self, distance_m: float = math.inf) -> np.ndarray:
        """The current path from the follower's progress on (the whole path if it cannot tell), its first
        ``distance_m`` only."""
        follower = self.navigator.follower
        if self.path is None:
            return np.zeros((0, 2))
        remaining = follower.remaining_path() if hasattr(follower, "remaining_path") else None
        ahead = self.path if remaining is None or len(remaining) == 0 else remaining
        if math.isfinite(distance_m):
            steps = np.linalg.norm(np.diff(ahead, axis=0), axis=1)
            ahead = ahead[: int(np.searchsorted(np.cumsum(steps), distance_m)) + 2]
        return ahead

    def _path_blocked(self) -> bool:
        """Whether the path ahead (``blocked_check_distance_m``) now crosses the lethal zone."""
        ahead = self._path_ahead(self.config.blocked_check_distance_m)
        if len(ahead) == 0:
            return False
        lethal = self.costmap.is_lethal(ahead)
        if not lethal.any():
            return False
        # the part of the path still inside the lethal zone the robot is in (pushed near a wall) is fine
        first_clear = int(np.argmax(~lethal)) if (~lethal).any() else len(lethal)
        return bool(lethal[first_clear:].any())

    def result(self, reason: str) -> NavigationResult:
        return NavigationResult(
            success=reason == REACHED,
            reason=reason,
            path_length_m=float(self.first_length_m),
            time_s=float(self.now() - self.t0),
            replans=self.replans,
            recoveries=self.recoveries,
            distance_travelled_m=float(self.travelled_m),
            final_pose=self.pose,
            evasions=self.evasions,
            yielded_s=float(self.yielded_s),
        )


# ----- helpers ------------------------------------------------------------------------------------------


def _parse_goal(goal) -> tuple[np.ndarray, float | None]:
    if isinstance(goal, Pose2D):
        xy, yaw = (goal.x, goal.y), goal.yaw
    elif isinstance(goal, Sequence | np.ndarray) and len(goal) in (2, 3):
        xy, yaw = (goal[0], goal[1]), (goal[2] if len(goal) == 3 else None)
    else:
        raise ValueError(f"goal must be a Pose2D or (x, y[, yaw | None]) in metres and radians, got {goal!r}")
    try:
        point = np.array([float(xy[0]), float(xy[1])])
        yaw = None if yaw is None else float(yaw)
    except (TypeError, ValueError) as error:
        raise ValueError(f"goal must hold numbers, got {goal!r}") from error
    if not np.all(np.isfinite(point)) or (yaw is not None and not math.isfinite(yaw)):
        raise ValueError(f"goal must be finite, got {goal!r}")
    return point, yaw


def guarded_speed(
    pose: Pose2D,
    v: float,
    obstacles_xy: np.ndarray,
    contact_m: np.ndarray,
    guard_m: float,
    half_angle_rad: float,
) -> float:
    """``v``, or 0 when the base would drive toward an obstacle it is within ``guard_m`` of touching: one
    whose centre (``obstacles_xy``, (K, 2)) is nearer than ``contact_m`` (K,) + ``guard_m`` (its radius
    plus the robot's is ``contact_m``) and within ``half_angle_rad`` of the way the base drives (its
    heading, or behind it when ``v`` < 0)."""
    if v == 0.0 or len(obstacles_xy) == 0:
        return v
    offsets = np.asarray(obstacles_xy, dtype=np.float64).reshape(-1, 2) - [pose.x, pose.y]
    heading = pose.yaw if v > 0 else pose.yaw + math.pi
    off = np.abs(angle_wrap(np.arctan2(offsets[:, 1], offsets[:, 0]) - heading))
    close = np.linalg.norm(offsets, axis=1) < np.asarray(contact_m, dtype=np.float64) + guard_m
    return 0.0 if bool(np.any(close & (off <= half_angle_rad))) else v


def _behind(pose: Pose2D, path: np.ndarray, look_m: float = 0.4) -> bool:
    """Whether the path's first ``look_m`` leads off behind the robot (more than 90 degrees off its heading)."""
    here = np.array([pose.x, pose.y])
    far = np.flatnonzero(np.linalg.norm(path - here, axis=1) >= look_m)
    if len(far) == 0:
        far = [len(path) - 1]
    d = path[far[0]] - here
    return bool(d @ np.array([math.cos(pose.yaw), math.sin(pose.yaw)]) < 0.0)


def _moved(a: Pose2D, b: Pose2D, distance_m: float) -> bool:
    return math.hypot(b.x - a.x, b.y - a.y) >= distance_m


__all__ = [
    "RECOVERIES",
    "NavigationResult",
    "NavigationRun",
    "Navigator",
    "NavigatorConfig",
    "PathFollower",
    "PathPlanner",
    "guarded_speed",
    "register_recovery",
]
