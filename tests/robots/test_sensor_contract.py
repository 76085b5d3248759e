"""The sensor read contract, checked the same way on both robots: ``hermesbot`` (the real drivers, on the twin
of a small room, wall clock) and ``hermesbot_sim`` (lockstep, simulated clock).

- stamps increase, one rotation after the other, and are capture times (never later than the read);
- a read returns the newest sample without waiting for a fresh one;
- staleness is visible: when the LiDAR stops, the newest rotation grows old and a wait times out;
- the LiDAR odometry registers every rotation exactly once, a slow cycle included.

Timing bounds on the twin are generous: the machine running the tests may be loaded, and the twin then runs
its world slower than the wall clock (it says so, and the robot's rotations come further apart).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest
import yaml

from anywherevla.navigation.localization import make_pose_source
from anywherevla.robots.interface import CameraFrame, LidarScan, observe

ROOM = {
    "name": "contract_room",
    "rooms": [{"name": "room", "min": [0, 0], "max": [6, 4]}],
    "furniture": [{"name": "table", "type": "table", "center": [3.6, 2.0], "size_m": [0.6, 0.8, 0.75]}],
    "objects": [{"class": "bottle", "on": "table", "offset_m": [0.0, 0.0]}],
    "robot": {"start": {"xy": [1.5, 2.0], "yaw_deg": 0}},
}
# The LiDAR turns at 10 Hz; on the twin the rotations come up to this far apart on the robot's clock when
# the machine is loaded (the twin slows its world down, to 0.05 x at most; a gap of 0.5 s is far beyond
# anything seen and still tells a swept rotation stream from a stalled one).
MAX_ROTATION_GAP_S = 0.5


@dataclass
class RobotUnderTest:
    robot: object
    silence_lidar: Callable[[], float]  # silences the LiDAR; returns for how long (seconds)
    wait: Callable[[float], None]  # lets the world run this long (seconds, on the robot's clock)
    simulated: bool


@pytest.fixture(scope="module", params=["hermesbot_sim", "hermesbot"])
def under_test(request, tmp_path_factory):
    if request.param == "hermesbot_sim":
        from anywherevla.sim.hermesbot_sim import HermesBotSim, HermesBotSimConfig

        world = tmp_path_factory.mktemp("world") / "room.yaml"
        world.write_text(yaml.safe_dump(ROOM))
        robot = HermesBotSim(
            HermesBotSimConfig(world=str(world), camera_names=["wrist", "base"], camera_width=64, camera_height=48)
        )
        robot.connect()

        def silence() -> float:
            robot.simulation.silence_lidar(2.0)
            return 2.0

        yield RobotUnderTest(robot, silence, robot.clock.sleep, simulated=True)
        robot.disconnect()
        return
    from anywherevla.robots.hermesbot import HermesBot, HermesBotConfig
    from anywherevla.sim.twin.faults import Fault, FaultDurations
    from anywherevla.sim.twin.process import TwinProcess
    from anywherevla.sim.world import parse_world

    process = TwinProcess(parse_world(ROOM), tmp_path_factory.mktemp("twin"))
    robot = HermesBot(HermesBotConfig.from_yaml(process.config_path))
    robot.connect()
    robot.wait_for_scan(0, timeout_s=10.0)

    def silence() -> float:
        process.inject(Fault("lidar_silent"))
        return FaultDurations().lidar_silent_s

    yield RobotUnderTest(robot, silence, time.sleep, simulated=False)
    robot.disconnect()
    process.stop()


def _rotations(robot, count: int) -> list[LidarScan]:
    """The next ``count`` rotations, each waited for after the one before."""
    scans = [robot.wait_for_scan(robot.read_scan().seq, timeout_s=2.0)]
    while len(scans) < count:
        scans.append(robot.wait_for_scan(scans[-1].seq, timeout_s=2.0))
    return scans


def test_stamps_increase_and_are_capture_times(under_test):
    robot = under_test.robot
    scans = _rotations(robot, 5)
    assert scans[-1].stamp_s <= robot.clock.now()  # captured before it was read
    held = robot.read_scans(scans[0].seq - 1)
    assert [s.seq for s in held[: len(scans)]] == [s.seq for s in scans] == list(range(scans[0].seq, scans[0].seq + 5))
    gaps = np.diff([s.stamp_s for s in held])
    assert np.all(gaps > 0) and np.all(gaps < MAX_ROTATION_GAP_S), gaps
    for scan in scans:
        # a swept rotation: every point has its own time, up to one turn before the scan's stamp
        assert scan.point_time_s is not None and len(scan.point_time_s) == len(scan)
        assert scan.point_time_s.max() == pytest.approx(0.0, abs=1e-6) and scan.point_time_s.min() < -0.05
        assert scan.point_time_s.min() > -MAX_ROTATION_GAP_S
    frame = robot.read_nav_camera()
    assert isinstance(frame, CameraFrame) and frame.stamp_s <= robot.clock.now()
    assert frame.rgb.shape[:2] == frame.depth_m.shape  # colour and depth of one capture
    under_test.wait(0.2)
    later = robot.read_nav_camera()
    assert later.seq > frame.seq and later.stamp_s > frame.stamp_s


def test_a_read_returns_the_newest_sample_without_waiting(under_test):
    robot = under_test.robot
    newest = robot.wait_for_scan(robot.read_scan().seq, timeout_s=2.0)
    clock_before, wall_before = robot.clock.now(), time.monotonic()
    reads = [robot.read_scan() for _ in range(20)]
    if under_test.simulated:
        assert robot.clock.now() == clock_before  # no simulated time passed: nothing was waited for
    else:
        # twenty blocking reads would take two seconds (a rotation each); twenty reads of the newest, well under
        assert time.monotonic() - wall_before < 1.0
    held = robot.read_scans(newest.seq - 1)
    assert reads[0].seq >= newest.seq and reads[-1].seq == max(r.seq for r in reads)
    assert held[-1].seq >= reads[-1].seq  # a read is the newest rotation held, not an older one


def test_a_stopped_lidar_shows_as_a_growing_age_and_a_wait_times_out(under_test):
    robot = under_test.robot
    last = robot.wait_for_scan(robot.read_scan().seq, timeout_s=2.0)
    silent_s = under_test.silence_lidar()
    with pytest.raises(TimeoutError):
        seq = last.seq
        for _ in range(4):  # at most one rotation was on its way
            seq = robot.wait_for_scan(seq, timeout_s=0.3).seq
    stale = robot.read_scan()  # a read still answers at once, with what it has
    age_s = robot.clock.now() - stale.stamp_s
    assert age_s > 0.3
    under_test.wait(0.3)
    assert robot.read_scan().seq == stale.seq and robot.clock.now() - stale.stamp_s > age_s
    back = robot.wait_for_scan(stale.seq, timeout_s=silent_s + 5.0)  # then the sensor comes back
    assert back.seq > stale.seq and robot.clock.now() - back.stamp_s < MAX_ROTATION_GAP_S


def test_the_lidar_odometry_registers_every_rotation_once(under_test):
    robot = under_test.robot
    source = make_pose_source("kiss_icp+wheel", robot)
    for _ in range(50):  # it starts from the robot's newest rotation, once the wheels' odometry reached it
        source.update()
        if source.last_seq is not None:
            break
        under_test.wait(0.05)
    start_seq = source.last_seq
    for k in range(20):
        robot.send_base_velocity(0.0, 0.5)
        under_test.wait(0.35 if k == 10 else 0.1)  # one slow cycle: three rotations come in meanwhile
        source.update()
    robot.stop_base()
    stats = source.stats
    assert source.last_seq - start_seq >= 20
    assert stats["rotations"] == source.last_seq - start_seq + 1 and stats["rotations_missed"] == 0
    assert stats["rotations"] == stats["scans_used"] == stats["scans_deskewed"]
    assert stats["scans_dropped_stale"] == stats["scans_dropped_malformed"] == stats["registrations_failed"] == 0


def test_only_the_cameras_asked_for_are_read(under_test):
    """A phase reads only the cameras its policy looks at: the scripted grasp none, so the VLA cameras are not
    asked for frames while it drives the arm."""
    robot = under_test.robot
    cameras = list(robot.cameras)
    assert len(cameras) >= 2
    bare = observe(robot, [])
    assert "gripper.pos" in bare and not set(cameras) & set(bare)
    one = observe(robot, cameras[:1])
    assert one[cameras[0]].ndim == 3 and not set(cameras[1:]) & set(one)
    assert set(cameras) <= set(robot.get_observation())  # LeRobot's observation: every camera
    with pytest.raises(ValueError, match="this robot's cameras are"):
        robot.get_observation(cameras=["no_such_camera"])
