"""A test teleoperator: sweeps the arm joints sinusoidally (stands in for a leader arm in recording tests)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from lerobot.teleoperators import Teleoperator, TeleoperatorConfig

MOTORS = ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll", "gripper")


@TeleoperatorConfig.register_subclass("test_sweep")
@dataclass
class SweepConfig(TeleoperatorConfig):
    amplitude_deg: float = 20.0
    period_s: float = 1.0
    fps: int = 15


class Sweep(Teleoperator):
    config_class = SweepConfig
    name = "test_sweep"

    def __init__(self, config: SweepConfig):
        super().__init__(config)
        self.config = config
        self._tick = 0
        self._connected = False

    @cached_property
    def action_features(self) -> dict:
        return {f"{m}.pos": float for m in MOTORS}

    @cached_property
    def feedback_features(self) -> dict:
        return {}

    @property
    def is_connected(self) -> bool:
        return self._connected

    def connect(self, calibrate: bool = True) -> None:
        self._connected = True

    @property
    def is_calibrated(self) -> bool:
        return True

    def calibrate(self) -> None:
        pass

    def configure(self) -> None:
        pass

    def get_action(self) -> dict[str, float]:
        t = self._tick / self.config.fps
        self._tick += 1
        s = math.sin(2 * math.pi * t / self.config.period_s)
        action = {f"{m}.pos": self.config.amplitude_deg * s for m in MOTORS}
        action["gripper.pos"] = 50.0 + 40.0 * s
        return action

    def send_feedback(self, feedback: dict) -> None:
        pass

    def disconnect(self) -> None:
        self._connected = False
