"""A LiDAR rotation as it would be seen at one instant: its last point's, the scan's stamp.

The VLP-16 turns once in 0.1 s and the robot moves meanwhile, so a rotation's points are seen from a
sliding pose: placed with one pose, a wall seen at the start of the turn and again at its end lands twice,
a few degrees apart. :func:`deskew_scan` moves every point to where the sensor would have seen it at the
rotation's stamp, with KISS-ICP's own de-skewing (each point moved by the fraction of the rotation's motion
left after its time) and the base's motion during the rotation from the pose history
(:func:`rotation_motion`), or the motion the LiDAR odometry de-skewed the rotation with for its registration
(the mapper then takes that result: one de-skew a rotation). The grids and the people tracker use the result,
placed with the pose at the scan's stamp. Ring, azimuth and order of the points are kept; the points' times
become 0.
"""

from __future__ import annotations

from dataclasses import replace
from functools import cache

import numpy as np

from anywherevla.robots.interface import LidarScan


@cache
def _preprocessor():
    from kiss_icp.preprocess import Preprocessor

    # No range gate here (every point is kept, in order); de-skewing on; one thread (the caller's).
    return Preprocessor(max_range=np.inf, min_range=-1.0, deskew=True, max_num_threads=1)


def rotation_motion(scan: LidarScan, pose_at) -> np.ndarray | None:
    """The base's motion (4x4, in the base frame at the rotation's first point) from the rotation's first
    point to its last, from ``pose_at(t)``; None when the scan has no point times or the poses are not known
    (``pose_at`` raises ``LookupError``)."""
    times = scan.point_time_s
    if times is None or len(times) == 0:
        return None
    first_s = scan.stamp_s + float(np.min(times))
    last_s = scan.stamp_s + float(np.max(times))
    if last_s <= first_s:
        return None
    try:
        start, end = pose_at(first_s).as_matrix(), pose_at(last_s).as_matrix()
    except LookupError:
        return None
    return np.linalg.inv(start) @ end


def deskew_scan(scan: LidarScan, base_motion: np.ndarray) -> LidarScan:
    """The scan with its points (LiDAR frame) de-skewed for ``base_motion``, the base's motion over the
    rotation's times (first to last point). Non-finite points are left as they are."""
    times = np.asarray(scan.point_time_s, dtype=np.float64)
    points = np.asarray(scan.points_xyz, dtype=np.float64)
    mount = np.asarray(scan.lidar_to_base, dtype=np.float64)
    lidar_motion = np.linalg.inv(mount) @ base_motion @ mount  # the same motion, of the sensor's frame
    finite = np.isfinite(points).all(axis=1) & np.isfinite(times)
    moved = points.copy()
    moved[finite] = _preprocessor().preprocess(points[finite], times[finite], lidar_motion)
    return replace(scan, points_xyz=moved.astype(np.float32), point_time_s=np.zeros(len(points), np.float32))
