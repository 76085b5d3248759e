"""Shared fixtures for policy tests: a tiny SmolVLA trained offline on a tiny simulated data set.

`tiny_smolvla_run` builds, once per test session: the tiny SmolVLM folder, a LeRobot data set of a
few short arm motions recorded from ``hermesbot_sim`` (arm only: six ``<motor>.pos``, cameras wrist,
base and third_person at 640x480), and a checkpoint trained on it by ``train.py`` in a subprocess,
exactly as a user would run it. `tiny_smolvla_checkpoint` is the checkpoint folder (config,
weights and the pre/post processors), ready for `LeRobotPolicyRunner` or ``lerobot-eval``.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
TASK = "Pick up the bottle and place it in the blue box"
FPS = 15
# The tiny data set: episodes x frames. Rendering three 640x480 cameras costs ~45 ms a frame.
EPISODES, FRAMES = 3, 20
# Each episode moves the arm from where it is to one of these joint targets, in degrees (gripper 0-100),
# in the order shoulder_pan, shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper.
REACH_POSES = (
    (25.0, -30.0, 40.0, -20.0, 10.0, 60.0),
    (-25.0, -50.0, 70.0, -40.0, -10.0, 10.0),
    (0.0, -80.0, 90.0, -80.0, 0.0, 40.0),
)
# Training: few steps with a short warm-up and a high rate, so the loss visibly falls.
TRAIN_STEPS, TRAIN_BATCH, LOG_FREQ = 20, 8, 5
LOSS_LINE = re.compile(r"step:\S+ .*?loss:([0-9.]+)")


def arm_only_sim_config(**overrides):
    """The simulated HermesBot as the manipulation data set sees it: arm joints and three cameras."""
    from anywherevla.sim.config_hermesbot_sim import HermesBotSimConfig

    return HermesBotSimConfig(use_base=False, **overrides)


def record_tiny_dataset(root: Path, repo_id: str = "local/hermesbot_tiny", use_videos: bool = True):
    """Record EPISODES short episodes of deterministic arm motions from ``hermesbot_sim`` into `root`.

    Each frame: the observed joints (state) and cameras, and the action = a joint target on a cosine
    ramp from the episode's first pose to its reach pose. Cameras go to H.264 videos (fastest preset):
    with PNG images, LeRobot 0.6.1 decodes every camera of every row of an action chunk it fetches,
    which makes a training sample ~10x dearer than decoding one video frame per camera.
    """
    from lerobot.configs.video import RGBEncoderConfig
    from lerobot.datasets import LeRobotDataset
    from lerobot.utils.feature_utils import build_dataset_frame, hw_to_dataset_features

    from anywherevla.sim.hermesbot_sim import HermesBotSim

    robot = HermesBotSim(arm_only_sim_config(fps=FPS))
    features = {
        **hw_to_dataset_features(robot.action_features, "action", use_videos),
        **hw_to_dataset_features(robot.observation_features, "observation", use_videos),
    }
    dataset = LeRobotDataset.create(
        repo_id,
        FPS,
        features=features,
        root=root,
        robot_type=robot.name,
        use_videos=use_videos,
        rgb_encoder=RGBEncoderConfig(vcodec="h264", preset="ultrafast", crf=23, g=2),
    )
    robot.connect()
    try:
        for episode in range(EPISODES):
            observation = robot.get_observation()
            start = {key: observation[key] for key in robot.action_features}
            goal = dict(zip(robot.action_features, REACH_POSES[episode % len(REACH_POSES)], strict=True))
            for index in range(FRAMES):
                ramp = 0.5 - 0.5 * math.cos(math.pi * (index + 1) / FRAMES)
                action = {key: start[key] + ramp * (goal[key] - start[key]) for key in start}
                frame = {
                    **build_dataset_frame(features, observation, prefix="observation"),
                    **build_dataset_frame(features, action, prefix="action"),
                    "task": TASK,
                }
                dataset.add_frame(frame)
                robot.send_action(action)
                observation = robot.get_observation()
            dataset.save_episode()
    finally:
        robot.disconnect()
        dataset.finalize()
    return dataset


def tiny_train_args(vlm_dir: Path, dataset_root: Path, output_dir: Path, repo_id: str = "local/hermesbot_tiny"):
    """``train.py`` arguments for a short CPU run of the tiny SmolVLA on the tiny data set."""
    from anywherevla.policies.tiny_vlm import tiny_smolvla_cli_args

    return [
        *tiny_smolvla_cli_args(vlm_dir),
        f"--dataset.repo_id={repo_id}",
        f"--dataset.root={dataset_root}",
        f"--output_dir={output_dir}",
        f"--steps={TRAIN_STEPS}",
        f"--batch_size={TRAIN_BATCH}",
        f"--log_freq={LOG_FREQ}",
        f"--save_freq={TRAIN_STEPS}",
        "--num_workers=0",
        "--seed=0",
        "--policy.optimizer_lr=0.003",
        "--policy.scheduler_warmup_steps=3",
    ]


def run_train_py(args: list[str], cwd: Path, timeout_s: float = 300) -> subprocess.CompletedProcess:
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "HF_DATASETS_OFFLINE": "1", "WANDB_MODE": "disabled"}
    # One intra-op thread: the tiny model gains nothing from more, and on a busy 2-core machine
    # oversubscribed OpenMP threads made each training step ~8x slower.
    env["OMP_NUM_THREADS"] = "1"
    env.setdefault("MUJOCO_GL", "egl")
    return subprocess.run(
        [sys.executable, str(REPO / "train.py"), *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout_s,
    )


@dataclass
class TinySmolVLARun:
    vlm_dir: Path  # the tiny SmolVLM folder (the checkpoint refers to it by path)
    dataset_root: Path
    repo_id: str
    output_dir: Path  # train.py's --output_dir
    checkpoint: Path  # output_dir/checkpoints/last/pretrained_model
    losses: list[float]  # the training loss at every log step, in order
    log: str  # train.py's output


@pytest.fixture
def one_torch_thread():
    """Run a test with one intra-op torch thread (tiny models on a busy small CPU run faster so)."""
    import torch

    saved = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(saved)


@pytest.fixture(scope="session")
def tiny_vlm_dir(tmp_path_factory) -> Path:
    from anywherevla.policies.tiny_vlm import build_tiny_vlm

    return build_tiny_vlm(tmp_path_factory.mktemp("tiny_vlm"))


@pytest.fixture(scope="session")
def tiny_dataset_root(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("tiny_dataset") / "hermesbot_tiny"
    record_tiny_dataset(root)
    return root


@pytest.fixture(scope="session")
def tiny_smolvla_run(tmp_path_factory, tiny_vlm_dir, tiny_dataset_root) -> TinySmolVLARun:
    work = tmp_path_factory.mktemp("tiny_train")
    output_dir = work / "run"
    result = run_train_py(tiny_train_args(tiny_vlm_dir, tiny_dataset_root, output_dir), cwd=work)
    log = result.stdout + result.stderr
    if result.returncode != 0:
        pytest.fail(f"train.py failed with exit code {result.returncode}:\n{log[-6000:]}")
    return TinySmolVLARun(
        vlm_dir=tiny_vlm_dir,
        dataset_root=tiny_dataset_root,
        repo_id="local/hermesbot_tiny",
        output_dir=output_dir,
        checkpoint=output_dir / "checkpoints" / "last" / "pretrained_model",
        losses=[float(m) for m in LOSS_LINE.findall(log)],
        log=log,
    )


@pytest.fixture(scope="session")
def tiny_smolvla_checkpoint(tiny_smolvla_run) -> Path:
    """A tiny SmolVLA checkpoint trained on simulated HermesBot data (features: six SO-101 joints,
    cameras wrist/base/third_person at 640x480; task prompt `TASK`)."""
    return tiny_smolvla_run.checkpoint
