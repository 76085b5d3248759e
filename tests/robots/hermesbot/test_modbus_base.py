"""The Modbus RTU base driver against pymodbus' own RTU server emulating the authors' controllers,
over a serial cable of two pseudo-terminals."""

import math
import time

import numpy as np
import pytest

from anywherevla.robots.hermesbot.base import BaseLinkError
from anywherevla.robots.hermesbot.config_hermesbot import ModbusBaseConfig
from anywherevla.robots.hermesbot.modbus_base import ModbusBase
from anywherevla.sim.twin.motor_controllers import GEAR_RATIO, SPEED_MODE, ModbusControllers
from anywherevla.sim.twin.serial_cable import SerialCable
from tests.robots.hermesbot import base_checks

TICKS_PER_REV = 3840.0


@pytest.fixture
def rig():
    cable = SerialCable()
    peer = ModbusControllers(cable.device_end)
    driver = ModbusBase(ModbusBaseConfig(port=cable.robot_end))
    driver.connect()
    yield driver, peer, cable
    driver.disconnect()
    peer.close()
    cable.close()


def wheel_speeds(peer):
    """The controllers' own speed, as wheel rad/s forward positive (left is mounted reversed)."""

    def read():
        counts = []
        for device_id in (2, 1):  # left, right
            c = peer.controllers[device_id]
            with c.lock:
                c.advance(time.monotonic())
                counts.append(c.speed)
        radps = np.array(counts) * 2 * math.pi * GEAR_RATIO / TICKS_PER_REV
        return radps * np.array([-1.0, 1.0])

    return read


def test_connect_puts_the_controllers_in_speed_mode_with_their_timeout(rig):
    driver, peer, _ = rig
    for c in peer.controllers.values():
        assert c.mode == SPEED_MODE
        assert c.error == 0
        assert c.timeout_units == round(0.5 / 0.04)
    assert driver.link_ok


def test_drives_and_integrates_odometry(rig):
    driver, peer, _ = rig
    base_checks.check_drives_and_integrates_odometry(driver, wheel_speeds(peer))


def test_turning_in_place_drives_the_wheels_apart(rig):
    driver, peer, _ = rig
    base_checks.drive(driver, 0.0, 0.5, 1.2)
    left, right = wheel_speeds(peer)()
    expected = 0.5 * driver.config.track_m / 2 / driver.config.wheel_radius_m
    assert np.allclose([left, right], [-expected, expected], rtol=0.05)
    assert driver.pose.yaw > 0.3


def test_watchdog_stops_the_wheels(rig):
    driver, peer, _ = rig
    base_checks.check_watchdog(driver, wheel_speeds(peer))


def test_speed_and_acceleration_limits(rig):
    driver, peer, _ = rig
    base_checks.check_speed_and_acceleration_limits(driver, wheel_speeds(peer))
    # Every setpoint the right controller received respects the speed limit.
    top = driver.config.max_linear_speed_mps / driver.config.wheel_radius_m
    top_counts = top * TICKS_PER_REV / (2 * math.pi * GEAR_RATIO)
    logged = np.array([value for _, value in peer.controllers[1].setpoint_log])
    assert np.max(np.abs(logged)) <= math.ceil(top_counts)


def test_link_loss_is_reported_and_recovered(rig):
    driver, peer, cable = rig
    base_checks.check_link_loss_and_recovery(driver, cable, wheel_speeds(peer))
    # While unplugged the controllers stopped on their own timeout and latched it; the driver cleared it.
    assert all(c.error == 0 for c in peer.controllers.values())


def test_disconnect_stops_the_wheels(rig):
    driver, peer, _ = rig
    base_checks.check_disconnect_stops(driver, wheel_speeds(peer))


def test_no_controller_on_the_line_is_a_clear_error():
    cable = SerialCable()
    driver = ModbusBase(ModbusBaseConfig(port=cable.robot_end, response_timeout_s=0.05, request_retries=0))
    with pytest.raises(BaseLinkError, match="controller 2"):
        driver.connect()
    cable.close()
    with pytest.raises(BaseLinkError, match="cannot open"):
        ModbusBase(ModbusBaseConfig(port="/dev/does-not-exist")).connect()
