"""Pose sources on the simulated HermesBot: KISS-ICP tracks the truth, the other sources are what they say,
bad scans are dropped and counted, and bad configs are refused with the allowed values named."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from anywherevla.navigation.lidar_odometry import KissIcpSource
from anywherevla.navigation.localization import (
    KissIcpConfig,
    LocalizationConfig,
    PoseSource,
    available_pose_sources,
    make_pose_source,
)
from anywherevla.robots.interface import LidarScan, Pose2D
from anywherevla.sim.config_hermesbot_sim import HermesBotSimConfig
from anywherevla.sim.hermesbot_sim import HermesBotSim

CONTROL_PERIOD_S = 0.05  # 20 Hz control, the LiDAR at 10 Hz
# (duration s, v m/s, w rad/s) from the start pose in `lab` (5, 4, east): east between the benches and the
# assembly table, an arc to the north through the gap between workbenches 1 and 2, a turn in place, on.
DRIVE = [(3.0, 0.3, 0.0), (2.6, 0.15, 0.6), (2.0, 0.3, 0.0), (2.0, 0.0, -0.7), (2.0, 0.25, 0.2)]
LATE_START_S = 6.0  # a second fused source starts here, with the robot already away from the origin


def _angle(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _truth_in_odometry_frame(sim) -> tuple[float, float, float]:
    """The true pose relative to the world file's start pose, computed here independently."""
    true = sim.true_pose()
    start = sim.world.robot
    x0, y0, yaw0 = start.xy[0], start.xy[1], math.radians(start.yaw_deg)
    dx, dy = true.x - x0, true.y - y0
    c, s = math.cos(yaw0), math.sin(yaw0)
    return c * dx + s * dy, -s * dx + c * dy, _angle(true.yaw - yaw0)


@pytest.fixture(scope="module")
def drive():
    """One scripted drive with every source updated each control cycle; the log of what they said."""
    robot = HermesBotSim(HermesBotSimConfig(world="lab", camera_names=[]))
    robot.connect()
    sim = robot.simulation
    names = ["sim_truth", "wheel_odometry", "kiss_icp", "kiss_icp+wheel"]
    sources = {name: make_pose_source(name, robot) for name in names}
    log = {name: [] for name in [*names, "late", "truth", "truth_s", "read_pose", "scan_seq"]}
    first_seq = robot.read_scan().seq
    initial = {name: source.update() for name, source in sources.items()}
    late = None
    for duration, v, w in DRIVE:
        for _ in range(round(duration / CONTROL_PERIOD_S)):
            robot.send_base_velocity(v, w)
            robot.clock.sleep(CONTROL_PERIOD_S)
            if late is None and robot.clock.now() >= LATE_START_S:
                late = make_pose_source("kiss_icp+wheel", robot)
                log["late_start"] = robot.read_pose()
            for name, source in sources.items():
                log[name].append(source.update())
            if late is not None:
                log["late"].append(late.update())
            log["truth"].append(_truth_in_odometry_frame(sim))
            log["truth_s"].append(robot.clock.now())
            log["read_pose"].append(robot.read_pose())
            log["scan_seq"].append(robot.read_scan().seq)
    robot.stop_base()
    scans = [robot.read_scan()]
    robot.clock.sleep(0.1)
    scans.append(robot.read_scan())
    yield {
        "robot": robot,
        "sources": sources,
        "log": log,
        "initial": initial,
        "late": late,
        "scans": scans,
        "first_seq": first_seq,
    }
    robot.disconnect()


def _truth_at(log, stamps_s):
    """The truth at the given times, interpolated between the control cycles' (the yaw unwrapped)."""
    truth = np.array(log["truth"])
    yaw = np.unwrap(truth[:, 2])
    return np.stack([np.interp(stamps_s, log["truth_s"], column) for column in (truth[:, 0], truth[:, 1], yaw)], 1)


def _errors(poses, truth):
    pos = np.array([math.hypot(p.x - t[0], p.y - t[1]) for p, t in zip(poses, truth, strict=True)])
    yaw = np.array([abs(_angle(p.yaw - t[2])) for p, t in zip(poses, truth, strict=True)])
    return pos, yaw


def test_the_drive_moves_and_turns_clear_of_the_furniture(drive):
    log = drive["log"]
    x, y, _ = log["truth"][-1]
    most_turned_deg = max(abs(math.degrees(t[2])) for t in log["truth"])
    assert math.hypot(x, y) > 1.5 and most_turned_deg > 60  # a real drive, not a crawl in place
    wheel_pos, _ = _errors(log["read_pose"], log["truth"])
    assert wheel_pos.max() < 0.03  # no collision: bumping into a bench would push the base sideways


def test_sim_truth_is_the_true_pose_in_the_odometry_frame(drive):
    log = drive["log"]
    start = drive["initial"]["sim_truth"]
    assert (start.x, start.y, start.yaw) == pytest.approx((0.0, 0.0, 0.0), abs=1e-6)  # where read_pose is zero
    for pose, truth in zip(log["sim_truth"], log["truth"], strict=True):
        assert (pose.x, pose.y) == pytest.approx(truth[:2], abs=1e-9)
        assert _angle(pose.yaw - truth[2]) == pytest.approx(0.0, abs=1e-9)


def test_wheel_odometry_is_read_pose(drive):
    log = drive["log"]
    assert log["wheel_odometry"] == log["read_pose"]
    assert drive["sources"]["wheel_odometry"].stats["updates"] == len(log["read_pose"]) + 1


@pytest.mark.parametrize("name", ["kiss_icp", "kiss_icp+wheel"])
def test_kiss_icp_tracks_the_drive(drive, name):
    log = drive["log"]
    # Each pose against the truth at its own stamp: the fused source's is its cycle's, the pure LiDAR
    # source's the time of the last rotation it registered (up to a cycle before).
    poses = log[name]
    pos, yaw = _errors(poses, _truth_at(log, [p.stamp_s for p in poses]))
    assert pos[-1] < 0.04 and math.degrees(yaw[-1]) < 1.0
    # The scans are swept over 0.1 s. The fused source de-skews them with the wheels' motion; the pure LiDAR
    # source with its constant-velocity model, which is wrong for the rotation after each abrupt change of
    # speed in the drive, so its worst pose is a little farther off.
    worst_m, worst_deg = {"kiss_icp": (0.08, 2.5), "kiss_icp+wheel": (0.05, 1.0)}[name]
    assert pos.max() < worst_m and math.degrees(yaw.max()) < worst_deg
    wheel_pos, _ = _errors(log["wheel_odometry"], log["truth"])
    stats = drive["sources"][name].stats
    # every rotation registered once, from the newest at the start to the newest at the end; the scans
    # are de-skewed; nothing dropped on clean scans
    rotations = log["scan_seq"][-1] - drive["first_seq"] + 1
    assert stats["rotations"] == stats["scans_used"] == stats["scans_deskewed"] == rotations
    assert stats["rotations_missed"] == 0
    assert stats["scans_dropped_empty"] == stats["scans_dropped_stale"] == stats["scans_dropped_malformed"] == 0
    pose3d = drive["sources"][name].pose3d
    assert pose3d.shape == (4, 4) and abs(pose3d[2, 3]) < 0.1  # planar motion, projected: z stays near 0
    print(f"{name}: final {pos[-1]:.3f} m (wheel odometry {wheel_pos[-1]:.3f} m), max {pos.max():.3f} m")


def test_the_fused_source_runs_at_the_control_rate(drive):
    log = drive["log"]
    fused = [p.stamp_s for p in log["kiss_icp+wheel"]]
    lidar_only = [p.stamp_s for p in log["kiss_icp"]]
    assert len(set(fused)) == len(fused)  # a new pose every control cycle (propagated by the wheels)
    assert len(set(lidar_only)) < 0.7 * len(lidar_only)  # only on new scans


def test_a_source_started_late_reports_in_the_odometry_frame(drive):
    log = drive["log"]
    first, anchor = log["late"][0], log["late_start"]
    assert math.hypot(anchor.x, anchor.y) > 0.5
    assert (first.x, first.y) == pytest.approx((anchor.x, anchor.y), abs=0.05)  # anchored on the odometry
    truth = log["truth"][-len(log["late"]) :]
    pos, _ = _errors(log["late"], truth)
    drift = pos - pos[0]  # the anchor carries the wheels' error so far; after it, LiDAR odometry
    assert np.abs(drift).max() < 0.05


# ----- bad input ----------------------------------------------------------------------------------------


def _scan(template: LidarScan, points, seq: int, stamp_s: float) -> LidarScan:
    points = np.asarray(points, dtype=np.float32)
    n = len(points) if points.ndim == 2 else 0
    return LidarScan(points, np.zeros(n, np.uint8), np.zeros(n, np.float32), stamp_s, template.lidar_to_base, seq=seq)


def test_bad_scans_are_dropped_and_counted(drive):
    good, later = drive["scans"]
    source = KissIcpSource(robot=None, use_wheel_odometry=False)
    assert isinstance(source, PoseSource)
    odom = Pose2D(0.0, 0.0, 0.0)
    assert source.register_scan(_scan(good, good.points_xyz, 1, 0.1), odom)
    pose = source.pose

    assert not source.register_scan(_scan(good, np.zeros((0, 3)), 2, 0.2), odom)
    assert source.stats["scans_dropped_empty"] == 1 and source.pose == pose

    few = good.points_xyz[:10]  # under min_points: as good as empty
    assert not source.register_scan(_scan(good, few, 3, 0.3), odom)
    assert source.stats["scans_dropped_empty"] == 2

    all_nan = np.full((50, 3), np.nan)
    assert not source.register_scan(_scan(good, all_nan, 4, 0.4), odom)
    assert source.stats["scans_dropped_empty"] == 3 and source.stats["points_dropped_nonfinite"] == 50

    pts = later.points_xyz.copy()
    pts[::100] = np.nan
    pts[1::100, 1] = np.inf
    pts[2::100, 2] = -np.inf
    n_bad = len(pts[::100]) + len(pts[1::100]) + len(pts[2::100])
    assert source.register_scan(_scan(good, pts, 5, 0.5), odom)
    assert source.stats["points_dropped_nonfinite"] == 50 + n_bad
    assert np.isfinite(source.pose3d).all()
    pose = source.pose

    assert not source.register_scan(_scan(good, good.points_xyz, 6, 0.35), odom)  # older than the last one
    assert not source.register_scan(_scan(good, good.points_xyz, 5, 0.5), odom)  # the same one again
    assert source.stats["scans_dropped_stale"] == 2 and source.pose == pose

    assert not source.register_scan(_scan(good, good.points_xyz[:, :2], 7, 0.6), odom)  # (N, 2)
    assert not source.register_scan(_scan(good, good.points_xyz, 8, float("nan")), odom)
    assert not source.register_scan(replace(_scan(good, good.points_xyz, 9, 0.7), lidar_to_base=np.eye(3)), odom)
    assert source.stats["scans_dropped_malformed"] == 3 and source.pose == pose
    assert source.stats["scans_used"] == 2

    no_times = replace(_scan(good, good.points_xyz, 10, 0.8), point_time_s=np.full(len(good), np.nan, np.float32))
    assert source.register_scan(no_times, odom)  # points without usable times are registered as they are
    assert source.deskewed_scan(10) is None and source.stats["scans_used"] == 3


def test_the_fused_source_keeps_moving_with_the_wheels_over_dropped_scans(drive):
    good, _ = drive["scans"]
    source = make_pose_source("kiss_icp+wheel", robot=None)
    assert source.register_scan(_scan(good, good.points_xyz, 1, 0.1), Pose2D(0.0, 0.0, 0.0, 0.1))
    moved = Pose2D(0.5, 0.1, 0.2, 0.2)
    assert not source.register_scan(_scan(good, np.zeros((0, 3)), 2, 0.2), moved)
    assert (source.pose.x, source.pose.y, source.pose.yaw) == pytest.approx((0.5, 0.1, 0.2), abs=1e-3)
    assert source.pose.stamp_s == 0.2
    lidar_only = make_pose_source("kiss_icp", robot=None)
    lidar_only.register_scan(_scan(good, good.points_xyz, 1, 0.1), Pose2D(0.0, 0.0, 0.0, 0.1))
    lidar_only.register_scan(_scan(good, np.zeros((0, 3)), 2, 0.2), moved)
    assert (lidar_only.pose.x, lidar_only.pose.y) == pytest.approx((0.0, 0.0), abs=1e-3)  # keeps its last pose


def test_the_floor_stays_out_of_the_map(drive):
    good, _ = drive["scans"]
    base_z = good.points_xyz[:, 2] + good.lidar_to_base[2, 3]
    assert np.mean(base_z < 0.05) > 0.1  # the scan does see the floor
    source = make_pose_source("kiss_icp", robot=None)
    assert source.register_scan(good, Pose2D(0.0, 0.0, 0.0))
    assert source._icp.local_map.point_cloud()[:, 2].min() >= 0.1
    keep = make_pose_source("kiss_icp", robot=None, config=LocalizationConfig(kiss_icp={"min_point_height_m": None}))
    assert keep.register_scan(good, Pose2D(0.0, 0.0, 0.0))
    assert keep._icp.local_map.point_cloud()[:, 2].min() < 0.05


def test_only_key_scans_enter_the_local_map(drive):
    good, later = drive["scans"]  # 0.1 s apart, the robot standing
    sizes = {}
    for every_scan in (False, True):
        kiss = {"map_update_min_distance_m": 0.0, "map_update_min_rotation_deg": 0.0} if every_scan else {}
        source = make_pose_source("kiss_icp", None, LocalizationConfig(kiss_icp=kiss))
        source.register_scan(_scan(good, good.points_xyz, 1, 0.1), Pose2D(0.0, 0.0, 0.0))
        first = len(source._icp.local_map.point_cloud())
        assert source.register_scan(_scan(good, later.points_xyz, 2, 0.2), Pose2D(0.0, 0.0, 0.0))
        sizes[every_scan] = (first, len(source._icp.local_map.point_cloud()))
    assert sizes[False][1] == sizes[False][0]  # it has not moved: the second scan is registered, not mapped
    assert sizes[True][1] > sizes[True][0]  # KISS-ICP's behaviour: every scan is mapped


def test_a_failed_registration_is_dropped(drive):
    good, later = drive["scans"]
    source = make_pose_source("kiss_icp+wheel", robot=None)
    assert source.register_scan(_scan(good, good.points_xyz, 1, 0.1), Pose2D(0.0, 0.0, 0.0, 0.1))
    align = source._icp.registration.align_points_to_map
    source._icp.registration.align_points_to_map = lambda **kwargs: np.full((4, 4), np.nan)
    assert not source.register_scan(_scan(good, later.points_xyz, 2, 0.2), Pose2D(0.1, 0.0, 0.0, 0.2))
    assert source.stats["registrations_failed"] == 1
    assert np.isfinite(source.pose3d).all() and source.pose.x == pytest.approx(0.1, abs=1e-3)  # the wheels
    source._icp.registration.align_points_to_map = align
    assert source.register_scan(_scan(good, later.points_xyz, 3, 0.3), Pose2D(0.0, 0.0, 0.0, 0.3))
    assert np.isfinite(source.pose3d).all()


class _ReplayRobot:
    """A robot whose LiDAR driver delivers the scans given, one more each time the pose is read."""

    def __init__(self, scans):
        self.scans = list(scans)
        self.delivered = 0
        self.odometry = Pose2D(0.0, 0.0, 0.0, 2.0)

    def read_scans(self, after_seq):
        return [s for s in self.scans[: self.delivered] if s.seq > after_seq]

    def read_pose(self):
        self.delivered = min(self.delivered + 1, len(self.scans))
        return self.odometry


def test_update_registers_each_scan_once_and_drops_a_stale_one(drive):
    good, later = drive["scans"]
    # the second rotation's stamp is not newer than the first's (a driver's clock stepped back)
    scans = [_scan(good, good.points_xyz, 10, 1.0), _scan(good, later.points_xyz, 11, 0.9)]
    robot = _ReplayRobot(scans)
    source = make_pose_source("kiss_icp", robot)
    for _ in range(5):  # each rotation is handed over once: the stale one dropped once, not once a cycle
        source.update()
    assert source.stats["rotations"] == 2
    assert source.stats["scans_used"] == 1 and source.stats["scans_dropped_stale"] == 1


# ----- configuration ------------------------------------------------------------------------------------


def test_unknown_source_names_the_known_ones():
    with pytest.raises(ValueError, match="unknown pose source 'gps'") as err:
        make_pose_source("gps", robot=None)
    for name in ("kiss_icp", "kiss_icp+wheel", "sim_truth", "wheel_odometry"):
        assert name in str(err.value)
    assert {"kiss_icp", "kiss_icp+wheel", "sim_truth", "wheel_odometry"} <= set(available_pose_sources())
    with pytest.raises(ValueError, match="LocalizationConfig.source.*known: kiss_icp"):
        LocalizationConfig(source="amcl")


@pytest.mark.parametrize(
    "field, value, allowed",
    [
        ("voxel_size_m", 0.0, "> 0"),
        ("voxel_size_m", float("nan"), "finite"),
        ("voxel_size_m", "0.3", "finite number"),
        ("max_range_m", 0.3, "> min_range_m"),
        ("min_range_m", -1.0, ">= 0"),
        ("fixed_threshold_m", 0.0, "None"),
        ("max_points_per_voxel", 2.5, "integer"),
        ("min_points", 0, ">= 1"),
    ],
)
def test_bad_kiss_icp_config_names_the_field(field, value, allowed):
    with pytest.raises(ValueError, match=f"KissIcpConfig.{field} must be") as err:
        KissIcpConfig(**{field: value})
    assert allowed in str(err.value)


def test_config_from_a_mapping_and_to_kiss_icp():
    config = LocalizationConfig(source="kiss_icp", kiss_icp={"voxel_size_m": 0.2, "max_range_m": 20.0})
    assert isinstance(config.kiss_icp, KissIcpConfig) and config.kiss_icp.voxel_size_m == 0.2
    kiss = config.kiss_icp.to_kiss_config()
    assert kiss.mapping.voxel_size == 0.2 and kiss.data.max_range == 20.0 and kiss.data.deskew is True


def test_sim_truth_needs_a_simulated_robot():
    with pytest.raises(ValueError, match="sim_truth.*hermesbot_sim"):
        make_pose_source("sim_truth", _ReplayRobot([None]))


def test_a_rotation_is_de_skewed_once_for_the_registration_and_the_grids(drive):
    """The fused source de-skews each whole rotation (LiDAR frame) for its registration and keeps it; the mapper
    places that one rather than de-skewing the rotation again, and it agrees with the mapper's own de-skewing
    (the pose history's motion over the rotation)."""
    from anywherevla.navigation.mapping.deskew import deskew_scan, rotation_motion
    from anywherevla.navigation.mapping.mapper import Mapper

    robot, source = drive["robot"], drive["sources"]["kiss_icp+wheel"]
    seq = source.last_seq
    raw = next(s for s in robot.read_scans(seq - 1) if s.seq == seq)
    deskewed = source.deskewed_scan(seq)
    assert deskewed is not None and len(deskewed) == len(raw) and not np.any(deskewed.point_time_s)
    moved = np.linalg.norm(deskewed.points_xyz - raw.points_xyz, axis=1)
    assert np.nanmax(moved) > 0.01  # at 0.25 m/s the rotation's first points are 2.5 cm off
    own = deskew_scan(raw, rotation_motion(raw, source.pose_at))
    assert np.nanmedian(np.linalg.norm(own.points_xyz - deskewed.points_xyz, axis=1)) < 0.005

    class Blind:
        def detect(self, rgb, class_names):
            return []

    mapper = Mapper(robot, Blind(), source, [])
    assert mapper.step()
    placed = mapper.placed[-1].scan
    assert placed is source.deskewed_scan(placed.seq) and mapper.stats["scans_deskewed"] == 1
