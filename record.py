#!/usr/bin/env python
"""Record demonstrations into a LeRobotDataset (a thin wrapper over `lerobot-record`).

Takes `lerobot-record`'s options (`python record.py --help` prints them). Importing `anywherevla.lerobot_types`
registers the project's types (robots `hermesbot`, `hermesbot_sim`, teleoperators `hermesbot_teleop`,
`hermesbot_expert`, the `pattern` camera), so no `--*.discover_packages_path` is needed. Where the
command line (or a `--config_path` file) does not set them, the paper's defaults apply:

- `--dataset.fps=15`;
- with `--robot.type=hermesbot_sim`: `--robot.use_base=false`, the arm-only manipulation data set
  (state (6,), action (6,)), and with `--teleop.type=hermesbot_expert` also `--robot.scene=pickplace`,
  `--dataset.episode_time_s=600` (the expert ends each episode) and `--dataset.reset_time_s=1`;
- the three cameras (wrist, base, third_person) are the robots' own defaults.

In simulation, each episode ends with one line giving its real-time factor instead of LeRobot's per-frame
warning that the loop runs under 15 Hz (each frame is one simulated period; nothing is lost), and
`--robot.camera_width` / `--robot.camera_height` render the cameras at a lower resolution (128x96 to train on a
CPU). With the simulator expert, each episode ends when the expert's motion is done:

    python record.py --robot.type=hermesbot_sim --teleop.type=hermesbot_expert \
        --dataset.repo_id=local/hermesbot_pick --dataset.root=data/hermesbot_pick \
        --dataset.single_task="Pick up the bottle and place it in the blue box" \
        --dataset.num_episodes=50 --dataset.push_to_hub=false

On the robot, with the SO-101 leader arm and the base on the keyboard:

    python record.py --robot.type=hermesbot --config_path=... (or --robot.* options) \
        --teleop.type=hermesbot_teleop --teleop.port=/dev/ttyACM2 --teleop.id=leader ...
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

PAPER_FPS = 15


EXPERT_EPISODE_TIME_S = 600
EXPERT_RESET_TIME_S = 1


def _option(args: list[str], name: str) -> str | None:
    """The value of `--name=value` or `--name value` on a command line, the last one winning."""
    value = None
    for i, arg in enumerate(args):
        if arg.startswith(f"--{name}="):
            value = arg.split("=", 1)[1]
        elif arg == f"--{name}" and i + 1 < len(args):
            value = args[i + 1]
    return value


def _config_file_keys(path: str) -> set[str]:
    """Dotted keys set in a `--config_path` file (YAML or JSON)."""
    import yaml

    text = Path(path).read_text()
    data = json.loads(text) if path.endswith(".json") else yaml.safe_load(text)

    def walk(node, prefix):
        if isinstance(node, dict):
            for key, value in node.items():
                yield f"{prefix}{key}"
                yield from walk(value, f"{prefix}{key}.")

    return set(walk(data or {}, ""))


def with_paper_defaults(args: list[str]) -> list[str]:
    """`args` plus the paper's defaults for what they leave unset."""
    config_path = _option(args, "config_path")
    in_file = _config_file_keys(config_path) if config_path else set()

    def unset(name: str) -> bool:
        return _option(args, name) is None and name not in in_file

    robot = _option(args, "robot.type")
    teleop = _option(args, "teleop.type")
    defaults = {"dataset.fps": str(PAPER_FPS)}
    if robot == "hermesbot_sim":
        defaults["robot.use_base"] = "false"
        if teleop == "hermesbot_expert":
            defaults["robot.scene"] = "pickplace"
            # the expert ends each episode itself; the wall-clock limits only bound a stuck run
            defaults["dataset.episode_time_s"] = str(EXPERT_EPISODE_TIME_S)
            defaults["dataset.reset_time_s"] = str(EXPERT_RESET_TIME_S)
    return list(args) + [f"--{name}={value}" for name, value in defaults.items() if unset(name)]


def main() -> None:
    from lerobot.scripts import lerobot_record

    import anywherevla.lerobot_types  # noqa: F401  (registers the project's LeRobot types)
    from anywherevla.sim.hermesbot_expert import install_record_hook
    from anywherevla.sim.recording import install_sim_record_loop

    install_record_hook()
    install_sim_record_loop()
    args = sys.argv[1:]
    if "--help" not in args and "-h" not in args:
        args = with_paper_defaults(args)
    sys.argv = [sys.argv[0], *args]
    lerobot_record.main()


if __name__ == "__main__":
    main()
