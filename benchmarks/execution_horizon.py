"""The execution horizon of a chunking policy: success in `lerobot-eval` against ``n_action_steps``.

    python benchmarks/execution_horizon.py CHECKPOINT --n-action-steps 1 10 30 --episodes 20 --jobs 2 \
        --out results/act_execution_horizon

A chunking policy (ACT, SmolVLA) predicts ``chunk_size`` actions per network call and replays the first
``n_action_steps`` of them before it looks again. Replaying the whole chunk is cheapest, looking every step
reacts fastest. For each value this runs stock ``lerobot-eval`` on the ``hermesbot_pickplace`` env (the same
seeds for every value, the cameras at the checkpoint's training size) and writes, into ``--out``:
``horizon.json`` (success per value, with each episode's outcome, the wall time, the command) and
``horizon.png`` (success with 95 % Wilson intervals against the horizon). The lerobot-eval folders, with
their videos, stay in ``--out/n<value>/``. A second run into the same folder with other values (and other
episode counts) adds its rows; episode i has seed SEED+i in every run, so the first episodes are shared.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path


def eval_command(checkpoint: Path, n: int, episodes: int, seed: int, out: Path, episode_length: int) -> list[str]:
    from anywherevla.eval.episode import policy_cameras  # the cameras it takes, at its training size

    cameras = policy_cameras(str(checkpoint))
    return [
        str(Path(sys.executable).with_name("lerobot-eval")),
        "--env.type=hermesbot_pickplace",
        "--env.discover_packages_path=anywherevla",
        f"--env.cameras=[{','.join(cameras['camera_names'])}]",
        f"--env.camera_width={cameras.get('camera_width', 640)}",
        f"--env.camera_height={cameras.get('camera_height', 480)}",
        f"--env.episode_length={episode_length}",
        f"--policy.path={checkpoint}",
        "--policy.device=cpu",
        f"--policy.n_action_steps={n}",
        f"--eval.n_episodes={episodes}",
        "--eval.batch_size=1",
        f"--seed={seed}",
        f"--output_dir={out}",
    ]


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a success rate (fractions)."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def run_one(command: list[str], out: Path, threads: int) -> dict:
    # One pool per run: torch's and Mesa's software renderer's (a thread per core each, by default)
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "OMP_NUM_THREADS": str(threads), "LP_NUM_THREADS": str(threads)}
    env.setdefault("MUJOCO_GL", "egl")
    start = time.perf_counter()
    result = subprocess.run(command, env=env, capture_output=True, text=True)
    wall_s = time.perf_counter() - start
    if result.returncode != 0:
        raise RuntimeError(f"lerobot-eval failed ({result.returncode}):\n{(result.stdout + result.stderr)[-3000:]}")
    info = json.loads((out / "eval_info.json").read_text())
    overall = info.get("overall", info)
    successes = []
    for task in info.get("per_task", []):
        successes += [bool(s) for s in task.get("metrics", {}).get("successes", [])]
    return {
        "pc_success": overall["pc_success"],
        "n_episodes": overall["n_episodes"],
        "successes": successes,
        "wall_s": round(wall_s, 1),
        "command": " ".join(command),
    }


def plot(rows: list[dict], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4), dpi=110)
    xs = [str(r["n_action_steps"]) for r in rows]
    rates = [r["pc_success"] / 100 for r in rows]
    lo = [rate - r["ci95"][0] for rate, r in zip(rates, rows, strict=True)]
    hi = [r["ci95"][1] - rate for rate, r in zip(rates, rows, strict=True)]
    ax.bar(xs, rates, color="C0", alpha=0.8)
    ax.errorbar(xs, rates, yerr=[lo, hi], fmt="none", ecolor="black", capsize=5)
    for x, rate, r in zip(xs, rates, rows, strict=True):
        ax.text(x, rate + 0.02, f"{r['pc_success']:.0f} % of {r['n_episodes']}", ha="center")
    ax.set_ylim(0, 1.1)
    ax.set_xlabel("n_action_steps (actions replayed per network call)")
    ax.set_ylabel("success in lerobot-eval")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("checkpoint", type=Path, help="a checkpoint folder (.../pretrained_model)")
    parser.add_argument("--n-action-steps", type=int, nargs="+", default=[1, 10, 30])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=1000, help="episode i uses seed SEED+i, for every value")
    parser.add_argument("--episode-length", type=int, default=300, help="steps at 15 Hz before an episode ends")
    parser.add_argument("--jobs", type=int, default=1, help="lerobot-eval runs at once")
    parser.add_argument("--out", type=Path, default=Path("results/execution_horizon"))
    args = parser.parse_args()
    checkpoint = args.checkpoint
    if not (checkpoint / "config.json").is_file():
        print(f"{checkpoint} is not a checkpoint folder (no config.json)", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    threads = max(1, (os.cpu_count() or 1) // args.jobs)

    def job(n: int) -> dict:
        out = args.out / f"n{n}"
        command = eval_command(checkpoint, n, args.episodes, args.seed, out, args.episode_length)
        print(f"n_action_steps={n}: {args.episodes} episodes ...", flush=True)
        row = {"n_action_steps": n, **run_one(command, out, threads)}
        k = round(row["pc_success"] * row["n_episodes"] / 100)
        row["ci95"] = [round(v, 3) for v in wilson(k, row["n_episodes"])]
        print(f"n_action_steps={n}: {row['pc_success']:.0f} % ({k}/{row['n_episodes']}) in {row['wall_s']:.0f} s")
        return row

    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        rows = list(pool.map(job, args.n_action_steps))
    # Runs of other values into the same folder (another command, other episode counts) are kept.
    previous = args.out / "horizon.json"
    if previous.is_file():
        old = json.loads(previous.read_text())
        if old.get("checkpoint") == str(checkpoint) and old.get("seed") == args.seed:
            rows += [r for r in old["rows"] if r["n_action_steps"] not in args.n_action_steps]
    rows.sort(key=lambda r: r["n_action_steps"])
    record = {"checkpoint": str(checkpoint), "seed": args.seed, "rows": rows}
    (args.out / "horizon.json").write_text(json.dumps(record, indent=2) + "\n")
    plot(rows, args.out / "horizon.png", f"{checkpoint.parent.parent.name}: execution horizon")
    best = max(rows, key=lambda r: (r["pc_success"], -r["n_action_steps"]))
    print(f"best: n_action_steps={best['n_action_steps']} ({best['pc_success']:.0f} %); {args.out / 'horizon.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
