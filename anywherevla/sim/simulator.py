"""The physics of the simulated HermesBot: base control, arm servos, people, odometry and sensors.

``HermesBotSimulation`` is the simulator's own API (it knows the truth). Mission code never sees it:
it talks to the ``hermesbot_sim`` LeRobot robot, which wraps it behind the common robot interface.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from anywherevla.robots.hermesbot_description import ARM_JOINTS, STOW_POSE_DEG, HermesBotGeometry
from anywherevla.robots.interface import CameraFrame, LidarScan, Pose2D, angle_wrap
from anywherevla.sim.model import CAMERA_HEIGHT, CAMERA_WIDTH, PERSON_RADIUS_M, build_mjcf, nav_camera_intrinsics
from anywherevla.sim.params import SimulationParams
from anywherevla.sim.sensors import (
    CameraRenderer,
    LidarSimulator,
    mujoco_camera_to_optical,
    noisy_depth,
)
from anywherevla.sim.world_model import ROBOT_RADIUS_M, World


class HermesBotSimulation:
    def __init__(
        self,
        world: World,
        params: SimulationParams | None = None,
        seed: int = 0,
        geometry: HermesBotGeometry | None = None,
    ):
        self.world = world
        self.params = params or SimulationParams()
        self.geometry = geometry or HermesBotGeometry()
        self.seed = seed
        self.mjcf = build_mjcf(world, self.geometry, self.params.timestep_s)
        self.model = mujoco.MjModel.from_xml_string(self.mjcf)
        self.data = mujoco.MjData(self.model)
        self._ids()
        mujoco.mj_forward(self.model, self.data)
        self.lidar = LidarSimulator(self.model, self.data, "lidar", self.params.lidar)
        self._renderer: CameraRenderer | None = None
        self.reset()

    # ----- set-up ---------------------------------------------------------------------------------
    def _ids(self) -> None:
        m = self.model
        name = mujoco.mj_name2id
        self._qpos_base = [
            m.jnt_qposadr[name(m, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in ("base_x", "base_y", "base_yaw")
        ]
        self._qvel_base = [
            m.jnt_dofadr[name(m, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in ("base_x", "base_y", "base_yaw")
        ]
        self._act = {
            a: name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a)
            for a in ("base_x", "base_y", "base_yaw", *ARM_JOINTS, "finger_left", "finger_right")
        }
        self._arm_qpos = {
            j: m.jnt_qposadr[name(m, mujoco.mjtObj.mjOBJ_JOINT, j)]
            for j in (*ARM_JOINTS, "finger_left", "finger_right")
        }
        self._base_body = name(m, mujoco.mjtObj.mjOBJ_BODY, "base")
        self._tcp_site = name(m, mujoco.mjtObj.mjOBJ_SITE, "tcp")
        self._lidar_site = name(m, mujoco.mjtObj.mjOBJ_SITE, "lidar")
        self._object_bodies = [name(m, mujoco.mjtObj.mjOBJ_BODY, f"object_{i}") for i in range(len(self.world.objects))]
        self._person_mocap = [
            m.body_mocapid[name(m, mujoco.mjtObj.mjOBJ_BODY, f"person_{k}")] for k in range(len(self.world.people))
        ]
        self._ways = [_PingPong(person.waypoints) for person in self.world.people]
        # geom id -> instance label for the segmentation images (0 = not an object)
        names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(m.ngeom)]
        robot_bodies = {name(m, mujoco.mjtObj.mjOBJ_BODY, "base")}
        for b in range(m.nbody):  # the base and everything mounted on it
            parent = b
            while parent > 0 and parent not in robot_bodies:
                parent = m.body_parentid[parent]
            if parent in robot_bodies:
                robot_bodies.add(b)
        self._robot_geom = np.isin(m.geom_bodyid, sorted(robot_bodies))
        self._world_geom = np.array([n.startswith(("wall_", "furniture_", "person_")) for n in names])
        self.geom_instance = np.zeros(m.ngeom + 1, dtype=np.int32)
        for i in range(len(self.world.objects)):
            self.geom_instance[name(m, mujoco.mjtObj.mjOBJ_GEOM, f"object_{i}")] = i + 1

    def reset(self) -> None:
        mujoco.mj_resetData(self.model, self.data)
        x, y = self.world.robot.xy
        yaw = math.radians(self.world.robot.yaw_deg)
        for adr, value in zip(self._qpos_base, (x, y, yaw), strict=True):
            self.data.qpos[adr] = value
        for joint, deg in STOW_POSE_DEG.items():
            if joint in self._arm_qpos:
                self.data.qpos[self._arm_qpos[joint]] = math.radians(deg)
        self.rng = np.random.default_rng(self.seed)
        self._wheel_scale = 1.0 + self.rng.normal(0.0, self.params.odometry_wheel_scale_error_std, size=2)
        self._cmd = np.zeros(2)  # target (v, w)
        self._cmd_time = -math.inf
        self._vel = np.zeros(2)  # ramped (v, w) sent to the servos
        self._odom = np.zeros(3)
        self._walked = np.zeros(len(self.world.people))  # metres each person has walked
        self.collision_steps = 0
        self._measured_velocity = (0.0, 0.0)
        self.set_arm_targets(STOW_POSE_DEG)
        mujoco.mj_forward(self.model, self.data)
        self._scan_cache: tuple[int, LidarScan] | None = None
        self._nav_seq = 0
        self.last_nav_instances: np.ndarray | None = None
        self.step(self.params.settle_time_s)
        self._odom[:] = 0.0
        self.collision_steps = 0
        self.time_offset_s = self.data.time

    # ----- time -----------------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Simulated seconds since the end of the reset."""
        return self.data.time - getattr(self, "time_offset_s", 0.0)

    def step(self, duration_s: float) -> None:
        steps = max(1, int(round(duration_s / self.model.opt.timestep))) if duration_s > 0 else 0
        for _ in range(steps):
            self._base_control()
            self._move_people()
            mujoco.mj_step(self.model, self.data)
            self._integrate_odometry()
            if self.data.ncon:
                self._count_collisions()

    # ----- base -----------------------------------------------------------------------------------
    def set_base_velocity(self, v_mps: float, w_radps: float) -> None:
        p = self.params
        if not (math.isfinite(v_mps) and math.isfinite(w_radps)):
            raise ValueError(f"base velocity must be finite, got v={v_mps}, w={w_radps}")
        self._cmd[:] = (
            np.clip(v_mps, -p.max_linear_speed_mps, p.max_linear_speed_mps),
            np.clip(w_radps, -p.max_angular_speed_radps, p.max_angular_speed_radps),
        )
        self._cmd_time = self.data.time

    def stop_base(self) -> None:
        self._cmd[:] = 0.0
        self._cmd_time = self.data.time

    @property
    def base_command(self) -> np.ndarray:
        """The (v, w) the base is currently driven with, after limits and the watchdog."""
        return self._vel.copy()

    @property
    def measured_base_velocity(self) -> tuple[float, float]:
        """(v m/s, w rad/s) as the wheel encoders measure it."""
        return self._measured_velocity

    def _base_control(self) -> None:
        p = self.params
        dt = self.model.opt.timestep
        target = self._cmd if self.data.time - self._cmd_time <= p.base_command_timeout_s else np.zeros(2)
        step = np.array([p.max_linear_accel_mps2, p.max_angular_accel_radps2]) * dt
        self._vel += np.clip(target - self._vel, -step, step)
        yaw = self.data.qpos[self._qpos_base[2]]
        ctrl = self.data.ctrl
        ctrl[self._act["base_x"]] = self._vel[0] * math.cos(yaw)
        ctrl[self._act["base_y"]] = self._vel[0] * math.sin(yaw)
        ctrl[self._act["base_yaw"]] = self._vel[1]

    def _integrate_odometry(self) -> None:
        """Wheel odometry: the wheels' speeds from the base's real motion, with the encoder's errors."""
        g = self.geometry
        qv = self.data.qvel
        yaw = self.data.qpos[self._qpos_base[2]]
        v = qv[self._qvel_base[0]] * math.cos(yaw) + qv[self._qvel_base[1]] * math.sin(yaw)
        w = qv[self._qvel_base[2]]
        wheels = np.array([v - w * g.track_m / 2, v + w * g.track_m / 2]) / g.wheel_radius_m  # left, right
        if np.any(wheels != 0.0):
            wheels = wheels * self._wheel_scale + self.rng.normal(
                0.0, self.params.odometry_wheel_speed_noise_std_radps, 2
            )
        v_m = g.wheel_radius_m * (wheels[0] + wheels[1]) / 2
        w_m = g.wheel_radius_m * (wheels[1] - wheels[0]) / g.track_m
        self._measured_velocity = (v_m, w_m)
        dt = self.model.opt.timestep
        mid = self._odom[2] + w_m * dt / 2
        self._odom += (v_m * math.cos(mid) * dt, v_m * math.sin(mid) * dt, w_m * dt)
        self._odom[2] = angle_wrap(self._odom[2])

    def odometry_pose(self) -> Pose2D:
        """Wheel odometry in the odometry frame (its origin is the pose at the end of the reset)."""
        return Pose2D(float(self._odom[0]), float(self._odom[1]), float(self._odom[2]), self.time_s)

    def true_pose(self) -> Pose2D:
        """The base's true pose in the world frame (for the simulator and the evaluation only)."""
        x, y, yaw = (float(self.data.qpos[a]) for a in self._qpos_base)
        return Pose2D(x, y, angle_wrap(yaw), self.time_s)

    # ----- arm ------------------------------------------------------------------------------------
    def set_arm_targets(self, targets_deg: dict[str, float]) -> dict[str, float]:
        """Servo targets: arm joints in degrees (clipped to their limits), gripper 0 (closed)..100 (open).

        Returns the targets really applied.
        """
        applied = {}
        ctrl = self.data.ctrl
        for joint, value in targets_deg.items():
            if joint == "gripper":
                value = float(np.clip(value, 0.0, 100.0))
                half_gap = value / 100.0 * self.geometry.gripper_max_half_gap_m
                ctrl[self._act["finger_left"]] = half_gap
                ctrl[self._act["finger_right"]] = half_gap
            elif joint in ARM_JOINTS:
                lo, hi = np.degrees(self.model.actuator_ctrlrange[self._act[joint]])
                value = float(np.clip(value, lo, hi))
                ctrl[self._act[joint]] = math.radians(value)
            else:
                raise KeyError(f"unknown arm joint '{joint}'; joints: {', '.join((*ARM_JOINTS, 'gripper'))}")
            applied[joint] = value
        return applied

    def arm_positions_deg(self) -> dict[str, float]:
        """Measured joint positions: degrees, gripper 0..100 from the jaws' opening."""
        q = self.data.qpos
        out = {j: math.degrees(q[self._arm_qpos[j]]) for j in ARM_JOINTS}
        half_gap = (q[self._arm_qpos["finger_left"]] + q[self._arm_qpos["finger_right"]]) / 2
        out["gripper"] = float(100.0 * half_gap / self.geometry.gripper_max_half_gap_m)
        return out

    def tcp_position(self) -> np.ndarray:
        """World position of the gripper's tool centre point (between the jaws)."""
        return self.data.site_xpos[self._tcp_site].copy()

    # ----- world truth (simulator and evaluation only) ----------------------------------------------
    def object_positions(self) -> np.ndarray:
        return np.array([self.data.xpos[b] for b in self._object_bodies]).reshape(-1, 3)

    def set_object_position(self, index: int, xyz) -> None:
        """Move an object (test and scenario set-up only), at rest."""
        m = self.model
        joint = m.body_jntadr[self._object_bodies[index]]
        adr, dof = m.jnt_qposadr[joint], m.jnt_dofadr[joint]
        self.data.qpos[adr : adr + 3] = xyz
        self.data.qvel[dof : dof + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def _count_collisions(self) -> None:
        """Physics steps in which the base or the arm touched a wall, furniture or a person."""
        pairs = self.data.contact.geom[: self.data.ncon]
        robot = self._robot_geom[pairs]
        world = self._world_geom[pairs]
        if np.any((robot[:, 0] & world[:, 1]) | (robot[:, 1] & world[:, 0])):
            self.collision_steps += 1

    def _move_people(self) -> None:
        """Each person walks on unless the robot's base is within its stop distance of the way ahead."""
        dt = self.model.opt.timestep
        base = np.array([self.data.qpos[self._qpos_base[0]], self.data.qpos[self._qpos_base[1]]])
        for k, (person, mocap, way) in enumerate(zip(self.world.people, self._person_mocap, self._ways, strict=True)):
            walked = self._walked[k]
            reach = PERSON_RADIUS_M + ROBOT_RADIUS_M
            near = np.hypot(*(self.data.mocap_pos[mocap][:2] - base)) < person.stop_distance_m + reach
            if person.stop_distance_m > 0 and near:  # the way ahead is no farther than the stop distance
                ahead = (way(walked + f * person.stop_distance_m) for f in (0.5, 1.0))
                if min(np.hypot(*(a[:2] - base)) for a in ahead) < reach:
                    continue  # the robot is in the way: stand
            self._walked[k] = walked + person.speed_mps * dt
            self.data.mocap_pos[mocap] = way(self._walked[k])

    # ----- sensors --------------------------------------------------------------------------------
    def lidar_to_base(self) -> np.ndarray:
        out = np.eye(4)
        out[:3, 3] = self.model.site_pos[self._lidar_site]
        return out

    def scan(self) -> LidarScan:
        """The latest full rotation (10 Hz), cast when first asked for."""
        period = 1.0 / self.params.lidar.rotation_hz
        seq = int(math.floor(self.time_s / period + 1e-9))
        if self._scan_cache is not None and self._scan_cache[0] == seq:
            return self._scan_cache[1]
        points, ring, azimuth, geom = self.lidar.scan(self.data, self.rng)
        scan = LidarScan(points, ring, azimuth, seq * period, self.lidar_to_base(), seq)
        self.last_scan_geoms = geom
        self._scan_cache = (seq, scan)
        return scan

    @property
    def renderer(self) -> CameraRenderer:
        if self._renderer is None:
            self._renderer = CameraRenderer(self.model, CAMERA_WIDTH, CAMERA_HEIGHT)
        return self._renderer

    def camera_to_base(self, camera: str) -> np.ndarray:
        cam = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, self.model.cam_quat[cam])
        out = np.eye(4)
        out[:3, :3] = mujoco_camera_to_optical(rot.reshape(3, 3))
        out[:3, 3] = self.model.cam_pos[cam]
        return out

    def nav_frame(self) -> CameraFrame:
        """Navigation RGB-D frame; the per-pixel object instances go to ``last_nav_instances``."""
        r = self.renderer
        rgb = r.rgb(self.data, "nav")
        depth = noisy_depth(r.depth(self.data, "nav"), self.rng, noise_at_1m_m=self.params.depth_noise_at_1m_m)
        self.last_nav_instances = self.geom_instance[r.geom_ids(self.data, "nav")]
        self._nav_seq += 1
        return CameraFrame(rgb, depth, nav_camera_intrinsics(), self.camera_to_base("nav"), self.time_s, self._nav_seq)

    @property
    def nav_seq(self) -> int:
        """Sequence number of the last navigation frame (its ``CameraFrame.seq``)."""
        return self._nav_seq

    def render(self, camera: str) -> np.ndarray:
        return self.renderer.rgb(self.data, camera)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


class _PingPong:
    """A person's way: the position after walking some metres along the waypoints, back and forth (the
    segment lengths are computed once; people move at every physics step)."""

    def __init__(self, waypoints):
        self.points = np.asarray(waypoints, dtype=float)
        self.segments = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        self.ends = np.cumsum(self.segments)
        self.starts = np.concatenate([[0.0], self.ends])
        self.total = float(self.segments.sum())

    def __call__(self, walked_m: float) -> np.ndarray:
        pts = self.points
        if self.total <= 0:
            return np.array([*pts[0], 0.0])
        s = walked_m % (2 * self.total)
        s = s if s <= self.total else 2 * self.total - s
        k = min(int(np.searchsorted(self.ends, s, side="right")), len(self.segments) - 1)
        seg = self.segments[k]
        xy = pts[k] + (pts[k + 1] - pts[k]) * ((s - self.starts[k]) / seg if seg > 0 else 0.0)
        return np.array([xy[0], xy[1], 0.0])
