"""The Feetech wheel-mode base driver, through LeRobot's FeetechMotorsBus, against an emulated bus of
STS3215 servos speaking the SCServo packet protocol over a serial cable of two pseudo-terminals."""

import math
import time

import numpy as np
import pytest

from anywherevla.robots.hermesbot.base import BaseLinkError
from anywherevla.robots.hermesbot.config_hermesbot import FeetechBaseConfig
from anywherevla.robots.hermesbot.feetech_base import FeetechBase
from anywherevla.sim.twin.serial_cable import SerialCable
from anywherevla.sim.twin.servo_bus import MODE, TORQUE, FeetechBus
from tests.robots.hermesbot import base_checks

LEFT, RIGHT = 7, 8


@pytest.fixture
def rig():
    cable = SerialCable()
    peer = FeetechBus([LEFT, RIGHT], device_path=cable.device_end)
    driver = FeetechBase(FeetechBaseConfig(port=cable.robot_end))
    driver.connect()
    yield driver, peer, cable
    driver.disconnect()
    peer.close()
    cable.close()


def wheel_speeds(peer):
    def read():
        steps = np.array([peer.velocity(LEFT), peer.velocity(RIGHT)])
        return steps * 2 * math.pi / 4096 * np.array([-1.0, 1.0])  # the left servo is mounted mirrored

    return read


def test_connect_sets_velocity_mode_and_torque(rig):
    _, peer, _ = rig
    for servo in (LEFT, RIGHT):
        assert peer.query("byte", servo, MODE) == 1
        assert peer.query("byte", servo, TORQUE) == 1


def test_drives_and_integrates_odometry(rig):
    driver, peer, _ = rig
    base_checks.check_drives_and_integrates_odometry(driver, wheel_speeds(peer))


def check_odometry_follows_the_horns(driver, peer, while_driving=None):
    """0.3 m/s is 3.5 rad/s: the 4096-step position register wraps more than once in 2.5 s. The
    odometry must follow the horns' true rotation (the peer's unwrapped angle), wraps and all.
    Both are compared at rest: a pose read while driving is up to a control period old."""

    def settle():
        driver.stop()
        base_checks.wait_until(lambda: peer.velocity(RIGHT) == 0.0, 0.5)
        time.sleep(0.2)

    base_checks.drive(driver, 0.3, 0.0, 0.4)
    settle()
    x0, horn0 = driver.pose.x, peer.query("position", RIGHT)
    if while_driving is not None:
        while_driving(True)
    base_checks.drive(driver, 0.3, 0.0, 2.5)
    if while_driving is not None:
        while_driving(False)
    settle()
    turned_rad = (peer.query("position", RIGHT) - horn0) * 2 * math.pi / 4096
    assert turned_rad > 2 * math.pi, "the register did not wrap: the test proves nothing"
    assert abs((driver.pose.x - x0) - turned_rad * driver.config.wheel_radius_m) < 0.01


def test_odometry_survives_the_encoder_wrapping(rig):
    driver, peer, _ = rig
    check_odometry_follows_the_horns(driver, peer)


def test_odometry_survives_replies_that_come_after_the_time_out(rig):
    # Every encoder reply is heard by the request after its own. Were position and velocity read
    # apart, positions would be read as velocities and velocities as positions for the whole drive.
    driver, peer, _ = rig
    check_odometry_follows_the_horns(driver, peer, lambda on: peer.query("late_sync_reads", on))
    assert driver.link_ok


def test_a_wheel_servo_model_that_is_not_a_feetech_one_is_refused_at_load():
    with pytest.raises(ValueError, match="not a Feetech model"):
        FeetechBaseConfig(motor_model="xl430-w250")


def test_watchdog_stops_the_wheels(rig):
    driver, peer, _ = rig
    base_checks.check_watchdog(driver, wheel_speeds(peer))


def test_speed_and_acceleration_limits(rig):
    driver, peer, _ = rig
    base_checks.check_speed_and_acceleration_limits(driver, wheel_speeds(peer))


def test_link_loss_is_reported_and_recovered(rig):
    driver, peer, cable = rig
    base_checks.check_link_loss_and_recovery(driver, cable, wheel_speeds(peer))


def test_disconnect_stops_the_wheels(rig):
    driver, peer, _ = rig
    base_checks.check_disconnect_stops(driver, wheel_speeds(peer))


def test_missing_servo_is_a_clear_error():
    peer = FeetechBus([LEFT])
    with pytest.raises(BaseLinkError, match="Missing motor IDs"):
        FeetechBase(FeetechBaseConfig(port=peer.port)).connect()
    peer.close()
