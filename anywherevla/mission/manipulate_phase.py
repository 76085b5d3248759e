"""The manipulate phase of the mission: the policy (the scripted grasp or a LeRobot checkpoint) at 15 Hz with
the graph's prompt, judged on the robot's own sensors (:mod:`anywherevla.mission.place_check`): the object in
the box, its old place empty, the gripper holding nothing. An object that fell is looked for again and, where
the arm reaches it, taken from there, up to ``MissionConfig.manipulate_attempts`` times. A learned policy's run
ends as soon as the check sees the task done."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from anywherevla.mission.place_check import FLOOR, LOWER, SURFACE, PlaceCheck, PlaceStopRule, box_volume_base
from anywherevla.mission.report import MissionReport, PhaseResult
from anywherevla.navigation.mapping.mapper import Mapper
from anywherevla.navigation.mapping.semantic_map import SemanticObject
from anywherevla.policies.pick_place import MotionCheck, PickPlaceError, base_frame
from anywherevla.robots.hermesbot_description import MOTORS, STOW_POSE_DEG
from anywherevla.robots.interface import observe
from anywherevla.task import TaskGraph

if TYPE_CHECKING:
    from anywherevla.mission.mission import MissionConfig

logger = logging.getLogger(__name__)


class ManipulatePhase:
    """Runs the policy and verifies the place; ``points_at(query, estimate_base)`` gives the depth points of a
    fresh detection near an estimate (the close look's), ``controller`` is the navigator's controller server
    (released to the policy for the phase)."""

    def __init__(
        self,
        robot,
        mapper: Mapper,
        clock,
        controller,
        config: MissionConfig,
        policy_factory: Callable,
        place_check: PlaceCheck,
        motion_check: MotionCheck,
        points_at: Callable[[str, np.ndarray], np.ndarray],
        executor=None,
    ):
        """executor: the robot side's (:mod:`anywherevla.runtime`): its :class:`~anywherevla.runtime.CommandWindow`
        is held while the policy commands the arm (the mapping loop then works between arm commands), the
        learned phase's looks into the box run through its ``submit``, and each attempt starts with its heap
        frozen (``freeze_heap``); None: none of these."""
        self.robot, self.mapper, self.clock, self.controller = robot, mapper, clock, controller
        self.window = getattr(executor, "window", None)
        self.submit = getattr(executor, "submit", None)
        self._freeze_heap = getattr(executor, "freeze_heap", None)
        self.config, self.policy_factory = config, policy_factory
        self.place_check, self.motion_check, self.points_at = place_check, motion_check, points_at

    def run(self, graph: TaskGraph, query: str, target: SemanticObject, report: MissionReport) -> bool:
        """The phase: the policy has the robot (the base held by nobody, detection off) until it ends."""
        t0 = self.clock.now()
        self.mapper.detecting = False  # the navigation camera's detections are not the arm's
        self.controller.release()  # the policy has the robot
        try:
            return self._attempts(graph, query, target, report, t0)
        finally:
            self.mapper.detecting = True
            self.controller.hold()

    def _attempts(self, graph, query: str, target: SemanticObject, report: MissionReport, t0: float) -> bool:
        """Run the policy up to ``manipulate_attempts`` times; success only when the place check sees the object
        in the box, its old place empty and the gripper holding nothing. An object that fell is looked for
        again: found within the arm's reach, the next attempt aims at it; else the phase fails saying where."""
        c = self.config
        reasons = []
        details: dict = {}
        height_m = float(target.extent[2])
        self.mapper.step()
        estimate = base_frame(target.centroid, self.mapper.pose)
        paces: list[dict] = []  # each attempt's arm commands: count, intervals, overruns
        for attempt in range(c.manipulate_attempts):
            policy = self.policy_factory(self.robot)
            details = {"attempt": attempt + 1}
            if hasattr(policy, "prepare"):
                try:
                    refinement = policy.prepare(query, estimate)
                except PickPlaceError as exc:
                    reasons.append(str(exc))
                    break
                details["refinement"] = refinement.reason
            if hasattr(policy, "done"):
                stop_rule = None
                should_stop = lambda _obs, p=policy: p.done  # noqa: E731
            else:  # a learned policy: stop once the object is seen in the box after the gripper let go
                stop_rule = should_stop = PlaceStopRule(self.place_check, query, submit=self.submit)
            run = self._run_policy(policy, graph.vla_prompt, c.manipulate_timeout_s, should_stop)
            details.update(steps=run.steps, policy_s=round(run.duration_s, 2), stopped_early=run.stopped_early)
            pace = {"steps": run.steps, **run.command_intervals(), "overruns": run.overruns}
            details.update(pace)
            paces.append({"attempt": attempt + 1, **pace})
            details["arm_commands_by_attempt"] = list(paces)
            if stop_rule is not None:
                details.update(stop_rule.to_dict())
            close = getattr(policy, "close", None)
            if close is not None:  # a background inference (real-time chunking) stops with the run
                close()
            if not getattr(policy, "done", False):
                self.stow()
            verdict, estimate = self._verify_place(query, estimate, height_m, policy, details)
            if verdict == "placed":
                report.add(PhaseResult("manipulate", True, self.clock.now() - t0, "object picked and placed", details))
                return True
            reasons.append(details["verdict"])
            logger.info("manipulation attempt %d failed: %s", attempt + 1, reasons[-1])
            if verdict == "lost":
                break
        report.add(PhaseResult("manipulate", False, self.clock.now() - t0, "; ".join(reasons), details))
        return False

    def _run_policy(self, policy, prompt: str, duration_s: float, should_stop):
        from anywherevla.policies.runner import run_policy

        if self._freeze_heap is not None:  # what the mission built so far is old: no collection walks it now
            self._freeze_heap()
        window = self.window
        if window is None:
            return run_policy(self.robot, policy, prompt, duration_s=duration_s, should_stop=should_stop)
        window.hold()
        try:
            return run_policy(
                self.robot, policy, prompt, duration_s=duration_s, should_stop=should_stop, on_command=window.commanded
            )
        finally:
            window.release()

    def _verify_place(self, query: str, estimate, height_m: float, policy, details: dict):
        """The place check after a run (the arm stowed): ("placed" | "retry" | "lost", the next estimate).

        "retry": the object is still in its place, or fell where the arm reaches it (the estimate moves there);
        "lost": it is neither in the box nor anywhere the arm can take it from. ``details`` gets what was seen and
        the verdict's words (``details["verdict"]``)."""
        c = self.config
        check = self.place_check
        gripper = float(observe(self.robot, ())["gripper.pos"])
        holding = check.holding(gripper)
        grasped = getattr(policy, "grasp_detected", None)
        look = check.look_in_box(query)
        remaining = len(self.points_at(query, estimate))
        gone = remaining <= c.gone_max_points
        details.update(
            {
                "grasp_detected": grasped,
                "gripper_pos": round(gripper, 1),
                "gripper_holding": holding,
                "points_left_at_the_place": remaining,
                **look.to_dict(),
            }
        )
        in_box = check.in_box(look)
        if in_box and gone and not holding:
            details["verdict"] = "the object is in the box"
            return "placed", estimate
        if holding:
            details["verdict"] = f"the {query} is still in the gripper, not in the box"
            return "retry", estimate
        if not gone:
            details["verdict"] = (
                f"the {query} is still in its place" if grasped is not False or in_box else "the jaws closed on nothing"
            )
            return "retry", estimate
        found = self._relocate(query, estimate, height_m)
        if found is None:
            details["verdict"] = (
                f"the {query} is not in the box, nor in its place: not seen within "
                f"{check.config.search_radius_m:.1f} m of where it stood"
            )
            return "lost", estimate
        details["relocated"] = found.to_dict()
        where = {
            FLOOR: "fell to the floor",
            LOWER: "fell off its surface",
            SURFACE: "was knocked over" if found.lying else "was pushed aside",
        }[found.where]
        out_of_reach = self.motion_check.outside_reach(found.position_base)
        if out_of_reach is None:
            details["verdict"] = f"the {query} {where}; it is in reach: trying again there"
            return "retry", found.position_base
        lies = "lies" if found.lying or found.where == FLOOR else "is"
        details["verdict"] = f"the {query} {where} and {lies} out of reach ({out_of_reach})"
        details["out_of_reach"] = out_of_reach
        return "lost", estimate

    def _relocate(self, query: str, estimate, height_m: float):
        """The fallen object: a fresh look with the navigation camera's depth, then, failing that, the semantic
        map after a moment of mapping with detection on (an instance of the class near the old place, away from it
        and out of the box)."""
        check = self.place_check
        found = check.relocate(query, estimate, height_m)
        if found is not None:
            return found
        self.mapper.detecting = True
        try:
            end = self.clock.now() + self.config.close_look_s
            while self.clock.now() < end:
                self.mapper.step()
                self.clock.sleep(0.1)
            self.mapper.aggregate()
        finally:
            self.mapper.detecting = False
        pose = self.mapper.pose
        low, high = box_volume_base(check.geometry, check.config)
        best = None
        for obj in self.mapper.semantic_map.objects(query):
            where = base_frame(obj.centroid, pose)
            moved = np.linalg.norm(where - estimate)
            if moved <= self.config.close_look_radius_m or moved > check.config.search_radius_m:
                continue
            if np.all((where >= low) & (where <= high)):
                continue
            if best is None or obj.confidence > best[0].confidence:
                best = (obj, where)
        if best is None:
            return None
        obj, where = best
        return check.found_at(where, float(estimate[2]), float(obj.extent[2]), height_m)

    def stow(self) -> None:
        """Fold the arm back for driving (a policy may end anywhere)."""
        action = {f"{m}.pos": float(STOW_POSE_DEG[m]) for m in MOTORS}
        if "x.vel" in getattr(self.robot, "action_features", {}):
            action.update({"x.vel": 0.0, "theta.vel": 0.0})
        end = self.clock.now() + 2.0
        while self.clock.now() < end:
            self.robot.send_action(action)
            self.clock.sleep(1 / 15)
