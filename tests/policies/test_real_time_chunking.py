"""The manipulate phase on the wall clock: a tiny SmolVLA through LeRobot's real-time chunking computes its next
chunk in the background while the arm is commanded at 15 Hz, with no gap over 100 ms between arm commands."""

from __future__ import annotations

import time

import numpy as np
import pytest

from anywherevla.policies.real_time_chunking import RealTimeChunkingConfig, RealTimeChunkingRunner
from anywherevla.policies.runner import CONTROL_FPS, SO101_JOINT_KEYS, LeRobotPolicyRunner, run_policy
from anywherevla.robots.interface import WallClock
from tests.policies.conftest import arm_only_sim_config

TASK = "Pick up the bottle and place it in the blue box"
# The bound on the gap between two arm commands (seconds).
MAX_ARM_GAP_S = 0.100


class _WallClockArm:
    """The arm and its three cameras as the simulated HermesBot describes them, on the wall clock."""

    def __init__(self):
        from anywherevla.sim.hermesbot_sim import HermesBotSim

        described = HermesBotSim(arm_only_sim_config())
        self.observation_features = dict(described.observation_features)
        self.action_features = dict(described.action_features)
        self.name = "hermesbot_sim"
        self.clock = WallClock()
        self.sent: list[tuple[float, dict]] = []
        self.joints = {key: 0.0 for key in SO101_JOINT_KEYS}

    def get_observation(self):
        images = {k: np.zeros(v, np.uint8) for k, v in self.observation_features.items() if isinstance(v, tuple)}
        return {**self.joints, **images}

    def send_action(self, action):
        self.sent.append((time.monotonic(), dict(action)))
        return action


def test_the_next_chunk_is_computed_while_the_arm_is_commanded_at_15_hz(tiny_smolvla_checkpoint, one_torch_thread):
    robot = _WallClockArm()
    runner = LeRobotPolicyRunner.for_robot(tiny_smolvla_checkpoint, robot, device="cpu")
    realtime = RealTimeChunkingRunner(
        runner, CONTROL_FPS, RealTimeChunkingConfig(execution_horizon_steps=2, queue_threshold_steps=2)
    )
    chunks = []
    predict = runner.policy.predict_action_chunk
    runner.policy.predict_action_chunk = lambda *a, **k: chunks.append(time.monotonic()) or predict(*a, **k)
    try:
        run = run_policy(robot, realtime, TASK, duration_s=3.0)
    finally:
        realtime.close()
    times = np.array([t for t, _ in robot.sent])
    assert run.steps >= 0.8 * 3.0 * CONTROL_FPS
    assert np.diff(times).max() <= MAX_ARM_GAP_S, np.diff(times).max()
    # the network ran in the background, more than once, while the arm was commanded at its rate (a chunk
    # whose inference outlasts it, the tiny policy's 4 steps on a loaded CPU, is dropped by RTC: the arm holds)
    started = np.array(chunks)
    assert np.count_nonzero((started > times[0]) & (started < times[-1])) >= 2, (started, times[[0, -1]])
    for _, action in robot.sent:
        assert list(action) == list(SO101_JOINT_KEYS)
        assert np.all(np.isfinite([action[k] for k in SO101_JOINT_KEYS]))


def test_a_policy_without_real_time_chunking_is_refused(tiny_smolvla_checkpoint):
    runner = LeRobotPolicyRunner.for_robot(tiny_smolvla_checkpoint, _WallClockArm(), device="cpu")
    runner.policy.supports_rtc = lambda: False
    with pytest.raises(ValueError, match="does not support real-time chunking"):
        RealTimeChunkingRunner(runner, CONTROL_FPS)


@pytest.mark.parametrize(
    ("settings", "named"),
    [
        ({"execution_horizon_steps": 10}, "execution_horizon_steps is 10, longer than the policy's chunk of 4"),
        ({"execution_horizon_steps": 2, "queue_threshold_steps": 30}, "queue_threshold_steps is 30"),
    ],
)
def test_settings_the_policys_chunk_cannot_honour_are_refused(tiny_smolvla_checkpoint, settings, named):
    """The tiny policy's chunk is 4 actions: an execution horizon of 10 would fail in the engine's thread at
    every chunk, and the arm would hold for the whole phase."""
    runner = LeRobotPolicyRunner.for_robot(tiny_smolvla_checkpoint, _WallClockArm(), device="cpu")
    with pytest.raises(ValueError, match=named):
        RealTimeChunkingRunner(runner, CONTROL_FPS, RealTimeChunkingConfig(**settings))


def test_the_warm_up_runs_the_network_once_and_leaves_nothing_queued(tiny_smolvla_checkpoint):
    """On the robot the runner computes one chunk at load (PyTorch's first calls are slow); the arm's first step
    afterwards still gets a chunk of its own, computed from its own observation."""
    robot = _WallClockArm()
    runner = LeRobotPolicyRunner.for_robot(tiny_smolvla_checkpoint, robot, device="cpu")
    chunks = []
    predict = runner.policy._get_action_chunk
    runner.policy._get_action_chunk = lambda *a, **k: chunks.append(1) or predict(*a, **k)
    runner.warm_up()
    assert len(chunks) == 1
    runner.step(robot.get_observation(), TASK)
    assert len(chunks) == 2
