"""Base driver for two Feetech servos in wheel (velocity) mode, through LeRobot's ``FeetechMotorsBus``.

Velocities are in encoder steps per second (``steps_per_rev`` a revolution); the position register
wraps every revolution, so the driver unwraps it into a wheel angle.
"""

from __future__ import annotations

import math

import numpy as np
import serial
from lerobot.motors import Motor, MotorNormMode
from lerobot.motors.feetech import FeetechMotorsBus, OperatingMode

from anywherevla.robots.hermesbot.base import BaseDriver, BaseLinkError, WheelState
from anywherevla.robots.hermesbot.config_hermesbot import FeetechBaseConfig
from anywherevla.robots.hermesbot.feetech_timeout import set_reply_timeout

WHEELS = ("left_wheel", "right_wheel")
# The SDK raises IndexError on a truncated reply.
_BUS_ERRORS = (ConnectionError, RuntimeError, OSError, IndexError, serial.SerialException)


class FeetechBase(BaseDriver):
    config: FeetechBaseConfig

    def __init__(self, config: FeetechBaseConfig, clock=None):
        super().__init__(config, clock)
        self.bus: FeetechMotorsBus | None = None
        self._signs = np.array([-1.0 if config.left_reversed else 1.0, -1.0 if config.right_reversed else 1.0])
        self._steps_per_rad = config.steps_per_rev / (2 * math.pi)
        self._last_steps: np.ndarray | None = None
        self._angle_rad = np.zeros(2)

    def _make_bus(self) -> FeetechMotorsBus:
        c = self.config
        motors = {
            "left_wheel": Motor(c.left_id, c.motor_model, MotorNormMode.RANGE_M100_100),
            "right_wheel": Motor(c.right_id, c.motor_model, MotorNormMode.RANGE_M100_100),
        }
        bus = FeetechMotorsBus(port=c.port, motors=motors)
        set_reply_timeout(bus, c.reply_timeout_ms)
        return bus

    def _open(self) -> None:
        try:
            self.bus = self._make_bus()
            self.bus.connect()
            self.bus.disable_torque()
            for wheel in WHEELS:
                self.bus.write("Operating_Mode", wheel, OperatingMode.VELOCITY.value)
            self.bus.sync_write("Goal_Velocity", dict.fromkeys(WHEELS, 0))
            self.bus.enable_torque()
        except _BUS_ERRORS as e:
            self._close()
            raise BaseLinkError(f"wheel servos on {self.config.port} do not answer: {e}") from e
        self._last_steps = None

    def _close(self) -> None:
        bus, self.bus = self.bus, None
        if bus is not None and bus.is_connected:
            try:
                bus.disconnect(disable_torque=False)
            except _BUS_ERRORS:
                pass

    def _write_wheels(self, wheel_radps: np.ndarray) -> None:
        if self.bus is None:
            raise BaseLinkError(f"wheel servo bus {self.config.port} is closed")
        steps = np.clip(np.rint(wheel_radps * self._signs * self._steps_per_rad), -32767, 32767).astype(int)
        try:
            self.bus.sync_write(
                "Goal_Velocity", dict(zip(WHEELS, map(int, steps), strict=True)), num_retry=self.config.num_retries
            )
        except _BUS_ERRORS as e:
            raise BaseLinkError(f"writing the wheel speeds on {self.config.port} failed: {e}") from e

    def _read_wheels(self) -> WheelState:
        if self.bus is None:
            raise BaseLinkError(f"wheel servo bus {self.config.port} is closed")
        try:
            n = self.config.num_retries
            position = self.bus.sync_read("Present_Position", list(WHEELS), normalize=False, num_retry=n)
            velocity = self.bus.sync_read("Present_Velocity", list(WHEELS), normalize=False, num_retry=n)
        except _BUS_ERRORS as e:
            raise BaseLinkError(f"reading the wheel encoders on {self.config.port} failed: {e}") from e
        steps = np.array([position[w] for w in WHEELS], dtype=float)
        if self._last_steps is not None:
            half = self.config.steps_per_rev / 2
            delta = (steps - self._last_steps + half) % self.config.steps_per_rev - half
            self._angle_rad += delta / self._steps_per_rad * self._signs
        self._last_steps = steps
        speed = np.array([velocity[w] for w in WHEELS], dtype=float) / self._steps_per_rad * self._signs
        return WheelState(self._angle_rad.copy(), speed)
