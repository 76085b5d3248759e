"""A LeRobot policy checkpoint driving HermesBot at 15 Hz.

`LeRobotPolicyRunner` loads any LeRobot policy checkpoint with its saved pre/post processors and turns one
robot observation (``<motor>.pos`` floats and HxWx3 camera images) plus the task prompt into one robot
action, through LeRobot's `build_dataset_frame` / `predict_action` / `make_robot_action`. Chunking policies
(SmolVLA, ACT) run the network once per chunk and replay the queued actions in between. `run_policy` drives a
robot with it at a fixed rate on the robot's clock.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from anywherevla.policies.normalization import check_normalization
from anywherevla.robots.hermesbot_description import MOTORS, VLA_CAMERAS
from anywherevla.robots.interface import observe

logger = logging.getLogger(__name__)

# The paper's control rate for the arm (its data set is 15 fps).
CONTROL_FPS = 15
# SO-101 joint keys, the robot's action and state: shoulder_pan.pos ... gripper.pos (degrees; gripper 0-100).
SO101_JOINT_KEYS = tuple(f"{motor}.pos" for motor in MOTORS)
# The VLA cameras of HermesBot are 640x480 RGB.
CAMERA_SHAPE = (480, 640, 3)
# run_policy leaves out waits shorter than this (seconds): a simulator's clock moves in whole physics steps.
MIN_SLEEP_S = 1e-3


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
        the policy's chunk size); default the checkpoint's value (its recipe's: ACT's whole 30-step chunk,
        the measured best, in ``act_hermesbot``).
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
        check_normalization(self.preprocessor, self.postprocessor, source=f"the checkpoint {self.path}")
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
        # Each camera's image size (height, width) in the policy's training data: a robot camera that gives
        # another size (640x480 on the robot, a policy trained at 128x96) is resized to it.
        self.image_sizes: dict[str, tuple[int, int]] = {}
        for camera in self.camera_keys:
            key = f"observation.images.{camera}"
            feature = cfg.input_features.get(self.rename_map.get(key, key))
            if feature is not None and len(feature.shape) == 3:
                self.image_sizes[camera] = (int(feature.shape[1]), int(feature.shape[2]))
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

    def warm_up(self, task: str = "warm up") -> None:
        """One inference on a blank observation of the robot's own features, then :meth:`reset`: on the robot, done
        at load, so that PyTorch's first-call work (allocations, kernel choices, the tokenizer) does not fall on the
        first chunks of the manipulate phase, while the arm waits for them."""
        blank: dict[str, Any] = dict.fromkeys(self.state_keys, 0.0)
        for camera in self.camera_keys:
            blank[camera] = np.zeros(self.dataset_features[f"observation.images.{camera}"]["shape"], np.uint8)
        self.step(blank, task)
        self.reset()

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
        observation = self.resized(observation)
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

    def resized(self, observation: dict[str, Any]) -> dict[str, Any]:
        """The observation with each camera image at the size the policy was trained on (area averaging)."""
        resized = None
        for camera, (height, width) in self.image_sizes.items():
            image = observation[camera]
            if image.shape[:2] != (height, width):
                import cv2

                resized = resized if resized is not None else dict(observation)
                resized[camera] = cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA)
        return observation if resized is None else resized

    @classmethod
    def for_robot(cls, path: str | Path, robot, device: str | None = None, **kwargs) -> LeRobotPolicyRunner:
        """A runner whose features are the robot's own (``robot.observation_features`` / ``action_features``).

        A policy trained on the arm-only data set (the paper's: six joints of state and action) on a robot that
        also reports and takes its base's velocities gets the arm's joints only: the base stands still while
        the arm works, and its keys are left out of the state and the actions."""
        observation, action = dict(robot.observation_features), dict(robot.action_features)
        state_size, action_size = _policy_sizes(path)
        arm = set(SO101_JOINT_KEYS)
        if state_size == len(arm) and arm <= set(observation):
            observation = {k: v for k, v in observation.items() if k in arm or isinstance(v, tuple)}
        if action_size == len(arm) and arm <= set(action):
            action = {k: v for k, v in action.items() if k in arm}
        return cls(
            path,
            device,
            observation_features=observation,
            action_features=action,
            robot_type=getattr(robot, "name", ""),
            **kwargs,
        )


def _policy_sizes(path: str | Path) -> tuple[int | None, int | None]:
    """The sizes of a checkpoint's state input and action output (None where it has none)."""
    import lerobot.policies  # noqa: F401  (registers LeRobot's policy types)
    from lerobot.configs.policies import PreTrainedConfig
    from lerobot.configs.types import FeatureType

    cfg = PreTrainedConfig.from_pretrained(resolve_checkpoint(path))
    state = next((ft for ft in cfg.input_features.values() if ft.type is FeatureType.STATE), None)
    action = cfg.output_features.get("action")
    return (state.shape[0] if state else None), (action.shape[0] if action else None)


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
    command_times_s: list[float] = field(default_factory=list)  # the robot's clock at each arm command sent

    def command_intervals(self) -> dict[str, float | None]:
        """The intervals between arm commands: median, p99 and max (seconds; None under two commands)."""
        gaps = np.diff(self.command_times_s)
        if not len(gaps):
            return {"command_interval_p50_s": None, "command_interval_p99_s": None, "command_interval_max_s": None}
        return {
            "command_interval_p50_s": round(float(np.median(gaps)), 4),
            "command_interval_p99_s": round(float(np.percentile(gaps, 99)), 4),
            "command_interval_max_s": round(float(gaps.max()), 4),
        }


def run_policy(
    robot,
    runner: LeRobotPolicyRunner,
    task: str,
    *,
    max_steps: int | None = None,
    duration_s: float | None = None,
    fps: int = CONTROL_FPS,
    should_stop: Callable[[dict[str, Any]], bool] | None = None,
    on_command: Callable[[], None] | None = None,
) -> PolicyRun:
    """Run the policy on a connected robot at `fps` until `max_steps`, `duration_s` or `should_stop`.

    Time is the robot's ``clock`` when it has one (the simulator's: ``send_action`` advances it by one
    period, so there is next to nothing to wait), else wall time. Periods end on a fixed schedule
    (start + k / fps), so waits do not accumulate drift; a period that ends later than its deadline
    counts as an overrun. Only the cameras the policy names in ``camera_keys`` are read (all when it names
    none: LeRobot's observation). ``on_command`` is called after each command is sent (the executor's command window).
    """
    if max_steps is None and duration_s is None and should_stop is None:
        raise ValueError("give max_steps, duration_s or should_stop, or the run never ends")
    if fps <= 0:
        raise ValueError(f"fps must be positive, got {fps}")
    clock = getattr(robot, "clock", None) or _WallClock()
    cameras = getattr(runner, "camera_keys", None)  # the cameras the policy looks at (None: all)
    period_s = 1.0 / fps
    run = PolicyRun()
    runner.reset()
    start = clock.now()
    deadline = start  # end of the current control period, on a fixed schedule (no drift)
    while max_steps is None or run.steps < max_steps:
        tick = clock.now()
        if duration_s is not None and tick - start >= duration_s - MIN_SLEEP_S:
            break
        observation = observe(robot, cameras)
        if should_stop is not None and should_stop(observation):
            run.stopped_early = True
            break
        robot.send_action(runner.step(observation, task))
        run.command_times_s.append(clock.now())
        if on_command is not None:
            on_command()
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
