"""The mission: one task graph carried out on a mobile manipulator, phase by phase.

    explore -> approach -> manipulate -> deliver

- explore: frontier exploration (Algorithm 2) conditioned on the target, until the semantic map holds an
  instance that satisfies the command's relations ("the bottle on the table") above the confidence
  threshold; skipped when the map already has one (several commands in one session share the map).
- approach: the approach pose at the support surface's edge, driven to with the navigator; a failed
  drive is retried once from another edge candidate. An instance the arm cannot reach (no grasp at its
  height, no free edge of its surface with it in reach) is set aside and exploration resumes for another.
- close look: at the approach pose, the target is detected again at close range; when it is not where the
  map put it, the instance is set aside and exploration resumes.
- manipulate (:mod:`anywherevla.mission.manipulate_phase`): the policy (scripted grasp or a LeRobot
  checkpoint such as SmolVLA) at 15 Hz with the graph's prompt; success on the robot's own evidence
  (:mod:`anywherevla.mission.place_check`): the navigation camera sees the object in the box on the deck, its
  old place is empty and the gripper holds nothing. An object that fell is looked for again and, where the
  arm reaches it, taken from there; retried once. A learned policy's run ends as soon as the check sees the
  object in the box after the gripper let go.
- deliver: drive to the final location ("me": where the command was given).

It uses the robot interface of :mod:`anywherevla.robots.interface` and LeRobot's ``get_observation`` /
``send_action`` only, so it runs unchanged on the simulator and the real robot. Every phase has a timeout
and ends with a reason.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from anywherevla.mission.manipulate_phase import ManipulatePhase
from anywherevla.mission.place_check import PlaceCheck, PlaceCheckConfig
from anywherevla.mission.report import MissionReport, PhaseResult
from anywherevla.navigation.approach import ApproachConfig, approach_pose
from anywherevla.navigation.exploration.explorer import Explorer, ExplorerConfig
from anywherevla.navigation.footprint import FootprintConfig
from anywherevla.navigation.mapping.mapper import Mapper
from anywherevla.navigation.mapping.semantic_map import SemanticObject
from anywherevla.navigation.motion.navigator import Navigator, NavigatorConfig
from anywherevla.perception.close_look import object_points_near
from anywherevla.policies.pick_place import MotionCheck, PickPlaceConfig, base_frame
from anywherevla.robots.interface import Pose2D
from anywherevla.task import Grounder, NamedRoom, TaskGraph
from anywherevla.task.grounding import room_matches

logger = logging.getLogger(__name__)


@dataclass
class MissionConfig:
    """The mission's settings and those of its parts. The exploration radius R_e around where the command
    was given is the frontier selection's (``explorer.frontier.exploration_radius_m``); the robot's
    footprint is shared by the navigator (costmap, tracker, walker guard) and the approach, and must be
    the mapper's (``Mapper(..., footprint=config.footprint)``)."""

    explore_timeout_s: float = 300.0
    approach_timeout_s: float = 90.0
    manipulate_timeout_s: float = 40.0
    deliver_timeout_s: float = 120.0
    approach_attempts: int = 2  # the first edge candidate, then another
    # Instances of the target tried (each one set aside, out of reach or not confirmed by the close look,
    # sends the robot back to exploring) before the mission gives up
    max_instances_tried: int = 3
    manipulate_attempts: int = 2  # one retry
    # The close look at the approach pose: how long to map, and how far the object may be from the estimate
    close_look_s: float = 1.5
    close_look_radius_m: float = 0.15
    close_look_min_points: int = 25
    # ... then detect in up to this many navigation frames, this far apart (seconds), until one confirms it: a
    # detector misses an object in a single frame now and then, and one miss must not set the target aside
    close_look_frames: int = 5
    close_look_frame_period_s: float = 0.2
    # After the pick, the object is gone from its place when fewer depth points than this remain there
    gone_max_points: int = 15
    # The place's verification after the policy ran (camera, gripper), the search for a fallen object, and the
    # learned phase's early stop
    place_check: PlaceCheckConfig = field(default_factory=PlaceCheckConfig)
    # Two approach poses this close are the same candidate (a retry must pick another)
    approach_retry_separation_m: float = 0.15
    # The robot counts as at the user when within this distance of the command's pose
    deliver_tolerance_m: float = 0.3
    footprint: FootprintConfig = field(default_factory=FootprintConfig)
    explorer: ExplorerConfig = field(default_factory=ExplorerConfig)
    navigator: NavigatorConfig = field(default_factory=NavigatorConfig)
    approach: ApproachConfig = field(default_factory=ApproachConfig)


class _GoalLog(Navigator):
    """The navigator, remembering every goal it was given (the map picture shows the frontiers visited)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.goals: list[tuple[float, float, bool]] = []  # (x, y, reached)

    def navigate_to(self, goal, timeout_s=None, should_stop=None):
        result = super().navigate_to(goal, timeout_s=timeout_s, should_stop=should_stop)
        x, y = (goal.x, goal.y) if isinstance(goal, Pose2D) else (goal[0], goal[1])
        self.goals.append((float(x), float(y), bool(result.success)))
        return result


class Mission:
    """Runs task graphs on one robot; the map (and what was explored) carries over between commands.

    robot: a connected mobile manipulator; mapper: its :class:`Mapper` (detector, pose source, grids);
    policy_factory: ``(robot) -> policy`` with the runner protocol (``reset``, ``step(obs, task)``), and,
    for the scripted policy, ``prepare(class, estimate_base)`` and ``done``; rooms: the floor plan's named
    rooms in the map frame (for "the can in the kitchen"); on_tick(mission): called about every control
    cycle (progress display, evaluation); motion: the pick-and-place motion the arm makes at the approach
    pose (the scripted policy's, which the learned policies imitate): the approach only takes a pose from
    which all of its waypoints are solvable; executor: the robot side's loops (:mod:`anywherevla.runtime`:
    the mapper's mapping and detection loops; the navigator adds its control loop), started for each command
    and stopped after it (None: a lockstep executor on ``robot.clock`` with a mapping loop on ``mapper``).
    The mission's own thread is the behaviour: exploration, planning, the approach pose and the grasp plan,
    off the control loop.
    """

    def __init__(
        self,
        robot,
        mapper: Mapper,
        policy_factory: Callable,
        config: MissionConfig | None = None,
        rooms: list[NamedRoom] | None = None,
        on_tick: Callable[[Mission], None] | None = None,
        motion: PickPlaceConfig | None = None,
        executor=None,
    ):
        self.robot = robot
        self.motion_check = MotionCheck(motion)
        self.mapper = mapper
        self.config = config or MissionConfig()
        self.place_check = PlaceCheck(robot, mapper.detector, self.config.place_check)
        footprint = self.config.footprint
        mapped = getattr(getattr(mapper, "grids", None), "footprint", None)
        if mapped is not None and mapped != footprint:
            raise ValueError(
                f"Mission: the mapper's footprint {mapped} differs from MissionConfig.footprint {footprint}; "
                "build the mapper with Mapper(..., footprint=config.footprint)"
            )
        if executor is None:
            from anywherevla.runtime import LockstepExecutor

            executor = LockstepExecutor(robot.clock)
            executor.add_loop("mapping", self.config.navigator.control_period_s, lambda: mapper.step())
        self.executor = executor
        self.clock = executor.clock
        self.navigator = _GoalLog(robot, mapper, config=self.config.navigator, footprint=footprint, executor=executor)
        self.explorer = Explorer(robot, mapper, self.navigator, self.config.explorer)
        self.manipulation = ManipulatePhase(
            robot,
            mapper,
            self.clock,
            self.navigator.controller,
            self.config,
            policy_factory,
            self.place_check,
            self.motion_check,
            self._points_at,
            executor=executor,
        )
        self.grounder = Grounder(mapper.snapshot, rooms or (), objects_fn=mapper.semantic_map.objects)
        self.on_tick = on_tick
        self.phase = "idle"
        self.report: MissionReport | None = None
        self.trajectory: list[tuple[float, float, float]] = []  # map-frame (t, x, y) of every tick
        self.approach_pose: Pose2D | None = None
        self._set_aside: dict[int, str] = {}  # object id -> why it was passed over (out of reach, close look)
        mapper.listeners.append(self._tick)

    # ----- public -----------------------------------------------------------------------------------
    def run(self, graph: TaskGraph) -> MissionReport:
        """Carry out one command; returns its report (also kept as ``self.report``)."""
        clock = self.clock
        self.mapper.add_classes(graph.detector_queries)
        self.mapper.step()
        command_pose = self.mapper.pose
        self.executor.start()
        report = MissionReport(graph.to_dict(), start_pose=command_pose, start_time_s=clock.now())
        self.report = report
        query = graph.target.detector_query
        target: SemanticObject | None = None
        self.approach_pose = None
        try:
            if graph.has("find"):
                target = self._find(graph, command_pose, report)
                if target is None:
                    return report.finish(clock.now())
            if graph.has("approach") or graph.has("manipulate"):
                for tried in range(1, self.config.max_instances_tried + 1):
                    outcome = self._approach(target, report)
                    if outcome == "failed":
                        return report.finish(clock.now())
                    if outcome == "reached":
                        target, looked = self._close_look(graph, target, report)
                        if looked:
                            break
                    if tried == self.config.max_instances_tried:
                        return report.finish(clock.now())
                    target = self._find(graph, command_pose, report, again=True)
                    if target is None:
                        return report.finish(clock.now())
            if graph.has("manipulate"):
                if not self._manipulate(graph, query, target, report):
                    return report.finish(clock.now())
            if graph.has("navigate"):
                self._deliver(graph, command_pose, report)
            return report.finish(clock.now())
        finally:
            self.phase = "idle"
            self.navigator.controller.hold()
            self.executor.shutdown()
            self.robot.stop_base()
            report.base_commands = self.navigator.controller.report()
            report.loops = self.executor.stats()
            report.localization = dict(getattr(self.mapper.pose_source, "stats", {}))

    # ----- phases -----------------------------------------------------------------------------------
    def _find(self, graph: TaskGraph, command_pose: Pose2D, report: MissionReport, again: bool = False):
        c = self.config
        target_spec = graph.target
        query = target_spec.detector_query
        accept = self._acceptor(target_spec)
        self.phase = "explore"
        t0 = self.clock.now()
        known = self._grounded(target_spec, query)
        if known is not None and not again:
            report.add(PhaseResult("explore", True, 0.0, "already in the map", {"object_id": known.id}))
            report.set_target(known)
            return known
        unresolvable = self.grounder.unresolvable(target_spec)
        if unresolvable:
            report.add(PhaseResult("explore", False, 0.0, "cannot be satisfied: " + "; ".join(unresolvable)))
            return None
        result = self.explorer.explore(
            target_class=query,
            center_xy=(command_pose.x, command_pose.y),
            timeout_s=c.explore_timeout_s,
            accept=accept,
        )
        elapsed = self.clock.now() - t0
        details = {k: v for k, v in result.to_dict().items() if k not in ("success", "reason", "time_s", "target")}
        target = result.target if result.reason == "target found" else None
        if target is None:
            reason = self._none_found(query, result.reason)
            report.add(PhaseResult("explore", False, elapsed, reason, details))
            return None
        details["object_id"] = target.id
        report.add(PhaseResult("explore", True, elapsed, "target found", details))
        report.set_target(target)
        return target

    def _approach(self, target: SemanticObject, report: MissionReport) -> str:
        """Drive to an approach pose of the target: "reached", "unreachable" (no approach pose: the target
        is set aside) or "failed" (the navigator could not get there)."""
        c = self.config
        self.phase = "approach"
        t0 = self.clock.now()
        tried: list[np.ndarray] = []
        reasons = []
        for attempt in range(c.approach_attempts):
            snapshot = self.mapper.snapshot()
            pose = self.mapper.pose
            costmap = self.navigator.build_costmap(pose, snapshot)
            field_ = self.navigator.planner.distance_field(costmap, (pose.x, pose.y))

            def path_check(xy: np.ndarray, field_=field_) -> np.ndarray:
                ok = np.asarray(field_.reachable(xy), dtype=bool)
                for other in tried:  # a retry takes another candidate
                    ok &= np.linalg.norm(xy - other, axis=1) > c.approach_retry_separation_m
                return ok

            result = approach_pose(
                target.centroid,
                snapshot,
                c.approach,
                path_check=path_check,
                footprint=c.footprint,
                motion_check=self.motion_check,
            )
            if not result.success and attempt == 0:
                why = self._unreachable_reason(target, result)
                self._put_aside(target, why, report)
                details = {"object_id": target.id, "set_aside": True}
                report.add(PhaseResult("approach", False, self.clock.now() - t0, why, details))
                return "unreachable"
            if not result.success:
                reasons.append(result.reason)
                break
            tried.append(np.array([result.pose.x, result.pose.y]))
            self.approach_pose = result.pose
            remaining = c.approach_timeout_s - (self.clock.now() - t0)
            if remaining <= 1.0:
                reasons.append("approach timeout")
                break
            nav = self.navigator.navigate_to(result.pose, timeout_s=remaining)
            if nav.success:
                report.add(
                    PhaseResult(
                        "approach",
                        True,
                        self.clock.now() - t0,
                        "reached" if attempt == 0 else f"reached on attempt {attempt + 1}",
                        {
                            "pose": [round(result.pose.x, 3), round(result.pose.y, 3), round(result.pose.yaw, 3)],
                            "reach_m": round(result.reach_m, 3),
                            "path_length_m": round(nav.path_length_m, 2),
                        },
                    )
                )
                return "reached"
            reasons.append(f"navigation: {nav.reason}")
        report.add(PhaseResult("approach", False, self.clock.now() - t0, "; ".join(reasons) or "failed"))
        return "failed"

    def _close_look(self, graph: TaskGraph, target: SemanticObject, report: MissionReport):
        """Map a moment at the approach pose, then check the target with a fresh detection and depth.

        Returns (target, True) when it is where the map says (its estimate refreshed), or (None, False)
        after rejecting that instance.
        """
        c = self.config
        self.phase = "close look"
        t0 = self.clock.now()
        end = t0 + c.close_look_s
        while self.clock.now() < end:
            self.mapper.step()
            self.clock.sleep(0.1)
        self.mapper.aggregate()
        refreshed = self.mapper.semantic_map.get(target.id) or target
        points = np.zeros((0, 3))
        for frame in range(c.close_look_frames):
            if frame:
                self.clock.sleep(c.close_look_frame_period_s)  # the next frame
            seen = self._points_at(graph.target.detector_query, base_frame(refreshed.centroid, self.mapper.pose))
            points = seen if len(seen) > len(points) else points
            if len(points) >= c.close_look_min_points:
                break
        elapsed = self.clock.now() - t0
        if len(points) >= c.close_look_min_points:
            details = {"points": len(points), "frames": frame + 1}
            report.add(PhaseResult("close_look", True, elapsed, "target confirmed", details))
            report.set_target(refreshed)
            return refreshed, True
        reason = (
            f"the {graph.target.detector_query} is not where the map put it ({len(points)} depth points in "
            f"{c.close_look_frames} frames)"
        )
        self._put_aside(target, f"was not where the map put it ({len(points)} depth points at a close look)", report)
        report.add(PhaseResult("close_look", False, elapsed, reason))
        return None, False

    @property
    def policy_factory(self) -> Callable:
        """``(robot) -> policy``: the manipulate phase's (set it to run another policy from the next command)."""
        return self.manipulation.policy_factory

    @policy_factory.setter
    def policy_factory(self, factory: Callable) -> None:
        self.manipulation.policy_factory = factory

    def _manipulate(self, graph: TaskGraph, query: str, target: SemanticObject, report: MissionReport) -> bool:
        self.phase = "manipulate"
        return self.manipulation.run(graph, query, target, report)

    def _deliver(self, graph: TaskGraph, command_pose: Pose2D, report: MissionReport) -> bool:
        c = self.config
        self.phase = "deliver"
        t0 = self.clock.now()
        destination = graph.final_location
        if destination.kind == "user":
            goal = (command_pose.x, command_pose.y)
        else:
            room = next((r for r in self.grounder.rooms if room_matches(destination.name, r.name)), None)
            if room is None:
                report.add(PhaseResult("deliver", False, 0.0, f"no room named {destination.name!r} in the floor plan"))
                return False
            goal = ((room.min_xy[0] + room.max_xy[0]) / 2, (room.min_xy[1] + room.max_xy[1]) / 2)
        nav = self.navigator.navigate_to(goal, timeout_s=c.deliver_timeout_s)
        pose = self.mapper.pose
        gap = math.hypot(pose.x - goal[0], pose.y - goal[1])
        ok = nav.success or gap <= c.deliver_tolerance_m
        reason = "arrived" if ok else f"navigation: {nav.reason} ({gap:.2f} m away)"
        details = {"goal": [round(goal[0], 3), round(goal[1], 3)], "path_length_m": round(nav.path_length_m, 2)}
        report.add(PhaseResult("deliver", ok, self.clock.now() - t0, reason, details))
        return ok

    # ----- helpers ----------------------------------------------------------------------------------
    def _put_aside(self, obj: SemanticObject, reason: str, report: MissionReport) -> None:
        """Pass over this instance from now on (later commands too: the map is shared), saying why."""
        self._set_aside[obj.id] = reason
        report.add_set_aside(obj, reason)
        logger.info("%s #%d set aside: %s", obj.class_name, obj.id, reason)

    def _unreachable_reason(self, obj: SemanticObject, result) -> str:
        """Why the approach found no pose for ``obj``, in the words of the robot's reach."""
        heights = result.reachable_heights_m
        if heights is None:
            return f"cannot be approached: {result.reason}"
        surface_m = float(obj.centroid[2] - obj.extent[2] / 2)
        return (
            f"is on a surface {surface_m:.2f} m high (its centre {obj.centroid[2]:.2f} m); the arm's grasps "
            f"reaches object centres {heights[0]:.2f}-{heights[1]:.2f} m high"
        )

    def _none_found(self, query: str, exploration: str) -> str:
        """The explore phase's failure: what was found and set aside, if anything, else that nothing was."""
        found = self.mapper.semantic_map.objects(query)
        passed = [(o.id, self._set_aside[o.id]) for o in found if o.id in self._set_aside]
        if not passed:
            return f"no {query} that satisfies the command was found ({exploration})"
        if len(passed) == 1:
            return f"the only {query} found {passed[0][1]} (exploration: {exploration})"
        every = "; ".join(f"#{object_id} {why}" for object_id, why in passed)
        return f"no {query} found can be picked: {every} (exploration: {exploration})"

    def _acceptor(self, target_spec):
        accept = self.grounder.acceptor(target_spec)
        return lambda obj: obj.id not in self._set_aside and accept(obj)

    def _grounded(self, target_spec, query: str) -> SemanticObject | None:
        threshold = self.config.explorer.target_min_confidence
        candidates = [
            o
            for o in self.mapper.semantic_map.objects(query)
            if o.id not in self._set_aside and o.confidence >= threshold
        ]
        return self.grounder.choose(target_spec, candidates).object if candidates else None

    def _points_at(self, query: str, estimate_base: np.ndarray) -> np.ndarray:
        """Depth points of a fresh detection of ``query`` within the close-look radius of the estimate."""
        c = self.config
        frame = self.robot.read_nav_camera()
        detections = self.mapper.detector.detect(frame.rgb, [query])
        _, points = object_points_near(frame, detections, estimate_base, c.close_look_radius_m)
        return points

    def _stow(self) -> None:
        """Fold the arm back for driving (a policy may end anywhere)."""
        self.manipulation.stow()

    def _tick(self, mapper) -> None:
        pose = mapper.pose
        self.trajectory.append((self.clock.now(), pose.x, pose.y))
        if self.on_tick is not None:
            self.on_tick(self)
