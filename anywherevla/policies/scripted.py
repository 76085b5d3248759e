"""The scripted grasp policy: pick-and-place from what the robot perceives, with IK.

It starts from the semantic map's estimate of the object (base frame), looks at it once more with the
navigation camera (a fresh detection and the depth inside its box) to refine the position, and then
plays the pick-and-place motion of :mod:`anywherevla.policies.pick_place`. It reads nothing but the
robot's sensors, so it runs the same in the simulator and on the robot; it is the default in simulation
and a baseline for SmolVLA.

It has the runner protocol of :func:`anywherevla.policies.runner.run_policy`: ``reset()``,
``step(observation, task) -> action``, ``last_step_s``, plus ``done`` once the motion is over.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

from anywherevla.perception.close_look import object_points_near
from anywherevla.perception.detection import Detector
from anywherevla.policies.pick_place import JointTrajectory, PickPlaceConfig, plan_pick_place
from anywherevla.robots.arm_kinematics import ArmKinematics
from anywherevla.robots.hermesbot_description import MOTORS, STOW_POSE_DEG

logger = logging.getLogger(__name__)


@dataclass
class ScriptedGraspConfig:
    # Refine the map's estimate with a fresh detection and the navigation camera's depth
    refine_with_depth: bool = True
    # Depth points farther than this from the estimate are not the object (metres)
    refine_search_radius_m: float = 0.12
    refine_min_points: int = 25
    # A refined position farther than this from the estimate is rejected (the map's estimate is kept)
    refine_max_shift_m: float = 0.10
    # Depth range of the navigation camera that is trusted (metres)
    depth_min_m: float = 0.2
    depth_max_m: float = 2.0
    # Robust extremes of the object's points: percentiles for top / bottom and the visible width
    extreme_percentile: float = 95.0
    # Gripper reading (0 closed .. 100 open) above which the jaws stopped on something when closed
    grasp_detect_min: float = 15.0
    motion: PickPlaceConfig = field(default_factory=PickPlaceConfig)


@dataclass(frozen=True)
class Refinement:
    estimate_base: np.ndarray  # the map's estimate (base frame)
    refined_base: np.ndarray  # what the policy aims at
    used_depth: bool
    reason: str
    num_points: int = 0


class ScriptedGraspPolicy:
    # It looks at no VLA camera (the navigation camera's depth, once, before the motion): none is read
    camera_keys: tuple[str, ...] = ()

    def __init__(self, robot, detector: Detector | None, config: ScriptedGraspConfig | None = None):
        self.robot = robot
        self.detector = detector
        self.config = config or ScriptedGraspConfig()
        self.kinematics = ArmKinematics()
        self.trajectory: JointTrajectory | None = None
        self.refinement: Refinement | None = None
        self.last_step_s = 0.0
        self._t0_s: float | None = None
        self._grip_after_close: float | None = None

    # ----- set-up -----------------------------------------------------------------------------------
    def prepare(self, target_class: str, estimate_xyz_base) -> Refinement:
        """Refine the estimate and plan the motion; raises PickPlaceError when the arm cannot do it."""
        estimate = np.asarray(estimate_xyz_base, dtype=np.float64)
        self.refinement = self._refine(target_class, estimate) if self.config.refine_with_depth else None
        aim = self.refinement.refined_base if self.refinement else estimate
        # the motion starts from wherever the arm is at the first step (set there)
        self.trajectory = plan_pick_place(aim, STOW_POSE_DEG, self.config.motion, self.kinematics)
        self._t0_s = None
        self._grip_after_close = None
        return self.refinement or Refinement(estimate, estimate, False, "refinement off")

    def reset(self) -> None:
        """The motion starts at the next ``step``."""
        self._t0_s = None

    # ----- control ----------------------------------------------------------------------------------
    def step(self, observation: dict, task: str) -> dict[str, float]:
        if self.trajectory is None:
            raise RuntimeError("call prepare(target_class, estimate) before running the scripted policy")
        start = time.perf_counter()
        now = self.robot.clock.now()
        if self._t0_s is None:
            self._t0_s = now
            self.trajectory.start_deg = {m: float(observation[f"{m}.pos"]) for m in MOTORS}
        t = now - self._t0_s
        if self._grip_after_close is None and self.trajectory.phase_at(t) == "lift":
            self._grip_after_close = float(observation["gripper.pos"])
        targets = self.trajectory.sample(t)
        action = {f"{m}.pos": float(targets[m]) for m in MOTORS}
        if "x.vel" in getattr(self.robot, "action_features", {}):
            action.update({"x.vel": 0.0, "theta.vel": 0.0})
        self.last_step_s = time.perf_counter() - start
        return action

    @property
    def done(self) -> bool:
        if self.trajectory is None or self._t0_s is None:
            return False
        return self.robot.clock.now() - self._t0_s >= self.trajectory.duration_s

    @property
    def grasp_detected(self) -> bool | None:
        """Whether the jaws closed on something (None before the lift)."""
        if self._grip_after_close is None:
            return None
        return self._grip_after_close >= self.config.grasp_detect_min

    # ----- perception -------------------------------------------------------------------------------
    def _refine(self, target_class: str, estimate: np.ndarray) -> Refinement:
        c = self.config
        if self.detector is None:
            return Refinement(estimate, estimate, False, "no detector")
        frame = self.robot.read_nav_camera()
        detections = self.detector.detect(frame.rgb, [target_class])
        if not detections:
            return Refinement(estimate, estimate, False, f"no {target_class} detected at close range")
        _, points = object_points_near(
            frame, detections, estimate, c.refine_search_radius_m, c.depth_min_m, c.depth_max_m
        )
        if len(points) < c.refine_min_points:
            return Refinement(estimate, estimate, False, f"{len(points)} depth points near the estimate", len(points))
        refined = self._center_from_surface(points, frame.camera_to_base[:3, 3])
        shift = float(np.linalg.norm(refined - estimate))
        if shift > c.refine_max_shift_m:
            return Refinement(estimate, estimate, False, f"refined position {shift:.2f} m away", len(points))
        return Refinement(estimate, refined, True, "ok", len(points))

    def _center_from_surface(self, points: np.ndarray, camera_xyz: np.ndarray) -> np.ndarray:
        """The object's centre from the points of its visible surface: the middle of its height, and its
        visible face pushed back by half its visible width along the line of sight."""
        q = self.config.extreme_percentile
        top, bottom = np.percentile(points[:, 2], [q, 100 - q])
        sight = points[:, :2].mean(axis=0) - camera_xyz[:2]
        sight /= max(np.linalg.norm(sight), 1e-9)
        across = np.array([-sight[1], sight[0]])
        right, left = np.percentile(points[:, :2] @ across, [q, 100 - q])
        front = float(np.percentile(points[:, :2] @ sight, 100 - q))
        xy = sight * (front + 0.5 * (right - left)) + across * (0.5 * (right + left))
        return np.array([xy[0], xy[1], 0.5 * (top + bottom)])
