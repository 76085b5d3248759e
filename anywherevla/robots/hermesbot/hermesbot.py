"""LeRobot robot ``hermesbot``: the real HermesBot behind the same interface as the simulator.

It composes LeRobot's SO-101 follower (its Feetech bus, calibration files and ``max_relative_target``),
the differential base (the driver named in the config), the VLA cameras (LeRobot camera configs), the
VLP-16 and the navigation RGB-D camera. Features match ``hermesbot_sim``: six ``<motor>.pos`` (degrees,
the gripper 0..100), with ``use_base`` also ``x.vel`` (m/s) and ``theta.vel`` (deg/s), and one image per
VLA camera (``wrist``, ``base``, ``third_person``). Beside LeRobot's methods it offers ``read_scan()``,
``read_scans()``, ``wait_for_scan()``, ``read_nav_camera()``, ``read_pose()`` (wheel odometry),
``send_base_velocity()``, ``stop_base()`` and ``clock`` (wall time). Reads follow the sensor contract of
:mod:`anywherevla.robots.interface`: the newest sample with its capture time, never a wait.

Calibration is the SO-101's own: ``lerobot-calibrate --robot.type=hermesbot --robot.id=NAME`` writes
``<calibration_dir>/NAME.json`` (by default under LeRobot's calibration folder, ``robots/hermesbot``),
and ``connect`` writes it to the servos when they disagree.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Iterable
from functools import cached_property

import numpy as np
from lerobot.cameras import Camera, make_cameras_from_configs
from lerobot.lerobot_types import RobotAction, RobotObservation
from lerobot.robots import Robot
from lerobot.robots.so_follower import SO101Follower, SO101FollowerConfig
from lerobot.utils.decorators import check_if_already_connected, check_if_not_connected

from anywherevla.robots.hermesbot.base import BaseDriver
from anywherevla.robots.hermesbot.config_hermesbot import (
    BaseDriverConfig,
    FeetechBaseConfig,
    HermesBotConfig,
    ModbusBaseConfig,
)
from anywherevla.robots.hermesbot.depth_alignment import DepthToColor, realsense_depth_to_color
from anywherevla.robots.hermesbot.feetech_timeout import set_reply_timeout
from anywherevla.robots.hermesbot.vlp16 import VLP16, mounting_transform
from anywherevla.robots.hermesbot_description import MOTORS
from anywherevla.robots.interface import CameraFrame, LidarScan, Pose2D, SensorNotReady, WallClock, selected_cameras

logger = logging.getLogger(__name__)

BASE_KEYS = ("x.vel", "theta.vel")
# Camera body axes (x forward, y left, z up) -> OpenCV optical axes (x right, y down, z forward).
BODY_TO_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def make_base_driver(config: BaseDriverConfig, clock=None) -> BaseDriver:
    """The base driver a config names."""
    if isinstance(config, ModbusBaseConfig):
        from anywherevla.robots.hermesbot.modbus_base import ModbusBase

        return ModbusBase(config, clock)
    if isinstance(config, FeetechBaseConfig):
        from anywherevla.robots.hermesbot.feetech_base import FeetechBase

        return FeetechBase(config, clock)
    raise ValueError(f"no base driver for {type(config).__name__}; choose base.type modbus or feetech")


class PartNotAnswering(ConnectionError):
    """A part of the robot that could not be reached when connecting: which, at which port or address, why."""

    def __init__(self, part: str, address: str, cause: BaseException | str):
        self.part, self.address = part, address
        self.reason = " ".join(str(cause).split()) or type(cause).__name__
        super().__init__(f"the {part} ({address}) did not answer: {self.reason}")


def _camera_address(config) -> str:
    where = next(
        (getattr(config, k) for k in ("serial_number_or_name", "index_or_path", "address") if getattr(config, k, None)),
        None,
    )
    return f"{config.type} {where}" if where is not None else config.type


class HermesBot(Robot):
    config_class = HermesBotConfig
    name = "hermesbot"

    def __init__(self, config: HermesBotConfig):
        super().__init__(config)
        self.config = config
        self.clock = WallClock()
        self.arm = SO101Follower(
            SO101FollowerConfig(
                port=config.port,
                id=config.id,
                calibration_dir=self.calibration_dir,  # one calibration file, HermesBot's
                max_relative_target=config.max_relative_target,
                use_degrees=config.use_degrees,
                disable_torque_on_disconnect=config.disable_torque_on_disconnect,
                num_read_retries=config.num_read_retries,
            )
        )
        set_reply_timeout(self.arm.bus, config.arm_reply_timeout_ms)
        self.base: BaseDriver | None = make_base_driver(config.base, self.clock) if config.base else None
        self.lidar: VLP16 | None = VLP16(config.lidar, self.clock) if config.lidar else None
        # Built when connecting: a camera whose library is missing is a part that does not answer, named then.
        self.cameras: dict[str, Camera] = {}
        self.nav_camera: Camera | None = None
        self._nav_intrinsics: np.ndarray | None = None
        self._nav_alignment: DepthToColor | None = None  # RealSense: its depth onto its colour pixels
        self._nav_seq = 0
        self._nav_capture: float | None = None  # capture time of the last frame read (camera's own clock)
        # Cameras stamp captures on time.perf_counter(): this offset puts them on the robot's clock.
        self._perf_to_clock_s = self.clock.now() - time.perf_counter()
        self._camera_to_base = mounting_transform(config.nav_camera_xyz_m, config.nav_camera_rpy_deg)
        self._camera_to_base[:3, :3] = self._camera_to_base[:3, :3] @ BODY_TO_OPTICAL
        self._connected = False

    # ----- features -------------------------------------------------------------------------------
    @property
    def _state_ft(self) -> dict[str, type]:
        ft = {f"{m}.pos": float for m in MOTORS}
        if self.config.use_base:
            ft.update(dict.fromkeys(BASE_KEYS, float))
        return ft

    @property
    def _cameras_ft(self) -> dict[str, tuple]:
        return {name: (cfg.height, cfg.width, 3) for name, cfg in self.config.cameras.items()}

    @cached_property
    def observation_features(self) -> dict[str, type | tuple]:
        return {**self._state_ft, **self._cameras_ft}

    @cached_property
    def action_features(self) -> dict[str, type]:
        return self._state_ft

    # ----- connection -----------------------------------------------------------------------------
    @property
    def is_connected(self) -> bool:
        return self._connected

    def parts(self) -> dict[str, str]:
        """Every part that must answer, in the order ``connect`` reaches them: its name -> port or address."""
        c = self.config
        parts = {"arm": f"port {c.port}"}
        if c.base is not None:
            parts["base"] = f"port {c.base.port}"
        if c.lidar is not None:
            sender = f" from {c.lidar.sensor_ip}" if c.lidar.sensor_ip else ""
            parts["LiDAR"] = f"port {c.lidar.port} (UDP on {c.lidar.host}{sender})"
        for name, camera in c.cameras.items():
            parts[f"camera {name}"] = _camera_address(camera)
        if c.nav_camera is not None:
            parts["navigation camera"] = _camera_address(c.nav_camera)
        return parts

    @check_if_already_connected
    def connect(self, calibrate: bool = True) -> None:
        """Arm first (calibration, PID, torque), then the base, the LiDAR and the cameras. When one part
        fails, the parts already connected are disconnected again (wheels stopped, torque off), and the
        error is a :class:`PartNotAnswering` naming the part and its port or address."""
        parts = self.parts()
        part = "arm"
        try:
            self.arm.connect(calibrate=calibrate)
            if self.base is not None:
                part = "base"
                self.base.connect()
            if self.lidar is not None:
                part = "LiDAR"
                self.lidar.start()
            for name, config in self.config.cameras.items():
                part = f"camera {name}"
                self.cameras[name] = make_cameras_from_configs({name: config})[name]
                self.cameras[name].connect()
            if self.config.nav_camera is not None:
                part = "navigation camera"
                self.nav_camera = make_cameras_from_configs({"nav": self.config.nav_camera})["nav"]
                self.nav_camera.connect()
                self._nav_intrinsics = self._nav_camera_intrinsics()
                profile = getattr(self.nav_camera, "rs_profile", None)
                if profile is not None:
                    self._nav_alignment = realsense_depth_to_color(profile)
        except BaseException as e:
            self._disconnect_parts()
            if isinstance(e, (ValueError, TypeError)) or not isinstance(e, Exception):
                raise  # a bad setting or an interrupt, not a part that does not answer
            raise PartNotAnswering(part, parts[part], e) from e
        self._connected = True
        logger.info("%s connected", self)

    @property
    def is_calibrated(self) -> bool:
        return self.arm.is_calibrated

    def calibrate(self) -> None:
        """LeRobot's SO-101 calibration (the middle of the range, then each joint through its range)."""
        self.arm.calibrate()
        self.calibration = self.arm.calibration

    def configure(self) -> None:
        """The arm's servo settings; the base driver configures its controllers when it connects."""
        self.arm.configure()

    # ----- LeRobot I/O ----------------------------------------------------------------------------
    @check_if_not_connected
    def get_observation(self, cameras: Iterable[str] | None = None) -> RobotObservation:
        """The arm's joints, the base's velocities and the VLA cameras' newest images; ``cameras`` names the
        cameras to read (None: all, LeRobot's observation): a camera nobody reads is not asked for frames."""
        obs: RobotObservation = self.arm.get_observation()
        if self.config.use_base:
            v, w = self.base.measured_velocity
            obs["x.vel"] = v
            obs["theta.vel"] = math.degrees(w)
        for name in selected_cameras(self.cameras, cameras):
            obs[name] = self.cameras[name].read_latest()
        return obs

    @check_if_not_connected
    def send_action(self, action: RobotAction) -> RobotAction:
        """Joint targets (capped by ``max_relative_target``) and base velocities (clipped by the base's
        limits); returns what was really sent."""
        unknown = set(action) - set(self.action_features)
        if unknown:
            raise ValueError(f"unknown action keys {sorted(unknown)}; this robot takes {list(self.action_features)}")
        sent = self.arm.send_action({k: v for k, v in action.items() if k.endswith(".pos")})
        if self.config.use_base and any(k in action for k in BASE_KEYS):
            v, w = self.base.set_velocity(float(action.get("x.vel", 0.0)), math.radians(action.get("theta.vel", 0.0)))
            sent["x.vel"], sent["theta.vel"] = v, math.degrees(w)
        return sent

    @check_if_not_connected
    def disconnect(self) -> None:
        self._disconnect_parts()
        self._connected = False
        logger.info("%s disconnected", self)

    def _disconnect_parts(self) -> None:
        """Wheels stopped and the arm's torque off first; then the sensors. Never raises half-way."""
        parts = [("base", self.base.disconnect if self.base and self.base.is_connected else None)]
        parts.append(("arm", self.arm.disconnect if self.arm.is_connected else None))
        parts.append(("lidar", self.lidar.stop if self.lidar else None))
        cameras = dict(self.cameras, nav=self.nav_camera) if self.nav_camera else dict(self.cameras)
        parts += [(f"camera {n}", c.disconnect if c.is_connected else None) for n, c in cameras.items()]
        self.cameras, self.nav_camera = {}, None
        for what, disconnect in parts:
            if disconnect is None:
                continue
            try:
                disconnect()
            except Exception as e:
                logger.error("%s: could not disconnect the %s cleanly: %s", self, what, e)

    # ----- mobile-manipulator interface -------------------------------------------------------------
    @check_if_not_connected
    def read_scan(self) -> LidarScan:
        """The newest full VLP-16 rotation (points in the LiDAR frame, with ring, azimuth and time), without
        waiting for a fresh one."""
        return self._require_lidar().read_scan()

    @check_if_not_connected
    def read_scans(self, after_seq: int) -> list[LidarScan]:
        """Every VLP-16 rotation the driver holds that is newer than ``after_seq``, oldest first."""
        return self._require_lidar().read_scans(after_seq)

    @check_if_not_connected
    def wait_for_scan(self, after_seq: int, timeout_s: float | None = None) -> LidarScan:
        """The newest rotation once one newer than ``after_seq`` has arrived (TimeoutError after ``timeout_s``)."""
        return self._require_lidar().wait_for_scan(after_seq, timeout_s)

    @check_if_not_connected
    def read_nav_camera(self) -> CameraFrame:
        """The navigation camera's newest RGB-D frame, stamped with its capture time; depth in metres on the
        colour image's pixels (a RealSense's depth re-projected there), 0 where it has no reading.

        Colour, depth and stamp are taken together under the camera's frame lock (LeRobot's RealSense and
        the ``zmq_rgbd`` camera keep them so), so they are one capture; the frame's ``seq`` grows only
        when the capture is new."""
        if self.nav_camera is None:
            raise RuntimeError(f"{self} has no navigation camera configured (robot.nav_camera)")
        camera = self.nav_camera
        camera.read_latest()  # starts the camera's reader where it starts on demand
        with camera.frame_lock:
            rgb, depth_mm, captured = camera.latest_color_frame, camera.latest_depth_frame, camera.latest_timestamp
        if rgb is None or depth_mm is None or captured is None:
            raise SensorNotReady(f"the navigation camera {camera} has delivered no RGB-D frame yet")
        depth_m = depth_mm[..., 0].astype(np.float32) / 1000.0
        if self._nav_alignment is not None:
            depth_m = self._nav_alignment.align(depth_m)
        if captured != self._nav_capture:
            self._nav_capture = captured
            self._nav_seq += 1
        return CameraFrame(
            rgb=rgb,
            depth_m=depth_m,
            intrinsics=self._nav_intrinsics,
            camera_to_base=self._camera_to_base.copy(),
            stamp_s=captured + self._perf_to_clock_s,
            seq=self._nav_seq,
        )

    @check_if_not_connected
    def read_pose(self) -> Pose2D:
        """Wheel odometry; its origin is where the robot stood when it connected."""
        return self._require_base().pose

    @check_if_not_connected
    def send_base_velocity(self, v_mps: float, w_radps: float) -> None:
        self._require_base().set_velocity(v_mps, w_radps)

    @check_if_not_connected
    def stop_base(self) -> None:
        self._require_base().stop()

    # ----- internals --------------------------------------------------------------------------------
    def _require_lidar(self) -> VLP16:
        if self.lidar is None:
            raise RuntimeError(f"{self} has no LiDAR configured (robot.lidar)")
        return self.lidar

    def _require_base(self) -> BaseDriver:
        if self.base is None:
            raise RuntimeError(f"{self} has no base configured (robot.base: modbus or feetech)")
        return self.base

    def _nav_camera_intrinsics(self) -> np.ndarray:
        if self.config.nav_camera_intrinsics_px is not None:
            fx, fy, cx, cy = self.config.nav_camera_intrinsics_px
        else:
            profile = getattr(self.nav_camera, "rs_profile", None)
            if profile is None:
                raise ValueError(
                    f"cannot ask {self.nav_camera} for its intrinsics; set robot.nav_camera_intrinsics_px "
                    "to (fx, fy, cx, cy) in pixels"
                )
            import pyrealsense2 as rs

            k = profile.get_stream(rs.stream.color).as_video_stream_profile().get_intrinsics()
            fx, fy, cx, cy = k.fx, k.fy, k.ppx, k.ppy
        return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
