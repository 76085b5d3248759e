"""The `hermesbot_teleop` teleoperator: LeRobot's SO-101 leader against an emulated Feetech bus, the base
keys fed as key events into its queue (where LeRobot's keyboard listener puts them)."""

import pytest
from lerobot.teleoperators import make_teleoperator_from_config

import anywherevla.lerobot_types  # noqa: F401  (registers the types)
from anywherevla.robots.hermesbot import HermesBotTeleop, HermesBotTeleopConfig
from anywherevla.robots.hermesbot.config_hermesbot_teleop import BaseKeysConfig
from anywherevla.robots.hermesbot_description import MOTORS
from anywherevla.sim.twin.so101_arm import SO101_IDS, calibrated_arm, degrees_to_steps


@pytest.fixture
def teleop(tmp_path):
    leader = calibrated_arm(tmp_path / "teleop" / "leader.json")
    config = HermesBotTeleopConfig(port=leader.port, id="leader", calibration_dir=tmp_path / "teleop")
    device = make_teleoperator_from_config(config)
    device.connect()  # the leader's servos hold the file's calibration: nothing to ask
    yield device, leader
    device.disconnect()
    leader.close()


def press(device, *keys):
    for key in keys:
        device.keys.event_queue.put((key, True))


def release(device, *keys):
    for key in keys:
        device.keys.event_queue.put((key, False))


def test_one_action_dict_of_leader_joints_and_base_keys(teleop, caplog):
    device, leader = teleop
    assert isinstance(device, HermesBotTeleop)
    assert list(device.action_features) == [f"{m}.pos" for m in MOTORS] + ["x.vel", "theta.vel"]
    # Without pynput the keyboard listener is not there; the teleoperator works regardless.
    assert device.keys.listener is None

    # The leader's joints, in degrees (the gripper in %), as the person moves them.
    leader.query("set_position", SO101_IDS["elbow_flex"], round(degrees_to_steps("elbow_flex", 30.0)))
    leader.query("set_position", SO101_IDS["gripper"], round(degrees_to_steps("gripper", 75.0)))
    action = device.get_action()
    assert set(action) == set(device.action_features)
    assert action["elbow_flex.pos"] == pytest.approx(30.0, abs=0.2)
    assert action["gripper.pos"] == pytest.approx(75.0, abs=0.2)
    assert action["x.vel"] == 0.0 and action["theta.vel"] == 0.0

    # Held keys drive the base at the current speed level (the middle one), released keys stop it.
    press(device, "w", "a")
    action = device.get_action()
    assert (action["x.vel"], action["theta.vel"]) == (0.2, 35.0)
    release(device, "a")
    press(device, "d")
    assert device.get_action()["theta.vel"] == -35.0
    release(device, "w", "d")
    press(device, "s")
    assert device.get_action()["x.vel"] == -0.2

    # One press changes the speed level once, however long it is held; the levels stop at the ends.
    press(device, "e")
    assert device.get_action()["x.vel"] == -0.3
    press(device, "e")  # still held (auto-repeat): no change
    assert device.get_action()["x.vel"] == -0.3
    release(device, "e")
    for _ in range(4):
        press(device, "c")
        release(device, "c")
    assert device.get_action()["x.vel"] == -0.1
    release(device, "s")
    assert device.get_action()["x.vel"] == 0.0


def test_arm_only_and_bad_keys(tmp_path):
    leader = calibrated_arm(tmp_path / "teleop" / "leader.json")
    device = HermesBotTeleop(
        HermesBotTeleopConfig(port=leader.port, id="leader", calibration_dir=tmp_path / "teleop", use_base=False)
    )
    device.connect()
    try:
        press(device, "w")
        action = device.get_action()
        assert set(action) == {f"{m}.pos" for m in MOTORS}
    finally:
        device.disconnect()
        leader.close()
    with pytest.raises(ValueError, match="recording loop"):
        BaseKeysConfig(forward="n")
    with pytest.raises(ValueError, match="same speed levels"):
        HermesBotTeleopConfig(linear_speeds_mps=(0.1, 0.2), angular_speeds_degps=(20.0,))
