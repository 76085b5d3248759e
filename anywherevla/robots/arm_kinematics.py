"""Inverse kinematics of HermesBot's SO-101 arm with mink, on a MuJoCo model of the arm alone.

Targets are expressed in the base frame (x forward, z up from the floor), as the robot's perception
gives them. The arm model is the same MJCF the simulator uses, so what IK calls reachable is what the
simulated (and, within calibration, the real) arm reaches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from anywherevla.robots.hermesbot_description import (
    ARM_JOINTS,
    ARM_LIMITS_DEG,
    GRASP_PITCHES_DEG,
    HermesBotGeometry,
    arm_body,
)


@dataclass(frozen=True)
class IkSolution:
    joints_deg: dict[str, float]
    position_error_m: float
    axis_error_deg: float  # angle between the tool axis and the requested approach direction
    converged: bool


class ArmKinematics:
    def __init__(
        self,
        geometry: HermesBotGeometry | None = None,
        position_tolerance_m: float = 0.01,
        axis_tolerance_deg: float = 15.0,
    ):
        self.geometry = geometry or HermesBotGeometry()
        self.position_tolerance_m = position_tolerance_m
        self.axis_tolerance_deg = axis_tolerance_deg
        xml = f"""<mujoco model="so101_arm"><compiler angle="radian" autolimits="true"/>
          <worldbody>{arm_body(self.geometry)}</worldbody></mujoco>"""
        self.model = mujoco.MjModel.from_xml_string(xml)
        self._joint_qpos = [
            self.model.jnt_qposadr[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in ARM_JOINTS
        ]
        self._tcp = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, "tcp")

    def forward(self, joints_deg: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """Tool centre point position (base frame) and tool axis (unit vector from the wrist to the tip)."""
        data = mujoco.MjData(self.model)
        for adr, j in zip(self._joint_qpos, ARM_JOINTS, strict=True):
            data.qpos[adr] = math.radians(joints_deg.get(j, 0.0))
        mujoco.mj_kinematics(self.model, data)
        return data.site_xpos[self._tcp].copy(), data.site_xmat[self._tcp].reshape(3, 3)[:, 2].copy()

    def solve(
        self, target_xyz, approach_axis=None, initial_deg: dict[str, float] | None = None, iterations: int = 200
    ) -> IkSolution:
        """Joint angles putting the tool centre point at ``target_xyz`` (base frame).

        approach_axis: optional direction the tool should point along (e.g. horizontal toward the
        object for a side grasp); soft, weighted below the position.
        """
        target = np.asarray(target_xyz, dtype=np.float64)
        configuration = mink.Configuration(self.model)
        q0 = configuration.q.copy()
        for adr, j in zip(self._joint_qpos, ARM_JOINTS, strict=True):
            q0[adr] = math.radians((initial_deg or {}).get(j, 0.0))
        configuration.update(q0)
        tcp_task = mink.FrameTask("tcp", "site", position_cost=1.0, orientation_cost=0.0, lm_damping=1e-3)
        tasks: list = [tcp_task]
        axis_task = None
        if approach_axis is not None:
            axis = np.asarray(approach_axis, dtype=np.float64)
            axis = axis / np.linalg.norm(axis)
            # The site's z axis is the tool axis: align it with the approach direction. The jaws open
            # along the site's y axis: keep it horizontal, so a side grasp closes around an upright object.
            z = axis
            y = np.cross([0.0, 0.0, 1.0], z)
            if np.linalg.norm(y) < 1e-6:
                y = np.array([0.0, 1.0, 0.0])
            y /= np.linalg.norm(y)
            x = np.cross(y, z)
            rotation = mink.SO3.from_matrix(np.column_stack([x, y, z]))
            axis_task = mink.FrameTask("tcp", "site", position_cost=1.0, orientation_cost=0.3, lm_damping=1e-3)
            axis_task.set_target(mink.SE3.from_rotation_and_translation(rotation, target))
            tasks = [axis_task]
        else:
            tcp_task.set_target(mink.SE3.from_translation(target))
        posture = mink.PostureTask(self.model, cost=1e-3)
        posture.set_target(q0)
        tasks.append(posture)
        limits = [mink.ConfigurationLimit(self.model)]
        for _ in range(iterations):
            velocity = mink.solve_ik(configuration, tasks, dt=0.05, solver="daqp", damping=1e-4, limits=limits)
            configuration.integrate_inplace(velocity, 0.05)
            pos = configuration.get_transform_frame_to_world("tcp", "site").translation()
            if np.linalg.norm(pos - target) < self.position_tolerance_m * 0.2:
                break
        q = configuration.q
        joints = {j: math.degrees(q[adr]) for adr, j in zip(self._joint_qpos, ARM_JOINTS, strict=True)}
        for j, (lo, hi) in ARM_LIMITS_DEG.items():
            joints[j] = float(np.clip(joints[j], lo, hi))
        pos, tool_axis = self.forward(joints)
        error = float(np.linalg.norm(pos - target))
        axis_error = 0.0
        if approach_axis is not None:
            cos = float(np.clip(np.dot(tool_axis, np.asarray(approach_axis) / np.linalg.norm(approach_axis)), -1, 1))
            axis_error = math.degrees(math.acos(cos))
        converged = error <= self.position_tolerance_m and axis_error <= self.axis_tolerance_deg
        return IkSolution(joints, error, axis_error, converged)


def grasp_axis(horizontal_xy, pitch_deg: float) -> np.ndarray:
    """The tool's approach direction for a grasp along the horizontal direction ``horizontal_xy``, tilted
    ``pitch_deg`` below the horizontal (0: a side grasp, 90: straight down)."""
    h = np.asarray(horizontal_xy, dtype=np.float64)[:2]
    h = h / np.linalg.norm(h)
    pitch = math.radians(pitch_deg)
    return np.array([h[0] * math.cos(pitch), h[1] * math.cos(pitch), -math.sin(pitch)])


class ReachModel:
    """Horizontal distances from the arm's base at which a grasp with the tool ``pitch_deg`` below the
    horizontal (0: a side grasp) is solvable, per grasp height, found by IK on the arm's model and cached, in
    memory and on disk (:mod:`anywherevla.robots.reach_table`: a later process reads them without the IK)."""

    def __init__(
        self,
        kinematics: ArmKinematics | None = None,
        step_m: float = 0.02,
        max_distance_m: float = 0.5,
        height_step_m: float = 0.02,
        pitch_deg: float = 0.0,
    ):
        self.kinematics = kinematics or ArmKinematics()
        self.pitch_deg = pitch_deg
        self.step_m = step_m
        self.max_distance_m = max_distance_m
        self.height_step_m = height_step_m
        self._table = None  # the windows on disk, opened at the first height asked for

    def horizontal_range(self, height_m: float) -> tuple[float, float] | None:
        """(min, max) horizontal distance from the shoulder-pan axis for a grasp at ``height_m`` above the
        floor, or None when no distance works."""
        from anywherevla.robots.reach_table import ReachTable

        if self._table is None:
            self._table = ReachTable.for_model(self)
        key = int(round(height_m / self.height_step_m))
        found, window = self._table.get(key)
        if not found:
            window = self._scan(key * self.height_step_m)
            self._table.put(key, window)
        return window

    def _scan(self, height_m: float) -> tuple[float, float] | None:
        g = self.kinematics.geometry
        mount = np.array([*g.arm_mount_xy_m, 0.0])
        ok_distances = []
        axis = grasp_axis((1.0, 0.0), self.pitch_deg)
        guess = {"shoulder_lift": 20.0, "elbow_flex": 60.0, "wrist_flex": 10.0 + self.pitch_deg}
        for d in np.arange(self.step_m * 2, self.max_distance_m + 1e-9, self.step_m):
            target = mount + np.array([d, 0.0, 0.0])
            target[2] = height_m
            solution = self.kinematics.solve(target, approach_axis=axis, initial_deg=guess)
            if solution.converged:
                ok_distances.append(d)
                guess = solution.joints_deg
        if not ok_distances:
            return None
        # the longest run of consecutive solvable distances
        ds = np.array(ok_distances)
        breaks = np.flatnonzero(np.diff(ds) > self.step_m * 1.5)
        starts = np.r_[0, breaks + 1]
        ends = np.r_[breaks, len(ds) - 1]
        k = int(np.argmax(ds[ends] - ds[starts]))
        return float(ds[starts[k]]), float(ds[ends[k]])


class GraspReach:
    """The arm's reach over all its grasps (one :class:`ReachModel` a pitch, sharing the arm's model): at each
    grasp height, the horizontal distances at which some grasp is solvable (the widest span their windows
    cover), and which grasps reach a given point."""

    def __init__(
        self,
        pitches_deg: tuple[float, ...] = GRASP_PITCHES_DEG,
        kinematics: ArmKinematics | None = None,
        height_step_m: float = 0.02,
    ):
        if not pitches_deg:
            raise ValueError("GraspReach needs at least one grasp pitch")
        kinematics = kinematics or ArmKinematics()
        self.pitches_deg = tuple(float(p) for p in pitches_deg)
        self.height_step_m = height_step_m
        self.models = {p: ReachModel(kinematics, height_step_m=height_step_m, pitch_deg=p) for p in self.pitches_deg}

    def horizontal_range(self, height_m: float) -> tuple[float, float] | None:
        """(min, max) horizontal distance at which some grasp at ``height_m`` is solvable, or None."""
        windows = [w for w in (m.horizontal_range(height_m) for m in self.models.values()) if w is not None]
        if not windows:
            return None
        return min(w[0] for w in windows), max(w[1] for w in windows)

    def grasps_reaching(self, distance_m: float, height_m: float, slack_m: float = 0.0) -> list[float]:
        """The pitches, in order of preference, whose window at ``height_m`` holds ``distance_m``."""
        out = []
        for pitch, model in self.models.items():
            window = model.horizontal_range(height_m)
            if window is not None and window[0] - slack_m <= distance_m <= window[1] + slack_m:
                out.append(pitch)
        return out
