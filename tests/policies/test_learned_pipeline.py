"""The learned-manipulation loop end to end, small: record.py -> train.py (ACT) -> lerobot-eval -> the runner.

A few short, low-resolution episodes of the simulator expert, a few training steps of a tiny ACT with the
CPU recipe, one evaluation episode. The pieces must fit: the data set's features are the real robot's, the
checkpoint's processors normalise the data, the env scores the checkpoint, the runner drives a robot whose
cameras give another size. No success rate is asserted: a few steps teach nothing.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
TASK = "Pick up the bottle and place it in the blue box"
WIDTH, HEIGHT = 64, 48
EPISODES = 2
TRAIN_STEPS = 3
# A tiny ACT: the CPU recipe's settings, smaller.
TINY_ACT = [
    "--policy.dim_model=32",
    "--policy.dim_feedforward=64",
    "--policy.n_heads=2",
    "--policy.n_encoder_layers=1",
    "--policy.n_vae_encoder_layers=1",
    "--policy.latent_dim=8",
    "--policy.chunk_size=5",
    "--policy.n_action_steps=5",
]


def _env() -> dict[str, str]:
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "HF_DATASETS_OFFLINE": "1", "WANDB_MODE": "disabled"}
    env["OMP_NUM_THREADS"] = "1"
    env.setdefault("MUJOCO_GL", "egl")
    return env


def _run(args: list[str], cwd: Path, timeout_s: float = 300) -> subprocess.CompletedProcess:
    result = subprocess.run(args, cwd=cwd, env=_env(), capture_output=True, text=True, timeout=timeout_s)
    assert result.returncode == 0, f"{args[:2]} exited {result.returncode}:\n{(result.stdout + result.stderr)[-5000:]}"
    return result


@pytest.fixture(scope="module")
def pipeline(tmp_path_factory):
    work = tmp_path_factory.mktemp("learned_pipeline")
    data = work / "data"
    record = _run(
        [
            sys.executable,
            str(REPO / "record.py"),
            "--robot.type=hermesbot_sim",
            "--teleop.type=hermesbot_expert",
            f"--robot.camera_width={WIDTH}",
            f"--robot.camera_height={HEIGHT}",
            "--robot.seed=3",
            "--dataset.repo_id=local/pipeline",
            f"--dataset.root={data}",
            f"--dataset.single_task={TASK}",
            f"--dataset.num_episodes={EPISODES}",
            "--dataset.episode_time_s=2",  # the start of each demonstration is enough here
            "--dataset.push_to_hub=false",
            "--play_sounds=false",
        ],
        cwd=work,
    )
    out = work / "train"
    train = _run(
        [
            sys.executable,
            str(REPO / "train.py"),
            f"--recipe={REPO / 'configs' / 'act_hermesbot.yaml'}",
            "--dataset.repo_id=local/pipeline",
            f"--dataset.root={data}",
            f"--output_dir={out}",
            f"--steps={TRAIN_STEPS}",
            "--batch_size=4",
            "--log_freq=1",
            f"--save_freq={TRAIN_STEPS}",
            "--num_workers=0",
            *TINY_ACT,
        ],
        cwd=work,
    )
    return {
        "work": work,
        "data": data,
        "record_log": record.stdout + record.stderr,
        "train_dir": out,
        "checkpoint": out / "checkpoints" / "last" / "pretrained_model",
        "train_log": train.stdout + train.stderr,
    }


def test_recorded_data_set_has_the_real_arm_only_robots_features(pipeline):
    from lerobot.cameras.opencv import OpenCVCameraConfig
    from lerobot.datasets import LeRobotDataset
    from lerobot.utils.feature_utils import hw_to_dataset_features

    from anywherevla.robots.hermesbot import HermesBot, HermesBotConfig

    dataset = LeRobotDataset("local/pipeline", root=pipeline["data"])  # stock LeRobot loads it
    assert dataset.meta.total_episodes == EPISODES and dataset.fps == 15
    cameras = {
        name: OpenCVCameraConfig(index_or_path=k, width=WIDTH, height=HEIGHT, fps=15)
        for k, name in enumerate(("wrist", "base", "third_person"))
    }
    real = HermesBot(HermesBotConfig(use_base=False, base=None, cameras=cameras))
    expected = {
        **hw_to_dataset_features(real.action_features, "action"),
        **hw_to_dataset_features(real.observation_features, "observation"),
    }
    for key, feature in expected.items():
        assert key in dataset.features, f"{key} missing from the recorded data set"
        assert tuple(dataset.features[key]["shape"]) == tuple(feature["shape"]), key
        assert dataset.features[key].get("names") == feature.get("names"), key
    frame = dataset[0]
    assert tuple(frame["observation.images.third_person"].shape) == (3, HEIGHT, WIDTH)


def test_recording_in_simulation_prints_its_real_time_factor_not_a_warning_per_frame(pipeline):
    log = pipeline["record_log"]
    assert "Record loop is running slower" not in log
    lines = [line for line in log.splitlines() if "x real time" in line]
    assert len(lines) == EPISODES, lines
    assert all("every frame is one simulated period at 15 Hz" in line for line in lines)


def test_training_writes_its_loss_curve_and_a_checkpoint(pipeline):
    out = pipeline["train_dir"]
    with (out / "training_curve.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [int(float(r["step"])) for r in rows] == list(range(1, TRAIN_STEPS + 1))
    assert {"loss", "l1_loss", "kld_loss"} <= set(rows[0])  # ACT's own losses beside the total
    assert all(np.isfinite(float(r["loss"])) for r in rows)
    assert (out / "training_curve.png").stat().st_size > 5000
    config = json.loads((pipeline["checkpoint"] / "config.json").read_text())
    assert config["type"] == "act" and config["pretrained_backbone_weights"] is None


def test_the_checkpoints_processors_normalise_the_data_sets_state_and_actions(pipeline):
    import torch
    from lerobot.configs.policies import PreTrainedConfig
    from lerobot.datasets import LeRobotDataset
    from lerobot.policies import make_pre_post_processors
    from lerobot.processor import TransitionKey
    from lerobot.processor.converters import create_transition
    from lerobot.processor.normalize_processor import NormalizerProcessorStep

    checkpoint = pipeline["checkpoint"]
    preprocessor, _ = make_pre_post_processors(PreTrainedConfig.from_pretrained(checkpoint), str(checkpoint))
    normaliser = next(s for s in preprocessor.steps if isinstance(s, NormalizerProcessorStep))
    table = LeRobotDataset("local/pipeline", root=pipeline["data"]).hf_dataset.with_format("torch")
    state, action = torch.stack(list(table["observation.state"])), torch.stack(list(table["action"]))
    out = normaliser(create_transition(observation={"observation.state": state}, action=action))
    normalised = {
        "observation.state": out[TransitionKey.OBSERVATION]["observation.state"],
        "action": out[TransitionKey.ACTION],
    }
    for key, raw in (("observation.state", state), ("action", action)):
        moving = raw.std(0) > 1e-3  # a joint the expert never moved has no spread to scale
        assert moving.sum() >= 4, key
        values = normalised[key][:, moving]
        assert values.mean(0).abs().max() < 0.1, key  # the whole data set: about zero mean ...
        assert (values.std(0) - 1).abs().max() < 0.1, key  # ... and unit spread


def test_a_checkpoint_whose_stats_name_other_features_is_refused(pipeline, tmp_path):
    import shutil

    from safetensors.torch import load_file, save_file

    from anywherevla.policies.normalization import NormalizationError
    from anywherevla.policies.runner import LeRobotPolicyRunner

    bad = tmp_path / "renamed_stats"
    shutil.copytree(pipeline["checkpoint"], bad)
    for stats_file in bad.glob("policy_preprocessor_step_*_normalizer_processor.safetensors"):
        stats = load_file(stats_file)  # keys "<feature>.<stat>": key them to another state name
        save_file({k.replace("observation.state.", "observation.joints."): v for k, v in stats.items()}, stats_file)
    with pytest.raises(NormalizationError, match=r"no statistics for observation\.state .*observation\.joints"):
        LeRobotPolicyRunner(bad, "cpu", observation_features=_arm_features(), action_features=_arm_actions())


def _arm_features() -> dict:
    from anywherevla.policies.runner import SO101_JOINT_KEYS

    cameras = {c: (HEIGHT, WIDTH, 3) for c in ("wrist", "base", "third_person")}
    return {**{k: float for k in SO101_JOINT_KEYS}, **cameras}


def _arm_actions() -> dict:
    from anywherevla.policies.runner import SO101_JOINT_KEYS

    return {k: float for k in SO101_JOINT_KEYS}


def test_lerobot_eval_scores_the_checkpoint_at_the_cameras_training_size(pipeline, tmp_path):
    out = tmp_path / "eval"
    _run(
        [
            str(Path(sys.executable).with_name("lerobot-eval")),
            "--env.type=hermesbot_pickplace",
            "--env.discover_packages_path=anywherevla",
            f"--env.camera_width={WIDTH}",
            f"--env.camera_height={HEIGHT}",
            "--env.episode_length=8",
            f"--policy.path={pipeline['checkpoint']}",
            "--policy.device=cpu",
            "--eval.n_episodes=1",
            "--eval.batch_size=1",
            f"--output_dir={out}",
            "--seed=5000",
        ],
        cwd=tmp_path,
    )
    info = json.loads((out / "eval_info.json").read_text())
    overall = info.get("overall", info)
    assert overall["n_episodes"] == 1 and 0.0 <= overall["pc_success"] <= 100.0


def test_runner_drives_a_full_resolution_mobile_robot_with_the_arm_only_low_resolution_checkpoint(pipeline):
    from anywherevla.policies.runner import SO101_JOINT_KEYS, LeRobotPolicyRunner
    from anywherevla.sim.config_hermesbot_sim import HermesBotSimConfig
    from anywherevla.sim.hermesbot_sim import HermesBotSim

    # 640x480 cameras, and the base's x.vel / theta.vel in state and actions, as in the mission
    robot = HermesBotSim(HermesBotSimConfig(scene="pickplace", use_base=True, seed=3))
    robot.connect()
    try:
        runner = LeRobotPolicyRunner.for_robot(pipeline["checkpoint"], robot, "cpu")
        assert runner.image_sizes["third_person"] == (HEIGHT, WIDTH)
        assert runner.config.n_action_steps == 5  # ACT's default horizon, the whole chunk, capped at its size
        runner.reset()
        observation = robot.get_observation()
        assert observation["third_person"].shape == (480, 640, 3)
        action = runner.step(observation, TASK)
        assert set(action) == set(SO101_JOINT_KEYS)  # the arm only: the base stands still
        assert all(np.isfinite(v) for v in action.values())
    finally:
        robot.disconnect()
