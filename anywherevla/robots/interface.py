"""The one robot interface the mission code sees, implemented by the real HermesBot and the simulator.

Beside LeRobot's ``Robot`` methods (arm and VLA cameras, for the policy), a mobile manipulator offers
the LiDAR, the navigation camera, its pose, base velocity commands and a clock. Time always comes from
``robot.clock``: simulated time in the simulator, wall time on the robot, so the same code runs on both.

The contract of a sensor read is the same on every robot:

- a read (``read_scan``, ``read_nav_camera``, ``read_pose``) returns the newest sample the sensor has
  delivered, stamped with the time it was captured (``stamp_s`` on ``robot.clock``), and never waits
  for a fresh one: the caller sees how old it is (``clock.now() - stamp_s``);
- ``read_scans(after_seq)`` returns every rotation newer than ``after_seq`` that the robot still holds,
  oldest first, also without waiting: a consumer that must see each rotation once (the LiDAR odometry)
  keeps the last ``seq`` it handled;
- waiting for the next sample is its own call, ``wait_for_scan(after_seq, timeout_s)``, used where a
  wait is meant (start-up, a preflight check);
- a read before the sensor delivered anything raises :class:`SensorNotReady`, naming the sensor.

LeRobot's ``get_observation()`` reads every VLA camera. Our robots also take ``cameras`` (the names to
read); :func:`observe` passes it where the robot takes it, so a phase reads only the cameras its policy
uses (none for the scripted grasp) and a camera nobody reads is not asked for frames.
"""

from __future__ import annotations

import inspect
import math
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np


def angle_wrap(angle):
    """Angle(s) in radians wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class Pose2D:
    """A planar pose: metres and radians, counter-clockwise yaw, in the robot's odometry frame."""

    x: float
    y: float
    yaw: float
    stamp_s: float = 0.0

    def as_matrix(self) -> np.ndarray:
        """Homogeneous 4x4 transform from the base frame to the odometry frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, -s, 0, self.x], [s, c, 0, self.y], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=float)


@dataclass(frozen=True)
class LidarScan:
    """One full LiDAR rotation.

    points_xyz: (N, 3) float32 metres in the LiDAR frame (x forward, z up);
    ring: (N,) uint8 laser ring, 0 = lowest elevation; azimuth_deg: (N,) float32, 0 = forward,
    counter-clockwise; stamp_s: capture time of the rotation's last point on the robot's clock;
    lidar_to_base: 4x4 mounting transform; seq: the rotation's number, increasing by one per rotation
    delivered; point_time_s: (N,) float32 capture time of each point relative to ``stamp_s`` (all <= 0),
    for de-skewing (the rotation takes 0.1 s, and the robot moves meanwhile).
    """

    points_xyz: np.ndarray
    ring: np.ndarray
    azimuth_deg: np.ndarray
    stamp_s: float
    lidar_to_base: np.ndarray
    seq: int = 0
    point_time_s: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.points_xyz)


@dataclass(frozen=True)
class CameraFrame:
    """An RGB-D frame from the navigation camera.

    rgb: (H, W, 3) uint8; depth_m: (H, W) float32 metres along the optical axis, 0 = no reading;
    intrinsics: 3x3 pinhole matrix K; camera_to_base: 4x4 transform of the optical frame (OpenCV
    convention: x right, y down, z forward) in the base frame; stamp_s: capture time on the robot's
    clock (not the time it was read); RGB and depth are one capture.
    """

    rgb: np.ndarray
    depth_m: np.ndarray
    intrinsics: np.ndarray
    camera_to_base: np.ndarray
    stamp_s: float
    seq: int = 0


class SensorNotReady(LookupError):
    """A sensor was read before it delivered its first sample."""


@runtime_checkable
class Clock(Protocol):
    def now(self) -> float: ...

    def sleep(self, duration_s: float) -> None: ...


class WallClock:
    """Wall time, for the real robot."""

    def now(self) -> float:
        return time.monotonic()

    def sleep(self, duration_s: float) -> None:
        if duration_s > 0:
            time.sleep(duration_s)


def selected_cameras(cameras: dict, names: Iterable[str] | None) -> list[str]:
    """The names of ``cameras`` to read for a ``get_observation(cameras=names)`` (None: all); ValueError
    naming the robot's cameras when one is not among them."""
    if names is None:
        return list(cameras)
    names = list(names)
    unknown = [n for n in names if n not in cameras]
    if unknown:
        raise ValueError(f"unknown cameras {unknown}; this robot's cameras are {sorted(cameras) or 'none'}")
    return names


def observe(robot, cameras: Iterable[str] | None = None) -> dict:
    """``robot.get_observation()`` reading only ``cameras`` (None: all) where the robot takes a camera
    selection (ours do; LeRobot's robots read all)."""
    if cameras is None:
        return robot.get_observation()
    try:
        takes = "cameras" in inspect.signature(robot.get_observation).parameters
    except (TypeError, ValueError):
        takes = False
    return robot.get_observation(cameras=list(cameras)) if takes else robot.get_observation()


@runtime_checkable
class MobileManipulator(Protocol):
    """What mission code may use, besides LeRobot's ``get_observation`` / ``send_action``."""

    clock: Clock

    def read_scan(self) -> LidarScan: ...

    def read_scans(self, after_seq: int) -> list[LidarScan]: ...

    def wait_for_scan(self, after_seq: int, timeout_s: float) -> LidarScan: ...

    def read_nav_camera(self) -> CameraFrame: ...

    def read_pose(self) -> Pose2D: ...

    def send_base_velocity(self, v_mps: float, w_radps: float) -> None: ...

    def stop_base(self) -> None: ...
