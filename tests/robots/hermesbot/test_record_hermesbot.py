"""Stock `lerobot-record` and record.py record a data set from the real robot type `hermesbot` with
`hermesbot_teleop`, offline: the follower and the leader arm on emulated Feetech buses, the base on
pymodbus' RTU server, test-pattern cameras."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from lerobot.datasets import LeRobotDataset

from anywherevla.robots.hermesbot_description import MOTORS
from anywherevla.sim.twin.motor_controllers import ModbusControllers
from anywherevla.sim.twin.serial_cable import SerialCable
from anywherevla.sim.twin.so101_arm import SO101_IDS, calibrated_arm, degrees_to_steps

REPO = Path(__file__).resolve().parents[3]
TASK = "Pick up the bottle and place it in the blue box"
LEADER_POSE_DEG = {"shoulder_pan": -20.0, "elbow_flex": 30.0, "gripper": 60.0}
CAMERAS = (
    "{"
    + ", ".join(f"{n}: {{type: pattern, width: 160, height: 120, fps: 15}}" for n in ("wrist", "base", "third_person"))
    + "}"
)


@pytest.fixture(scope="module")
def hardware(tmp_path_factory):
    """The robot's and the leader's buses, as the recording process will open them."""
    tmp = tmp_path_factory.mktemp("hermesbot")
    follower = calibrated_arm(tmp / "robot" / "follower.json")
    leader = calibrated_arm(tmp / "teleop" / "leader.json")
    for motor, value in LEADER_POSE_DEG.items():
        leader.query("set_position", SO101_IDS[motor], round(degrees_to_steps(motor, value)))
    cable = SerialCable()
    base = ModbusControllers(cable.device_end)
    args = [
        "--robot.type=hermesbot",
        "--robot.id=follower",
        f"--robot.calibration_dir={tmp / 'robot'}",
        f"--robot.port={follower.port}",
        "--robot.base.type=modbus",
        f"--robot.base.port={cable.robot_end}",
        "--robot.lidar.host=127.0.0.1",
        "--robot.lidar.port=0",
        "--robot.nav_camera=null",
        f"--robot.cameras={CAMERAS}",
        "--teleop.type=hermesbot_teleop",
        "--teleop.id=leader",
        f"--teleop.calibration_dir={tmp / 'teleop'}",
        f"--teleop.port={leader.port}",
        # The emulated servos share two busy cores with the recording: give replies more than LeRobot's 50 ms.
        "--robot.arm_reply_timeout_ms=250",
        "--teleop.reply_timeout_ms=250",
        f"--dataset.single_task={TASK}",
        "--dataset.num_episodes=1",
        "--dataset.episode_time_s=1.5",
        "--dataset.reset_time_s=0",
        "--dataset.push_to_hub=false",
        "--play_sounds=false",
    ]
    yield tmp, args, follower, base
    base.close()
    cable.close()
    leader.close()
    follower.close()


def check_dataset(repo_id: str, root: Path, follower) -> None:
    dataset = LeRobotDataset(repo_id, root=root)
    assert dataset.num_episodes == 1
    assert dataset.fps == 15
    assert dataset.meta.robot_type == "hermesbot"
    names = [f"{m}.pos" for m in MOTORS] + ["x.vel", "theta.vel"]
    assert dataset.features["observation.state"]["names"] == names
    assert dataset.features["action"]["names"] == names
    for camera in ("wrist", "base", "third_person"):
        assert dataset.features[f"observation.images.{camera}"]["shape"] == (120, 160, 3)
    assert 15 <= dataset.num_frames <= 23  # 1.5 s at 15 fps
    actions = np.stack([dataset[i]["action"].numpy() for i in range(dataset.num_frames)])
    states = np.stack([dataset[i]["observation.state"].numpy() for i in range(dataset.num_frames)])
    # The leader's pose is the action of every frame; the follower got there; the base stayed at rest.
    for motor, value in LEADER_POSE_DEG.items():
        assert np.allclose(actions[:, names.index(f"{motor}.pos")], value, atol=0.3), motor
        assert abs(states[-1, names.index(f"{motor}.pos")] - value) < 0.5, motor
    assert np.all(actions[:, -2:] == 0.0) and np.all(np.abs(states[:, -2:]) < 1e-6)
    assert dataset[0]["task"] == TASK
    assert tuple(dataset[0]["observation.images.wrist"].shape) == (3, 120, 160)
    goal = follower.query("word", SO101_IDS["elbow_flex"], 42)
    assert goal == pytest.approx(degrees_to_steps("elbow_flex", LEADER_POSE_DEG["elbow_flex"]), abs=2)


def run(command: list[str]) -> None:
    out = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=180)
    assert out.returncode == 0, out.stderr[-4000:]


def test_stock_lerobot_record(hardware):
    tmp, args, follower, _ = hardware
    root = tmp / "stock"
    lerobot_record = str(Path(sys.executable).parent / "lerobot-record")
    plugins = ["--robot.discover_packages_path=anywherevla", "--teleop.discover_packages_path=anywherevla"]
    dataset = ["--dataset.repo_id=local/hermesbot_stock", f"--dataset.root={root}", "--dataset.fps=15"]
    run([lerobot_record, *plugins, *args, *dataset])
    check_dataset("local/hermesbot_stock", root, follower)


def test_record_py(hardware):
    tmp, args, follower, _ = hardware
    root = tmp / "wrapper"
    run([sys.executable, "record.py", *args, "--dataset.repo_id=local/hermesbot_wrapper", f"--dataset.root={root}"])
    check_dataset("local/hermesbot_wrapper", root, follower)
