"""The next action chunk computed while the current one executes: LeRobot's real-time chunking.

For a policy that supports it (SmolVLA, pi0: ``supports_rtc_inference``), :class:`RealTimeChunkingRunner`
puts LeRobot's own :class:`~lerobot.rollout.inference.rtc.RTCInferenceEngine` (its background inference
thread, :class:`~lerobot.policies.rtc.action_queue.ActionQueue` and the inpainting guidance of
``lerobot.policies.rtc``) behind the runner's ``reset()`` / ``step(observation, task)``: each control period
hands the engine the newest observation and takes the next queued action, so the arm is commanded at 15 Hz
however long the network takes. Until the first chunk is ready the arm holds its position.

It runs on the wall clock (the engine's thread), so it is the robot's: under the simulator's lockstep
executor the runner computes its chunks in turn, as before.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any


@dataclass
class RealTimeChunkingConfig:
    """LeRobot RTC's settings for the manipulate phase on the robot (units in the names)."""

    # Compute the next chunk while the current one executes, for a policy that supports it (on the robot)
    enabled: bool = True
    # Steps of the current chunk the next one is inpainted against (LeRobot RTC's execution_horizon)
    execution_horizon_steps: int = 10
    # Guidance toward the current chunk's remaining actions (LeRobot RTC's max_guidance_weight)
    max_guidance_weight: float = 10.0
    # A new chunk is started when no more than this many actions are left in the queue
    queue_threshold_steps: int = 30

    def __post_init__(self) -> None:
        for name in ("execution_horizon_steps", "queue_threshold_steps"):
            if getattr(self, name) < 1:
                raise ValueError(f"RealTimeChunkingConfig.{name} must be >= 1, got {getattr(self, name)!r}")
        if not self.max_guidance_weight > 0:
            raise ValueError(
                f"RealTimeChunkingConfig.max_guidance_weight must be > 0, got {self.max_guidance_weight!r}"
            )


def supports_real_time_chunking(runner) -> bool:
    from lerobot.rollout.inference.rtc import supports_rtc_inference

    return supports_rtc_inference(runner.policy)


def _check_against_the_chunk(config: RealTimeChunkingConfig, chunk_size: int | None) -> None:
    """Refuse settings that a policy with chunks of ``chunk_size`` actions cannot honour: an execution horizon
    longer than a chunk fails in the engine's thread at every chunk (the arm would hold for the whole phase),
    and a queue threshold of a chunk or more starts a new chunk at every step."""
    if chunk_size is None:
        return
    key = "policy.real_time_chunking"
    if config.execution_horizon_steps > chunk_size:
        raise ValueError(
            f"{key}.execution_horizon_steps is {config.execution_horizon_steps}, longer than the policy's chunk of "
            f"{chunk_size} actions; set it to at most {chunk_size}"
        )
    if config.queue_threshold_steps >= chunk_size:
        raise ValueError(
            f"{key}.queue_threshold_steps is {config.queue_threshold_steps}, not less than the policy's chunk of "
            f"{chunk_size} actions (a new chunk would start at every step); set it below {chunk_size}"
        )


class RealTimeChunkingRunner:
    """A :class:`~anywherevla.policies.runner.LeRobotPolicyRunner` whose chunks LeRobot's RTC engine computes
    in the background; ``close()`` stops the engine (``reset()`` too, for the next sub-task)."""

    def __init__(self, runner, fps: float, config: RealTimeChunkingConfig | None = None):
        if not supports_real_time_chunking(runner):
            raise ValueError(f"the policy {type(runner.policy).__name__} does not support real-time chunking")
        # LeRobot's engine is imported now, at load: imported at the phase's first step, its modules' objects
        # would be young, walked by every full collection of the garbage collector during the phase
        from lerobot.rollout.inference.rtc import RTCInferenceEngine

        self._engine_class = RTCInferenceEngine
        self.runner = runner
        self.fps = float(fps)
        self.config = config or RealTimeChunkingConfig()
        _check_against_the_chunk(self.config, getattr(runner.policy.config, "chunk_size", None))
        self._engine = None
        self._task: str | None = None
        self.last_step_s = 0.0
        self.held_steps = 0  # periods without a queued action yet: the arm held its position

    @property
    def camera_keys(self) -> list[str]:
        return self.runner.camera_keys

    def reset(self) -> None:
        self.close()
        self.runner.reset()

    def step(self, observation: dict[str, Any], task: str) -> dict[str, float]:
        import time

        start = time.perf_counter()
        if self._engine is None or task != self._task:
            self._start(task)
        self._engine.notify_observation(self.runner.resized(observation))
        action = self._engine.get_action(None)
        if action is None:
            self.held_steps += 1
            result = {key: float(observation[key]) for key in self.runner.action_keys}
        else:
            result = dict(zip(self.runner.action_keys, (float(v) for v in action.flatten().tolist()), strict=True))
        self.last_step_s = time.perf_counter() - start
        return result

    def _start(self, task: str) -> None:
        from lerobot.policies.rtc.configuration_rtc import RTCConfig

        self.close()
        runner, c = self.runner, self.config
        rtc = RTCConfig(
            enabled=True, execution_horizon=c.execution_horizon_steps, max_guidance_weight=c.max_guidance_weight
        )
        runner.policy.config.rtc_config = rtc
        runner.policy.init_rtc_processor()
        robot = SimpleNamespace(robot_type=runner.robot_type, action_features={k: float for k in runner.action_keys})
        self._engine = self._engine_class(
            policy=runner.policy,
            preprocessor=runner.preprocessor,
            postprocessor=runner.postprocessor,
            robot_wrapper=robot,
            rtc_config=rtc,
            hw_features=runner.dataset_features,
            task=task,
            fps=self.fps,
            device=str(runner.device),
            rtc_queue_threshold=c.queue_threshold_steps,
        )
        self._engine.start()
        self._engine.resume()
        self._task = task

    def close(self) -> None:
        if self._engine is not None:
            self._engine.stop()
            self._engine = None
            self._task = None
