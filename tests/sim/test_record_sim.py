"""record.py: LeRobot's help, the paper's defaults, and simulated demonstrations recorded with the
privileged expert, which ends each episode itself."""

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest
from lerobot.datasets import LeRobotDataset

REPO = Path(__file__).resolve().parents[2]
TASK = "Pick up the bottle and place it in the blue box"


def load_record_module():
    spec = importlib.util.spec_from_file_location("record_wrapper", REPO / "record.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_paper_defaults_fill_only_what_is_unset(tmp_path):
    record = load_record_module()
    sim = ["--robot.type=hermesbot_sim", "--teleop.type=hermesbot_expert"]
    assert record.with_paper_defaults(sim) == [
        *sim,
        "--dataset.fps=15",
        "--robot.use_base=false",
        "--robot.scene=pickplace",
        "--dataset.episode_time_s=600",
        "--dataset.reset_time_s=1",
    ]
    given = ["--robot.type", "hermesbot_sim", "--robot.use_base=true", "--dataset.fps=30", "--teleop.type=x"]
    assert record.with_paper_defaults(given) == given
    real = ["--robot.type=hermesbot", "--teleop.type=hermesbot_teleop"]
    assert record.with_paper_defaults(real) == [*real, "--dataset.fps=15"]
    config = tmp_path / "record.yaml"
    config.write_text("dataset:\n  fps: 30\nrobot:\n  type: hermesbot_sim\n  use_base: true\n")
    from_file = [f"--config_path={config}", "--robot.type=hermesbot_sim"]
    assert record.with_paper_defaults(from_file) == from_file


def test_help_is_lerobots(monkeypatch, capsys):
    record = load_record_module()
    monkeypatch.setattr(sys, "argv", ["record.py", "--help"])
    with pytest.raises(SystemExit) as exit_:
        record.main()
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert "--dataset.repo_id" in out and "--teleop.type" in out
    # The project's types are registered before LeRobot parses the command line.
    for name in ("hermesbot", "hermesbot_sim", "hermesbot_teleop", "hermesbot_expert"):
        assert re.search(rf"[{{,]{name}[,}}]", out), name


def test_the_simulator_expert_records_two_episodes(tmp_path):
    root = tmp_path / "sim_pick"
    # A quicker motion than the expert's default keeps the test short; the expert still ends each episode.
    quick = "{pregrasp: 1.2, reach: 0.8, close: 0.6, lift: 0.6, carry: 1.2, release: 0.4, retract: 0.5, stow: 0.8}"
    args = [
        "--robot.type=hermesbot_sim",
        "--robot.camera_names=[wrist]",
        "--teleop.type=hermesbot_expert",
        f"--teleop.motion.durations_s={quick}",
        "--teleop.hold_after_s=0.2",
        "--dataset.repo_id=local/sim_pick",
        f"--dataset.root={root}",
        "--dataset.num_episodes=2",
        f"--dataset.single_task={TASK}",
        "--dataset.push_to_hub=false",
        "--play_sounds=false",
    ]
    out = subprocess.run([sys.executable, "record.py", *args], cwd=REPO, capture_output=True, text=True, timeout=240)
    assert out.returncode == 0, out.stderr[-3000:]

    dataset = LeRobotDataset("local/sim_pick", root=root)
    assert dataset.num_episodes == 2
    lengths = list(dataset.meta.episodes["length"])
    # The expert ended each episode (60 s would be 900 frames), after a real motion.
    assert all(45 < n < 400 for n in lengths), lengths
    assert dataset.fps == 15
    assert dataset.meta.robot_type == "hermesbot_sim"
    # Arm-only, the paper's manipulation data set: state (6,), action (6,), the one camera asked for.
    assert dataset.features["observation.state"]["shape"] == (6,)
    assert dataset.features["action"]["shape"] == (6,)
    assert dataset.features["observation.state"]["names"] == [
        "shoulder_pan.pos",
        "shoulder_lift.pos",
        "elbow_flex.pos",
        "wrist_flex.pos",
        "wrist_roll.pos",
        "gripper.pos",
    ]
    assert [k for k in dataset.features if k.startswith("observation.images.")] == ["observation.images.wrist"]
    assert list(dataset.meta.tasks.index) == [TASK]
    frame = dataset[lengths[0] + 5]
    assert frame["task"] == TASK and int(frame["episode_index"]) == 1
    assert tuple(frame["observation.images.wrist"].shape) == (3, 480, 640)
