"""SmolVLA on HermesBot: the paper's fine-tuning recipe over `lerobot-train`, and a 15 Hz policy runner.

Training. LeRobot builds the optimizer and the learning-rate schedule from the *policy's* preset fields
whenever ``use_policy_training_preset`` is on (its default): `TrainPipelineConfig.validate()` replaces
``cfg.optimizer`` / ``cfg.scheduler`` with ``policy.get_optimizer_preset()`` /
``policy.get_scheduler_preset()``, so ``--optimizer.lr`` and friends are dropped without a word. The
recipe (``recipes/smolvla_hermesbot.yaml`` beside this module) therefore sets ``policy.optimizer_*`` /
``policy.scheduler_*``, which also override what a pretrained checkpoint's config.json carries.
`compose_train_args` merges the recipe under the user's command line, `make_train_config` parses and
validates the result exactly as `lerobot-train` does, and `train_main` runs LeRobot's own training loop on
it (train.py is a thin shell).

Inference. `LeRobotPolicyRunner` loads any LeRobot policy checkpoint with its saved pre/post
processors and turns one robot observation (``<motor>.pos`` floats and HxWx3 camera images) plus the
task prompt into one robot action, through LeRobot's `build_dataset_frame` / `predict_action` /
`make_robot_action`. Chunking policies (SmolVLA) run the network once per chunk and replay the queued
actions in between. `run_policy` drives a robot with it at a fixed rate on the robot's clock.
"""

from __future__ import annotations

import json
import logging
import math
import os
import sys
import time
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, get_origin, get_type_hints

import numpy as np
import yaml

from anywherevla.robots.hermesbot_description import MOTORS

logger = logging.getLogger(__name__)

# The recipe's home in a source checkout (train.py's default).
DEFAULT_RECIPE = Path(__file__).resolve().parent / "recipes" / "smolvla_hermesbot.yaml"

# The paper's control rate for the arm (its data set is 15 fps).
CONTROL_FPS = 15
# SO-101 joint keys, the robot's action and state: shoulder_pan.pos ... gripper.pos (degrees; gripper 0-100).
SO101_JOINT_KEYS = tuple(f"{motor}.pos" for motor in MOTORS)
# The VLA cameras of HermesBot (640x480 RGB).
VLA_CAMERAS = ("wrist", "base", "third_person")
CAMERA_SHAPE = (480, 640, 3)
# run_policy leaves out waits shorter than this (seconds): a simulator's clock moves in whole physics steps.
MIN_SLEEP_S = 1e-3

# What `--optimizer.*` / `--scheduler.*` mean in the policy's preset fields (SmolVLA, Pi0 and most others).
PRESET_FIELDS = {
    "optimizer.lr": "policy.optimizer_lr",
    "optimizer.weight_decay": "policy.optimizer_weight_decay",
    "optimizer.grad_clip_norm": "policy.optimizer_grad_clip_norm",
    "optimizer.betas": "policy.optimizer_betas",
    "optimizer.eps": "policy.optimizer_eps",
    "scheduler.num_warmup_steps": "policy.scheduler_warmup_steps",
    "scheduler.num_decay_steps": "policy.scheduler_decay_steps",
    "scheduler.peak_lr": "policy.optimizer_lr",
    "scheduler.decay_lr": "policy.scheduler_decay_lr",
}


class UsageError(ValueError):
    """A training command line that cannot mean what it says."""


# ----- training: the recipe as command-line defaults ------------------------------------------------------


def load_recipe(path: str | Path) -> dict[str, Any]:
    """Read a recipe YAML file (nested LeRobot training options)."""
    path = Path(path)
    if not path.is_file():
        raise UsageError(f"recipe file {path} not found")
    with path.open() as f:
        recipe = yaml.safe_load(f) or {}
    if not isinstance(recipe, dict):
        raise UsageError(f"recipe {path} must be a mapping of training options, got {type(recipe).__name__}")
    return recipe


def _dict_valued_options() -> set[str]:
    """Top-level training options whose value is a dict (``rename_map``): passed as JSON, not nested."""
    from lerobot.configs.train import TrainPipelineConfig

    hints = get_type_hints(TrainPipelineConfig)
    return {name for name, hint in hints.items() if get_origin(hint) is dict}


def _format_value(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, list | tuple):
        return "[" + ",".join(_format_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return json.dumps(value)
    return str(value)


def recipe_to_args(recipe: dict[str, Any]) -> dict[str, str]:
    """Flatten a nested recipe into ``{"policy.optimizer_lr": "0.0001", ...}`` (dotted key -> CLI value)."""
    dict_valued = _dict_valued_options()
    flat: dict[str, str] = {}

    def walk(node: dict[str, Any], prefix: str) -> None:
        for key, value in node.items():
            dotted = f"{prefix}{key}"
            if value is None:
                continue
            if isinstance(value, dict) and dotted not in dict_valued:
                walk(value, f"{dotted}.")
            else:
                flat[dotted] = _format_value(value)

    walk(recipe, "")
    return flat


def parse_cli(argv: Sequence[str]) -> list[tuple[str, str | None]]:
    """Split ``--key=value`` / ``--key value`` arguments into (key, value) pairs, in order."""
    pairs: list[tuple[str, str | None]] = []
    index = 0
    while index < len(argv):
        arg = argv[index]
        if not arg.startswith("--"):
            raise UsageError(f"unexpected argument {arg!r}; options look like --key=value")
        key, sep, value = arg[2:].partition("=")
        if not sep and index + 1 < len(argv) and not argv[index + 1].startswith("--"):
            value, sep = argv[index + 1], "="
            index += 1
        pairs.append((key, value if sep else None))
        index += 1
    return pairs


def _is_true(value: str | None) -> bool:
    return value is None or value.strip().lower() in ("1", "true", "yes")


def compose_train_args(argv: Sequence[str], recipe: dict[str, Any] | None) -> list[str]:
    """The full `lerobot-train` command line: the recipe's values under the user's arguments.

    - An option on the command line replaces the recipe's value for it.
    - ``--policy.path`` or ``--policy.type`` on the command line replaces the recipe's ``policy.path``;
      with ``--policy.type`` (a policy built from scratch) the recipe's ``rename_map`` is dropped too,
      since a fresh policy takes the data set's feature names.
    - ``--resume=true`` takes no recipe at all: the checkpoint's train_config.json is the run's config.
    - ``policy.scheduler_decay_steps`` defaults to ``steps``, so the cosine decay ends with training
      (LeRobot would otherwise shrink the warm-up when steps < decay steps, or hold the final rate).
    - ``--optimizer.*`` / ``--scheduler.*`` are refused while the policy presets are on, because LeRobot
      would ignore them; the error names the policy field to use instead.
    """
    user = parse_cli(argv)
    user_keys = {key for key, _ in user}
    user_values = dict(user)
    resume = "resume" in user_values and _is_true(user_values["resume"])
    recipe_args = {} if (recipe is None or resume) else recipe_to_args(recipe)
    merged = {**recipe_args, **{k: v for k, v in user if v is not None}}

    presets_on = _is_true(merged.get("use_policy_training_preset", "true"))
    ignored = sorted(k for k in user_keys if k.split(".")[0] in ("optimizer", "scheduler"))
    if presets_on and ignored:
        hints = ", ".join(f"--{k} -> --{PRESET_FIELDS[k]}" for k in ignored if k in PRESET_FIELDS)
        raise UsageError(
            f"{', '.join('--' + k for k in ignored)}: LeRobot ignores these while the policy presets are on "
            f"(use_policy_training_preset=true) and takes the policy's own fields instead"
            + (f": {hints}" if hints else "")
            + ". Or turn the presets off with --use_policy_training_preset=false and give the full "
            "--optimizer.type=... and --scheduler.type=... yourself."
        )

    args: list[str] = []
    for key, value in recipe_args.items():
        if key in user_keys:
            continue
        if key == "policy.path" and "policy.type" in user_keys:
            continue
        if key == "rename_map" and "policy.type" in user_keys:
            continue
        args.append(f"--{key}={value}")
    decay_given = "policy.scheduler_decay_steps" in recipe_args or "policy.scheduler_decay_steps" in user_keys
    if not resume and not decay_given:
        steps = merged.get("steps")
        if steps is None:
            from lerobot.configs.train import TrainPipelineConfig

            steps = TrainPipelineConfig.steps
        args.append(f"--policy.scheduler_decay_steps={steps}")
    args.extend(f"--{key}={value}" if value is not None else f"--{key}" for key, value in user)
    return args


@contextmanager
def _command_line(args: Sequence[str]):
    """LeRobot's config parser (and `validate()`, for ``--policy.path`` overrides) read `sys.argv`."""
    saved = sys.argv
    sys.argv = [saved[0] if saved else "train.py", *args]
    try:
        yield
    finally:
        sys.argv = saved


def _parse_train_config(args: Sequence[str]):
    from lerobot.configs import parser
    from lerobot.configs.train import TrainPipelineConfig

    def parsed(cfg):
        return cfg

    # parser.wrap reads the config class from the real annotation (this module's are postponed strings).
    parsed.__annotations__ = {"cfg": TrainPipelineConfig, "return": TrainPipelineConfig}
    parsed = parser.wrap()(parsed)
    with _command_line(args):
        cfg = parsed()
        cfg.validate()
    return cfg


def make_train_config(argv: Sequence[str], recipe_path: str | Path | None = DEFAULT_RECIPE):
    """The validated `TrainPipelineConfig` that ``train.py ARGV`` trains with (optimizer and scheduler set).

    `recipe_path=None` uses no recipe (plain `lerobot-train` semantics, plus the decay-steps default).
    """
    import anywherevla.lerobot_types  # noqa: F401  (registers the project's LeRobot types)

    recipe = load_recipe(recipe_path) if recipe_path is not None else None
    return _parse_train_config(compose_train_args(argv, recipe))


def describe_recipe(cfg) -> str:
    """One line with the optimizer and schedule a training config really uses."""
    opt, sched = cfg.optimizer, cfg.scheduler
    text = (
        f"{opt.type} lr {getattr(opt, 'lr', '?')}, weight decay {getattr(opt, 'weight_decay', '?')}, "
        f"grad clip {opt.grad_clip_norm}; batch {cfg.batch_size} per process, {cfg.steps} steps"
    )
    if sched is not None:
        text += f"; scheduler {sched.type}, warm-up {sched.num_warmup_steps} steps"
        if hasattr(sched, "num_decay_steps"):
            text += f", decay over {sched.num_decay_steps} steps to {sched.decay_lr}"
            if cfg.steps < sched.num_decay_steps:
                text += " (LeRobot scales warm-up and decay down to the training steps)"
    return text


def train_main(argv: Sequence[str] | None = None, recipe_path: str | Path | None = DEFAULT_RECIPE) -> int:
    """``train.py``: LeRobot's training loop on the recipe plus the command line. Returns an exit code.

    ``--recipe=FILE`` picks another recipe, ``--recipe=none`` trains with none.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    recipe_args = [a for a in argv if a.startswith("--recipe=")]
    if recipe_args:
        value = recipe_args[-1].removeprefix("--recipe=")
        recipe_path = None if value.lower() == "none" else value
        argv = [a for a in argv if not a.startswith("--recipe=")]
    if "-h" in argv or "--help" in argv:
        print(train_main.__doc__.strip() if train_main.__doc__ else "", file=sys.stderr)

    from lerobot.scripts.lerobot_train import train
    from lerobot.utils.import_utils import register_third_party_plugins

    import anywherevla.lerobot_types  # noqa: F401  (registers the project's LeRobot types)

    register_third_party_plugins()
    try:
        recipe = load_recipe(recipe_path) if recipe_path is not None else None
        args = compose_train_args(argv, recipe)
    except UsageError as e:
        print(f"train.py: {e}", file=sys.stderr)
        return 2
    cfg = _parse_train_config(args)
    if os.environ.get("RANK", "0") == "0":
        logger.info("Training recipe: %s", describe_recipe(cfg))
    with _command_line(args):
        train(cfg)
    return 0


# ----- inference: a checkpoint driving a robot --------------------------------------------------------------


def resolve_checkpoint(path: str | Path) -> Path | str:
    """The folder holding a policy's config.json: accepts that folder, a checkpoint step folder
    (``.../checkpoints/005000``), or a training output folder (its last checkpoint). Anything else that
    is not a local path is returned as is, as a hub repo id."""
    path_obj = Path(path)
    for candidate in (path_obj, path_obj / "pretrained_model", path_obj / "checkpoints" / "last" / "pretrained_model"):
        if (candidate / "config.json").is_file():
            return candidate
    if path_obj.exists():
        raise FileNotFoundError(
            f"{path} holds no policy checkpoint (no config.json, pretrained_model/ or checkpoints/last/)"
        )
    return str(path)


def _default_observation_features() -> dict[str, type | tuple]:
    return {**{key: float for key in SO101_JOINT_KEYS}, **{cam: CAMERA_SHAPE for cam in VLA_CAMERAS}}


def _pick_device(requested: str | None, configured: str | None) -> str:
    import torch

    device = requested or configured or ("cuda" if torch.cuda.is_available() else "cpu")
    if device.startswith("cuda") and not torch.cuda.is_available():
        if requested:
            raise ValueError(f"device {requested!r} asked for, but torch sees no CUDA device")
        device = "cpu"
    return device


class LeRobotPolicyRunner:
    """A LeRobot policy checkpoint turned into ``step(observation, task) -> action`` for a robot.

    path: a checkpoint folder (``.../pretrained_model``), a training output folder, or a hub repo id.
    device: "cuda", "cpu", ...; default the checkpoint's device when available, else CPU.
    observation_features / action_features: the robot's feature dicts (LeRobot's ``Robot``
        convention); default HermesBot's arm: six SO-101 ``<motor>.pos`` and cameras wrist, base,
        third_person at 640x480. The state vector is the observation floats in this order.
    rename_map: robot-side to policy-side feature names (``observation.images.base`` ->
        ``observation.images.camera3``); default the one saved with the checkpoint's preprocessor.
    n_action_steps: actions replayed from each predicted chunk before the network runs again (at most
        the policy's chunk size); default the checkpoint's value.
    use_amp: autocast on CUDA.
    """

    def __init__(
        self,
        path: str | Path,
        device: str | None = None,
        *,
        observation_features: dict[str, type | tuple] | None = None,
        action_features: dict[str, type] | None = None,
        rename_map: dict[str, str] | None = None,
        n_action_steps: int | None = None,
        use_amp: bool = False,
        robot_type: str = "",
    ):
        import torch
        from lerobot.configs.policies import PreTrainedConfig
        from lerobot.policies import get_policy_class, make_pre_post_processors
        from lerobot.processor.rename_processor import RenameObservationsProcessorStep
        from lerobot.utils.feature_utils import hw_to_dataset_features

        self.path = resolve_checkpoint(path)
        cfg = PreTrainedConfig.from_pretrained(self.path)
        cfg.pretrained_path = self.path
        cfg.device = _pick_device(device, cfg.device)
        if n_action_steps is not None:
            chunk = getattr(cfg, "chunk_size", None)
            if n_action_steps < 1 or (chunk is not None and n_action_steps > chunk):
                raise ValueError(f"n_action_steps must be in 1..{chunk} (the chunk size), got {n_action_steps}")
            cfg.n_action_steps = n_action_steps
        self.config = cfg
        self.device = torch.device(cfg.device)
        self.use_amp = use_amp
        self.robot_type = robot_type

        self.policy = get_policy_class(cfg.type).from_pretrained(self.path, config=cfg)
        self.policy.to(self.device)
        self.policy.eval()
        overrides: dict[str, dict] = {"device_processor": {"device": cfg.device}}
        if rename_map is not None:
            overrides["rename_observations_processor"] = {"rename_map": dict(rename_map)}
        self.preprocessor, self.postprocessor = make_pre_post_processors(
            cfg, pretrained_path=str(self.path), preprocessor_overrides=overrides
        )
        renames = [s for s in self.preprocessor.steps if isinstance(s, RenameObservationsProcessorStep)]
        self.rename_map = dict(renames[0].rename_map) if renames else {}

        observation_features = observation_features or _default_observation_features()
        action_features = action_features or {key: float for key in SO101_JOINT_KEYS}
        self.dataset_features = {
            **hw_to_dataset_features(action_features, "action"),
            **hw_to_dataset_features(observation_features, "observation"),
        }
        self.state_keys = [k for k, v in observation_features.items() if v is float]
        self.camera_keys = [k for k, v in observation_features.items() if isinstance(v, tuple)]
        self.action_keys = list(action_features)
        self._check_features()
        self.last_step_s = math.nan

    def _check_features(self) -> None:
        from lerobot.configs.types import FeatureType

        cfg = self.config
        state = next((ft for ft in cfg.input_features.values() if ft.type is FeatureType.STATE), None)
        if state is not None and state.shape[0] != len(self.state_keys):
            raise ValueError(
                f"the policy takes a state of {state.shape[0]} values, the robot gives {len(self.state_keys)}: "
                f"{self.state_keys}"
            )
        action = cfg.output_features.get("action")
        if action is not None and action.shape[0] != len(self.action_keys):
            raise ValueError(
                f"the policy outputs {action.shape[0]} action values, the robot takes {len(self.action_keys)}: "
                f"{self.action_keys}"
            )
        robot_side = [f"observation.images.{camera}" for camera in self.camera_keys]
        provided = {self.rename_map.get(key, key) for key in robot_side}
        visual = [key for key, ft in cfg.input_features.items() if ft.type is FeatureType.VISUAL]
        expected = {key for key in visual if "empty_camera" not in key}  # SmolVLA's padding views
        missing = expected - provided
        if missing:
            raise ValueError(
                f"the policy expects cameras {sorted(missing)} that the robot does not provide "
                f"(robot cameras {self.camera_keys}, renamed by {self.rename_map or 'nothing'}); "
                "pass rename_map={'observation.images.<robot camera>': '<policy camera>', ...}"
            )

    def reset(self) -> None:
        """Forget queued actions and any state; call at the start of every episode or sub-task."""
        self.policy.reset()
        self.preprocessor.reset()
        self.postprocessor.reset()

    def step(self, observation: dict[str, Any], task: str) -> dict[str, float]:
        """One control period: the robot's observation and the task prompt in, the robot's action out."""
        from lerobot.common.control_utils import predict_action
        from lerobot.policies import make_robot_action
        from lerobot.utils.feature_utils import build_dataset_frame

        missing = [k for k in (*self.state_keys, *self.camera_keys) if k not in observation]
        if missing:
            raise KeyError(f"observation lacks {missing}; it has {sorted(observation)}")
        for cam in self.camera_keys:
            image = observation[cam]
            if not isinstance(image, np.ndarray) or image.ndim != 3 or image.shape[2] != 3:
                got = getattr(image, "shape", type(image).__name__)
                raise ValueError(f"camera {cam!r} must be an HxWx3 numpy image, got {got}")
        start = time.perf_counter()
        frame = build_dataset_frame(self.dataset_features, observation, prefix="observation")
        action = predict_action(
            frame,
            self.policy,
            self.device,
            self.preprocessor,
            self.postprocessor,
            self.use_amp,
            task=task,
            robot_type=self.robot_type,
        )
        robot_action = make_robot_action(action, self.dataset_features)
        self.last_step_s = time.perf_counter() - start
        return robot_action

    @classmethod
    def for_robot(cls, path: str | Path, robot, device: str | None = None, **kwargs) -> LeRobotPolicyRunner:
        """A runner whose features are the robot's own (``robot.observation_features`` / ``action_features``)."""
        return cls(
            path,
            device,
            observation_features=dict(robot.observation_features),
            action_features=dict(robot.action_features),
            robot_type=getattr(robot, "name", ""),
            **kwargs,
        )


class _WallClock:
    def now(self) -> float:
        return time.perf_counter()

    def sleep(self, duration_s: float) -> None:
        from lerobot.utils.robot_utils import precise_sleep

        if duration_s > 0:
            precise_sleep(duration_s)


@dataclass
class PolicyRun:
    """What `run_policy` did."""

    steps: int = 0
    duration_s: float = 0.0  # on the robot's clock
    step_times_s: list[float] = field(default_factory=list)  # wall time of each runner.step
    overruns: int = 0  # control periods that took longer than 1 / fps
    stopped_early: bool = False  # `should_stop` ended the run


def run_policy(
    robot,
    runner: LeRobotPolicyRunner,
    task: str,
    *,
    max_steps: int | None = None,
    duration_s: float | None = None,
    fps: int = CONTROL_FPS,
    should_stop: Callable[[dict[str, Any]], bool] | None = None,
) -> PolicyRun:
    """Run the policy on a connected robot at `fps` until `max_steps`, `duration_s` or `should_stop`.

    Time is the robot's ``clock`` when it has one (the simulator's: ``send_action`` advances it by one
    period, so there is next to nothing to wait), else wall time. Periods end on a fixed schedule
    (start + k / fps), so waits do not accumulate drift; a period that ends later than its deadline
    counts as an overrun.
    """
    if max_steps is None and duration_s is None and should_stop is None:
        raise ValueError("give max_steps, duration_s or should_stop, or the run never ends")
    if fps <= 0:
        raise ValueError(f"fps must be positive, got {fps}")
    clock = getattr(robot, "clock", None) or _WallClock()
    period_s = 1.0 / fps
    run = PolicyRun()
    runner.reset()
    start = clock.now()
    deadline = start  # end of the current control period, on a fixed schedule (no drift)
    while max_steps is None or run.steps < max_steps:
        tick = clock.now()
        if duration_s is not None and tick - start >= duration_s - MIN_SLEEP_S:
            break
        observation = robot.get_observation()
        if should_stop is not None and should_stop(observation):
            run.stopped_early = True
            break
        robot.send_action(runner.step(observation, task))
        run.step_times_s.append(runner.last_step_s)
        run.steps += 1
        deadline += period_s
        now = clock.now()
        if now > deadline + MIN_SLEEP_S:
            run.overruns += 1
            deadline = max(deadline, now - period_s)  # late by more than a period: do not catch up in a burst
        elif deadline - now > MIN_SLEEP_S:
            clock.sleep(deadline - now)
    run.duration_s = clock.now() - start
    return run
