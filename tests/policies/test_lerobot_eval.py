"""Stock `lerobot-eval` scores a checkpoint on the `hermesbot_pickplace` environment, offline."""

import json
import os
import subprocess
import sys
from pathlib import Path


def test_lerobot_eval_reports_the_tiny_checkpoints_success_rate(tiny_smolvla_checkpoint, tmp_path):
    lerobot_eval = Path(sys.executable).with_name("lerobot-eval")
    out = tmp_path / "eval"
    cmd = [
        str(lerobot_eval),
        "--env.type=hermesbot_pickplace",
        "--env.discover_packages_path=anywherevla",
        "--env.episode_length=20",
        f"--policy.path={tiny_smolvla_checkpoint}",
        "--policy.device=cpu",
        "--eval.n_episodes=2",
        "--eval.batch_size=1",
        f"--output_dir={out}",
        "--seed=7",
    ]
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env, cwd=tmp_path)
    assert result.returncode == 0, (result.stdout + result.stderr)[-4000:]
    info = json.loads((out / "eval_info.json").read_text())
    overall = info.get("overall", info)
    assert overall["n_episodes"] == 2
    # A policy trained for a few steps on wiggling arms does not pick anything: the score says so.
    assert overall["pc_success"] == 0.0
    per_episode = next(iter(info["per_task"]))["metrics"] if "per_task" in info else None
    if per_episode is not None:
        assert len(per_episode["successes"]) == 2
    assert list((out / "videos").rglob("*.mp4")), "lerobot-eval renders its episodes through env.render()"
