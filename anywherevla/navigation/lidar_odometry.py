"""LiDAR odometry: KISS-ICP on every VLP-16 rotation, de-skewed with its points' times.

The pose sources ``kiss_icp`` and ``kiss_icp+wheel`` (:mod:`.localization` names them and loads this
module when one is asked for). Each ``update()`` hands KISS-ICP every rotation that arrived since the
last one it handled, oldest first, each exactly once (``robot.read_scans(after_seq)``: a control cycle
slower than the LiDAR loses none), then propagates the pose to the wheel odometry's newest reading.
Per rotation, as KISS-ICP's ``register_frame`` does, a step a line:

1. usable points: finite, inside the range gate, in the base frame, the floor removed;
2. de-skew: KISS-ICP's own, with the points' times and the base's motion during the rotation (the wheel
   odometry's between the rotation's first and last point, else KISS-ICP's constant velocity);
3. initial guess: the last registered pose moved by the wheels since (or KISS-ICP's constant velocity);
4. voxelize, align to the local map with the adaptive threshold, learn the threshold;
5. add the scan to the local map if it is a key scan (moved 0.2 m or turned 5 degrees since the last).

The registered pose is the pose at the rotation's stamp (its last point) and goes into the source's
stamped history; so do the poses propagated by the wheels in between.
"""

from __future__ import annotations

import math
import time
from collections import deque

import numpy as np

from anywherevla.navigation.localization import (
    LocalizationConfig,
    PoseSource,
    pose2d_from_matrix,
    register_pose_source,
    relative_transform,
)
from anywherevla.navigation.mapping.deskew import deskew_scan
from anywherevla.navigation.pose_history import PoseHistory
from anywherevla.robots.interface import LidarScan, Pose2D

# De-skewed rotations kept for the mapping step that places them (it runs right after the registration; a
# second of rotations covers a step that comes late)
DESKEWED_KEPT = 10


class KissIcpSource(PoseSource):
    """LiDAR odometry with KISS-ICP on the robot's VLP-16 scans, optionally guided by the wheel odometry.

    ``use_wheel_odometry=False`` (source ``kiss_icp``): each registration starts from KISS-ICP's
    constant-velocity prediction; the pose changes only when a scan is registered.
    ``use_wheel_odometry=True`` (source ``kiss_icp+wheel``): each registration starts from the last
    registered pose moved by the wheel odometry since that scan (the odometry at the scan's own stamp,
    interpolated from its readings), and between scans the pose is propagated by the wheel odometry. A
    rotation stamped after the newest odometry reading waits for the next update.

    The first registered scan anchors KISS-ICP's map at the wheel-odometry pose of that moment (the
    origin when the source starts with the robot), so both sources report in the odometry frame.

    ``stats``: ``rotations`` (handed to the source), ``rotations_missed`` (gaps in ``seq``: rotations the
    robot no longer held when asked), ``scans_used``, ``scans_dropped_empty`` (fewer than ``min_points``
    usable points), ``scans_dropped_stale`` (stamp not newer than the last scan accepted),
    ``scans_dropped_malformed`` (points not an (N, 3) array, a non-finite stamp or mounting transform),
    ``points_dropped_nonfinite``, ``registrations_failed`` (the alignment gave a non-finite pose: the scan
    is dropped), ``scans_deskewed``. ``last_registration_s`` is the wall time of the last registration.
    """

    def __init__(self, robot, config: LocalizationConfig | None = None, use_wheel_odometry: bool = False):
        config = config if config is not None else LocalizationConfig()
        super().__init__(config.history)
        from kiss_icp.kiss_icp import KissICP

        self.robot = robot
        self.config = config.kiss_icp
        self.use_wheel_odometry = use_wheel_odometry
        self.name = "kiss_icp+wheel" if use_wheel_odometry else "kiss_icp"
        self._icp = KissICP(self.config.to_kiss_config())
        self._odometry = PoseHistory(config.history)  # the wheel odometry's readings
        self._scan_pose: np.ndarray | None = None  # base pose at the last registered scan (odometry frame)
        self._scan_stamp_s = 0.0
        self._odom_at_scan: np.ndarray | None = None  # wheel odometry at the last registered scan
        self._per_scan_motion = np.eye(4)  # constant-velocity model: motion over one scan period
        self._map_pose: np.ndarray | None = None  # pose of the last scan added to the local map
        self._last_seq: int | None = None  # seq of the last rotation handled
        self._last_stamp_s: float | None = None
        # The newest rotations as their registration de-skewed them (for the grids: one de-skew a rotation)
        self._deskewed: deque[LidarScan] = deque(maxlen=DESKEWED_KEPT)
        self.last_registration_s = 0.0
        self.stats = {
            "rotations": 0,
            "rotations_missed": 0,
            "scans_used": 0,
            "scans_dropped_empty": 0,
            "scans_dropped_stale": 0,
            "scans_dropped_malformed": 0,
            "points_dropped_nonfinite": 0,
            "registrations_failed": 0,
            "scans_deskewed": 0,
        }

    @property
    def last_seq(self) -> int | None:
        """The ``seq`` of the last rotation handed to the source (None before the first)."""
        return self._last_seq

    # -- the control-cycle entry point --
    def update(self) -> Pose2D:
        """Register every rotation that arrived since the last update, oldest first, then propagate the pose
        to the newest wheel-odometry reading."""
        odometry = self.robot.read_pose()
        self._odometry.add(odometry)
        scans = self.robot.read_scans(self._last_seq if self._last_seq is not None else -1)
        if self._last_seq is None:
            scans = scans[-1:]  # a source starts from the robot's newest rotation
        hold_s = self._odometry.config.max_hold_s
        for scan in scans:
            if self.use_wheel_odometry and scan.stamp_s > self._odometry.newest_s + hold_s:
                break  # the wheels have not reached the rotation's stamp yet: next update
            self.register_scan(scan, self._odometry_at(scan.stamp_s))
        self._propagate(odometry)
        return self._pose

    def register_scan(self, scan: LidarScan, odometry_pose: Pose2D | None = None) -> bool:
        """Register one rotation, with the wheel odometry at its stamp (``None``: not available).

        Returns True when the scan was registered, False when it was dropped (and counted in ``stats``).
        """
        self._count_rotation(getattr(scan, "seq", None))
        odom = odometry_pose.as_matrix() if odometry_pose is not None else None
        stamp = _finite_float(getattr(scan, "stamp_s", None))
        usable = self._usable_points(scan)
        if usable is None or stamp is None:
            self.stats["scans_dropped_malformed"] += 1
            self._propagate_matrix(odom, odometry_pose)
            return False
        if self._last_stamp_s is not None and stamp <= self._last_stamp_s:
            self.stats["scans_dropped_stale"] += 1
            self._propagate_matrix(odom, odometry_pose)
            return False
        self._last_stamp_s = stamp
        points, keep = usable
        if len(points) < self.config.min_points:
            self.stats["scans_dropped_empty"] += 1
            self._propagate_matrix(odom, odometry_pose)
            return False

        # KISS-ICP predicts the new pose as last_pose @ last_delta: set the motion it should assume.
        periods = (
            1 if self._scan_pose is None else max(1, round((stamp - self._scan_stamp_s) / self.config.scan_period_s))
        )
        if self._scan_pose is None:  # first scan: anchor the map at the odometry pose of this moment
            self._icp.last_pose = odom.copy() if odom is not None else np.eye(4)
            self._icp.last_delta = np.eye(4)
        elif self.use_wheel_odometry and odom is not None and self._odom_at_scan is not None:
            self._icp.last_delta = relative_transform(self._odom_at_scan, odom)
        else:
            self._icp.last_delta = np.linalg.matrix_power(self._per_scan_motion, periods)
        previous = np.array(self._icp.last_pose, dtype=float)

        start = time.perf_counter()
        points = self._deskew(scan, points, keep, stamp)
        new_pose = self._register(points)
        self.last_registration_s = time.perf_counter() - start
        if new_pose is None:
            self.stats["registrations_failed"] += 1
            self._icp.last_pose, self._icp.last_delta = previous, np.eye(4)
            self._propagate_matrix(odom, odometry_pose)
            return False

        if self._scan_pose is not None and periods == 1:  # over a gap the motion spans several periods
            self._per_scan_motion = relative_transform(previous, new_pose)
        self._scan_pose, self._scan_stamp_s = new_pose.copy(), stamp
        self._odom_at_scan = odom
        self.stats["scans_used"] += 1
        self._pose3d = new_pose.copy()
        self._set_pose(pose2d_from_matrix(new_pose, stamp))
        return True

    # -- the steps --
    def _deskew(self, scan: LidarScan, points: np.ndarray, keep: np.ndarray, stamp_s: float) -> np.ndarray:
        """KISS-ICP's de-skewing (:func:`~anywherevla.navigation.mapping.deskew.deskew_scan`): each point moved
        by the base's motion between its time and the rotation's last point, for a motion spread evenly over
        the rotation's times (the wheels' when they cover it, else KISS-ICP's constant velocity
        ``last_delta``). The whole rotation is de-skewed, in the LiDAR's frame, and kept for the grids
        (:meth:`deskewed_scan`); the usable points (``keep``, moved into the base frame) are registered."""
        if not self.config.deskew or getattr(scan, "point_time_s", None) is None:
            return points
        whole = np.asarray(scan.point_time_s, dtype=np.float64)  # every point's, not only the usable ones'
        whole = whole[np.isfinite(whole)]
        first_s, last_s = (float(whole.min()), float(whole.max())) if len(whole) else (0.0, 0.0)
        if last_s - first_s <= 0:
            return points  # one instant: nothing to undo (KISS-ICP would divide by zero)
        start, end = stamp_s + first_s, stamp_s + last_s
        if self.use_wheel_odometry and self._odometry.covers(start) and self._odometry.covers(end):
            motion = self._odometry.motion(start, end)
        else:
            motion = self._icp.last_delta
        deskewed = deskew_scan(scan, motion)
        self._deskewed.append(deskewed)
        self.stats["scans_deskewed"] += 1
        mount = np.asarray(scan.lidar_to_base, dtype=np.float64)
        return np.asarray(deskewed.points_xyz, dtype=np.float64)[keep] @ mount[:3, :3].T + mount[:3, 3]

    def deskewed_scan(self, seq: int) -> LidarScan | None:
        """The rotation ``seq`` as its registration de-skewed it (LiDAR frame, every point; None when it was
        not, or is no longer kept): the grids use it rather than de-skew it a second time."""
        return next((s for s in reversed(self._deskewed) if s.seq == seq), None)

    def _register(self, points: np.ndarray) -> np.ndarray | None:
        """KISS-ICP's ``register_frame`` after its pre-processing, adding the scan to the local map on key
        scans only.

        The prediction is ``last_pose @ last_delta`` as in KISS-ICP; the scan is down-sampled, aligned to
        the local map with the adaptive threshold, and the threshold learns from the prediction's error.
        Returns None (and changes nothing) when the alignment gives a non-finite pose.
        """
        icp = self._icp
        source, frame_downsample = icp.voxelize(points)
        sigma = icp.adaptive_threshold.get_threshold()
        initial_guess = icp.last_pose @ icp.last_delta
        new_pose = np.asarray(
            icp.registration.align_points_to_map(
                points=source,
                voxel_map=icp.local_map,
                initial_guess=initial_guess,
                max_correspondance_distance=3 * sigma,
                kernel=sigma,
            ),
            dtype=float,
        )
        if not np.isfinite(new_pose).all():
            return None
        icp.adaptive_threshold.update_model_deviation(relative_transform(initial_guess, new_pose))
        if self._is_key_scan(new_pose):
            icp.local_map.update(frame_downsample, new_pose)
            self._map_pose = new_pose.copy()
        icp.last_delta = relative_transform(icp.last_pose, new_pose)
        icp.last_pose = new_pose
        return new_pose.copy()

    def _is_key_scan(self, pose: np.ndarray) -> bool:
        if self._map_pose is None:
            return True
        motion = relative_transform(self._map_pose, pose)
        turned_deg = math.degrees(math.acos(float(np.clip((np.trace(motion[:3, :3]) - 1) / 2, -1.0, 1.0))))
        return (
            float(np.linalg.norm(motion[:3, 3])) >= self.config.map_update_min_distance_m
            or turned_deg >= self.config.map_update_min_rotation_deg
        )

    def _usable_points(self, scan: LidarScan) -> tuple[np.ndarray, np.ndarray] | None:
        """Finite points inside the range gate, in the base frame (float64), and which of the scan's points they
        are (a mask); None when the scan is malformed (points and times of different lengths included)."""
        try:
            points = np.asarray(scan.points_xyz, dtype=np.float64)
            mount = np.asarray(scan.lidar_to_base, dtype=np.float64)
            times = getattr(scan, "point_time_s", None)
            times = None if times is None else np.asarray(times, dtype=np.float64)
        except (TypeError, ValueError, AttributeError):
            return None
        if points.ndim != 2 or points.shape[1] != 3 or mount.shape != (4, 4) or not np.isfinite(mount).all():
            if points.size == 0 and mount.shape == (4, 4) and np.isfinite(mount).all():
                return np.zeros((0, 3)), np.zeros(0, bool)  # an empty scan of any shape is empty, not malformed
            return None
        if times is not None and times.shape != (len(points),):
            return None
        keep = np.isfinite(points).all(axis=1)
        self.stats["points_dropped_nonfinite"] += int(len(points) - keep.sum())
        range_sq = np.einsum("ij,ij->i", points, points)
        keep &= (range_sq >= self.config.min_range_m**2) & (range_sq <= self.config.max_range_m**2)
        points = points[keep] @ mount[:3, :3].T + mount[:3, 3]
        if self.config.min_point_height_m is not None:
            low = points[:, 2] < self.config.min_point_height_m
            keep[np.flatnonzero(keep)[low]] = False
            points = points[~low]
        return points, keep

    # -- helpers --
    def _count_rotation(self, seq) -> None:
        self.stats["rotations"] += 1
        if isinstance(seq, int | np.integer):
            if self._last_seq is not None and seq > self._last_seq + 1:
                self.stats["rotations_missed"] += int(seq - self._last_seq - 1)
            if self._last_seq is None or seq > self._last_seq:
                self._last_seq = int(seq)

    def _odometry_at(self, t: float) -> Pose2D | None:
        """The wheel odometry at time ``t``: interpolated, or its first reading for a time before it."""
        if not len(self._odometry):
            return None
        return self._odometry.pose_at(min(max(t, self._odometry.oldest_s), self._odometry.newest_s))

    def _propagate(self, odometry_pose: Pose2D | None) -> None:
        self._propagate_matrix(odometry_pose.as_matrix() if odometry_pose is not None else None, odometry_pose)

    def _propagate_matrix(self, odom: np.ndarray | None, odometry_pose: Pose2D | None) -> None:
        """Keep the last pose; with the wheels, move it by the odometry's motion since the last scan."""
        if self._scan_pose is None:  # nothing registered yet: the wheel odometry is all there is
            if odometry_pose is not None:
                self._pose3d = None
                self._set_pose(odometry_pose)
            return
        if self.use_wheel_odometry and odom is not None and self._odom_at_scan is not None:
            self._pose3d = self._scan_pose @ relative_transform(self._odom_at_scan, odom)
            self._set_pose(pose2d_from_matrix(self._pose3d, odometry_pose.stamp_s))


def _finite_float(value) -> float | None:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


@register_pose_source("kiss_icp")
def _make_kiss_icp(robot, config: LocalizationConfig) -> KissIcpSource:
    return KissIcpSource(robot, config, use_wheel_odometry=False)


@register_pose_source("kiss_icp+wheel")
def _make_kiss_icp_wheel(robot, config: LocalizationConfig) -> KissIcpSource:
    return KissIcpSource(robot, config, use_wheel_odometry=True)


__all__ = ["KissIcpSource"]
