"""``anywherevla run --robot ROBOT.yaml``: the mission on the real HermesBot, the same command as in simulation.

The robot is the one the file describes (:class:`~anywherevla.robots.hermesbot.HermesBotConfig`), driven
through its own drivers; the pose is KISS-ICP on the VLP-16 guided by the wheel odometry, the detector is
chosen by name and the policy is the scripted grasp or a LeRobot checkpoint. Nothing here reads a
simulator: the verdict in ``report.json`` is the robot's own.

Before anything moves, every part is connected and read once (:func:`connect_and_check`); a part that does
not answer within ``connect_deadline_s`` ends the command with exit 2, naming it. While the mission runs:

- SIGINT (Ctrl-C) or SIGTERM stops the wheels at once, from a thread of its own, whatever the mission is
  doing (:class:`SafetyGuard`); then the arm is stowed and every part let go. An exception does the same.
- Space pauses (the base held at zero, no arm command sent) and resumes; ``q`` ends the mission
  (:class:`KeyReader`, when the terminal is a TTY).
- ``--max-speed`` lowers the base driver's and the navigator's speed limits (:func:`cap_speed`).
- A killed process sends nothing more: the motor controllers' own command timeout stops the wheels.

Exit codes: 0 the robot judged the task done, 1 not done, 2 bad input, 128 + the signal's number when a
signal ended it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import math
import os
import select
import signal
import socket
import sys
import termios
import threading
import time
import tty
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from anywherevla.mission.mission import Mission, MissionConfig

logger = logging.getLogger(__name__)

EXIT_DONE, EXIT_NOT_DONE, EXIT_BAD_INPUT = 0, 1, 2
OPEN_VOCABULARY_DETECTORS = ("owlv2", "grounding_dino")


@dataclass
class DeployConfig:
    # Every part must have connected and given one reading within this long of the command's start (seconds).
    connect_deadline_s: float = 10.0
    # Tries at connecting every part, while they fit in the deadline.
    connect_attempts: int = 2
    # A connected sensor's first reading may take this long (a VLP-16 turns in 0.1 s, a RealSense streams
    # within about a second of starting); within the deadline either way (seconds).
    first_reading_s: float = 2.0
    # Between two tries at a first LiDAR rotation or camera frame (seconds).
    first_reading_retry_s: float = 0.05
    # A part that falls silent during the mission is waited for this long, the base held still (seconds).
    outage_s: float = 5.0
    # How often the key reader looks at the terminal (seconds).
    key_poll_s: float = 0.05


class BadInput(Exception):
    """Input that cannot work (a config, a checkpoint, missing weights, a part that does not answer): exit 2."""


class StopRequested(BaseException):
    """The operator asked the mission to end (``q``); not an Exception, so no phase mistakes it for a failure."""


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived; the wheels were stopped when it did."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


# ----- command line ----------------------------------------------------------------------------------
def add_robot_arguments(parser: argparse.ArgumentParser, where=None) -> None:
    """The ``run`` command's robot options; ``--robot`` goes into ``where`` (a group exclusive with --world)."""
    (where or parser).add_argument(
        "--robot", default=None, metavar="ROBOT.yaml", help="run on the robot this file describes, not in simulation"
    )
    parser.add_argument(
        "--detector",
        default="owlv2",
        help="on the robot: detector by name, owlv2 (default), grounding_dino or a registered plug-in",
    )
    parser.add_argument("--detector-model", default=None, help="on the robot: the detector's hub id or model folder")
    parser.add_argument(
        "--max-speed", type=_positive_speed, default=None, metavar="MPS", help="on the robot: cap on the base's speed"
    )
    parser.add_argument(
        "--check", action="store_true", help="on the robot: read every sensor once, print it, move nothing"
    )


def _positive_speed(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a speed in m/s, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive speed in m/s, got {text}")
    return value


def run_on_robot(args, deploy: DeployConfig | None = None) -> int:
    """The ``run --robot`` command (or ``--check``); returns the exit code.

    The order is that of what a user can fix: the files (robot description, command, checkpoint folder),
    then the robot's parts (connected and read, nothing moving, within ``connect_deadline_s``), then the
    detector's weights and the policy (loaded while the robot stands still).
    """
    from anywherevla.config import ConfigError, command_settings
    from anywherevla.mission.session import build_mission

    started = time.monotonic()
    try:
        config = load_robot_config(args.robot, need_mission=not args.check)
        try:
            settings = command_settings(
                getattr(args, "config", None),
                getattr(args, "radius", None),
                getattr(args, "policy", None),
                getattr(args, "pose_source", None),
            )
        except ConfigError as err:
            raise BadInput(f"bad setting: {err}") from err
        deploy = deploy or settings.deploy
        if args.max_speed is not None:
            cap_speed(config, settings.mission, args.max_speed)
        if not args.check:
            if args.instruction is not None:
                parse_command(args.instruction)  # a command that cannot be understood is refused before connecting
            _pose_source(settings.localization.source)
            _check_policy(settings.policy.path)
        robot = _make_robot(config)
    except BadInput as err:
        print(f"anywherevla: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    halt, resume = (robot.base.halt, robot.base.resume) if robot.base is not None else (_nothing, _nothing)
    controls = OperatorControls(halt, resume)
    with SafetyGuard(controls.halt_now):
        try:
            readings = connect_and_check(robot, deploy, started)
            failed = [r for r in readings if not r.ok]
            if args.check:
                print_readings(readings)
                if failed:
                    print(f"anywherevla: did not answer: {', '.join(r.part for r in failed)}", file=sys.stderr)
                return EXIT_BAD_INPUT if failed else EXIT_DONE
            if failed:
                raise BadInput(failed[0].as_error())
            proxy = OperatorRobot(robot, controls, deploy.outage_s)
            detector = load_detector(args.detector, args.detector_model)
            factory = _policy_factory(settings.policy, proxy, detector)
            mission = build_mission(proxy, detector, settings, policy_factory=factory)
            return _run_commands(args, config, mission, controls)
        except BadInput as err:
            print(f"anywherevla: {err}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except Interrupted as signal_:
            return 128 + signal_.signum
        finally:
            controls.halt_now()
            _release(robot)


def _nothing() -> None:
    return None


# ----- the robot, its parts and the first readings ----------------------------------------------------
def load_robot_config(path: str, need_mission: bool = True):
    """The robot description at ``path``; a BadInput naming the key when it is wrong."""
    import draccus
    import yaml

    from anywherevla.robots.hermesbot import HermesBotConfig

    if not Path(path).is_file():
        raise BadInput(f"--robot {path}: no such file (a robot description such as configs/hermesbot.yaml)")
    try:
        config = HermesBotConfig.from_yaml(path)
    except yaml.YAMLError as err:
        raise BadInput(f"--robot {path} is not valid YAML: {err}") from err
    except (draccus.utils.DraccusException, ValueError, TypeError) as err:
        causes = []
        cause = err.__cause__ or err.__context__
        while cause is not None and len(causes) < 3:
            causes.append(str(cause))
            cause = cause.__cause__ or cause.__context__
        detail = "".join(f" ({c})" for c in causes if c and c not in str(err))
        raise BadInput(f"--robot {path}: bad robot description: {err}{detail}") from err
    if need_mission:
        missing = [key for key in ("base", "lidar", "nav_camera") if getattr(config, key) is None]
        if missing:
            raise BadInput(
                f"--robot {path}: the mission needs robot.{missing[0]} (the base drives, the LiDAR localises, "
                "the navigation camera maps and detects)"
            )
    return config


def cap_speed(robot_config, mission_config: MissionConfig, max_speed_mps: float) -> None:
    """Lower the base driver's and the navigator's linear speed limits to ``max_speed_mps``, and their angular
    limits in the same proportion (a turn is as much slower as a straight line); limits already below stay."""
    base = robot_config.base
    if base is not None:
        ratio = min(1.0, max_speed_mps / base.max_linear_speed_mps)
        robot_config.base = dataclasses.replace(
            base,
            max_linear_speed_mps=base.max_linear_speed_mps * ratio,
            max_angular_speed_radps=base.max_angular_speed_radps * ratio,
        )
    nav = mission_config.navigator
    f = nav.follower
    ratio = min(1.0, max_speed_mps / f.max_linear_speed_mps)
    top, turn = f.max_linear_speed_mps * ratio, f.max_angular_speed_radps * ratio
    nav.follower = dataclasses.replace(
        f,
        max_linear_speed_mps=top,
        max_angular_speed_radps=turn,
        min_linear_speed_mps=min(f.min_linear_speed_mps, top),
        tight_speed_mps=min(f.tight_speed_mps, top),
        min_rotation_speed_radps=min(f.min_rotation_speed_radps, turn),
    )
    nav.recovery.backoff_speed_mps = min(nav.recovery.backoff_speed_mps, top)
    nav.recovery.spin_speed_radps = min(nav.recovery.spin_speed_radps, turn)
    nav.timed_keep_out.speed_mps = min(nav.timed_keep_out.speed_mps, top)
    nav.timed_keep_out.turn_speed_radps = min(nav.timed_keep_out.turn_speed_radps, turn)


def parse_command(text: str):
    from anywherevla.task import TaskParseError, parse_instruction

    try:
        return parse_instruction(text)
    except TaskParseError as err:
        raise BadInput(str(err)) from err


def _pose_source(name: str) -> str:
    from anywherevla.navigation.localization import POSE_SOURCE_PLUGINS, LocalizationConfig, available_pose_sources

    robot_source = LocalizationConfig().source
    if name in POSE_SOURCE_PLUGINS:
        raise BadInput(f"--pose-source {name} needs the simulator; on the robot use {robot_source}")
    if name not in available_pose_sources():
        raise BadInput(f"unknown --pose-source {name!r}; on the robot: {robot_source}")
    return name


def load_detector(name: str, model: str | None = None):
    """The detector by name; for OWLv2 and Grounding DINO the weights must be a local folder or in the local
    Hugging Face cache (a mission never waits on a download), else a BadInput saying how to fetch them."""
    from anywherevla.perception.detectors import available_detectors, default_model, make_detector

    kwargs = {}
    if name in OPEN_VOCABULARY_DETECTORS:
        model = model or default_model(name)
        if not Path(model).expanduser().is_dir() and not _in_hub_cache(model):
            raise BadInput(
                f"the {name} detector's weights '{model}' are neither a model folder nor in the local Hugging Face "
                f"cache ({_hub_cache()}); fetch them once with `huggingface-cli download {model}`"
            )
        kwargs = {"model_id_or_path": model, "local_files_only": True}
    elif model is not None:
        kwargs = {"model_id_or_path": model}
    if name not in available_detectors():
        raise BadInput(f"unknown --detector {name!r}; available: {', '.join(available_detectors())}")
    try:
        return make_detector(name, **kwargs)
    except (OSError, ValueError, TypeError) as err:
        raise BadInput(f"--detector {name}: {err}") from err


def _hub_cache() -> str:
    from huggingface_hub import constants

    return constants.HF_HUB_CACHE


def _in_hub_cache(repo_id: str) -> bool:
    from huggingface_hub import try_to_load_from_cache

    try:
        found = try_to_load_from_cache(repo_id, "config.json", cache_dir=_hub_cache())
    except ValueError:  # not a repo id at all
        return False
    return isinstance(found, str)


def _check_policy(policy: str) -> None:
    from anywherevla.mission.session import check_policy

    try:
        check_policy(policy)
    except FileNotFoundError as err:
        raise BadInput(str(err)) from err


def _policy_factory(policy, robot, detector):
    from anywherevla.mission.session import make_policy_factory

    try:
        return make_policy_factory(policy, robot, detector)
    except (OSError, ValueError) as err:
        raise BadInput(str(err)) from err


def _make_robot(config):
    from anywherevla.robots.hermesbot import HermesBot

    return HermesBot(config)


@dataclass
class Reading:
    """One part's first reading (or why there was none)."""

    part: str
    address: str
    ok: bool
    text: str

    def as_error(self) -> str:
        return f"the {self.part} ({self.address}) did not answer: {self.text}"


def connect_and_check(robot, deploy: DeployConfig, started_s: float | None = None) -> list[Reading]:
    """Connect every part (nothing moves: the wheels are at rest, the arm holds where it is) and read each
    once, within ``connect_deadline_s``. A part that cannot be connected is a BadInput naming it; the readings
    say which of the connected parts gave nothing in time."""
    from anywherevla.robots.hermesbot.hermesbot import PartNotAnswering

    deadline = (time.monotonic() if started_s is None else started_s) + deploy.connect_deadline_s
    for attempt in range(1, deploy.connect_attempts + 1):
        tried = time.monotonic()
        try:
            robot.connect(calibrate=False)  # never asks on the terminal; a mismatch is reported below
            break
        except PartNotAnswering as err:
            # another try only when it fits in the deadline (a reply lost on a busy bus is no missing part)
            if attempt == deploy.connect_attempts or 2 * time.monotonic() - tried > deadline:
                raise BadInput(str(err)) from err
            logger.warning("%s; trying again", err)
    try:
        if not robot.arm.calibration:
            raise BadInput(
                f"the arm has no calibration file {robot.arm.calibration_fpath}; calibrate it once with "
                f"`lerobot-calibrate --robot.type=hermesbot --robot.id={robot.config.id} "
                f"--robot.port={robot.config.port}`"
            )
        if not robot.is_calibrated:
            raise BadInput(
                f"the arm's servos hold another calibration than {robot.arm.calibration_fpath}; calibrate again "
                f"with `lerobot-calibrate --robot.type=hermesbot --robot.id={robot.config.id}`"
            )
        return read_every_sensor(robot, deadline, deploy.first_reading_s, deploy.first_reading_retry_s)
    except BaseException:
        _release(robot)
        raise


def read_every_sensor(robot, deadline_s: float, wait_s: float, retry_s: float) -> list[Reading]:
    """Arm joints, base odometry, one LiDAR rotation, one frame of each camera and the navigation depth; each
    part is given ``wait_s`` for its first reading, all of them together until ``deadline_s``."""
    parts = robot.parts()
    readings = []

    def first(part: str, read: Callable[[], str]) -> None:
        error = "no reading"
        give_up = min(deadline_s, time.monotonic() + wait_s)
        while True:
            try:
                readings.append(Reading(part, parts[part], True, read()))
                return
            except (TimeoutError, ConnectionError, OSError, RuntimeError) as err:
                error = str(err) or type(err).__name__
            if time.monotonic() + retry_s > give_up:
                readings.append(Reading(part, parts[part], False, f"{error} (no reading in time)"))
                return
            time.sleep(retry_s)

    def arm() -> str:
        joints = robot.arm.get_observation()
        return "joints " + ", ".join(f"{k.removesuffix('.pos')} {v:.1f}" for k, v in joints.items())

    def base() -> str:
        if not robot.base.link_ok:
            raise ConnectionError("the controllers stopped answering")
        pose, (v, _w) = robot.read_pose(), robot.base.measured_velocity
        return f"odometry x {pose.x:.3f} m, y {pose.y:.3f} m, yaw {math.degrees(pose.yaw):.1f} deg; v {v:.2f} m/s"

    def lidar() -> str:
        scan = robot.lidar.read_scan(timeout_s=retry_s)
        return f"one rotation, {len(scan)} points"

    def camera(cam) -> Callable[[], str]:
        return lambda: "frame " + "x".join(map(str, np.asarray(cam.read_latest()).shape))

    def nav() -> str:
        frame = robot.read_nav_camera()
        valid = float(np.count_nonzero(frame.depth_m > 0)) / max(frame.depth_m.size, 1)
        return f"frame {'x'.join(map(str, frame.rgb.shape))}, depth valid {100 * valid:.0f} %"

    first("arm", arm)
    if robot.base is not None:
        first("base", base)
    if robot.lidar is not None:
        first("LiDAR", lidar)
    for name, cam in robot.cameras.items():
        first(f"camera {name}", camera(cam))
    if robot.nav_camera is not None:
        first("navigation camera", nav)
    return readings


def print_readings(readings: list[Reading]) -> None:
    width = max(len(r.part) for r in readings)
    for r in readings:
        print(f"{r.part:<{width}}  {'ok ' if r.ok else 'NO '} {r.address}: {r.text}")


def _release(robot) -> None:
    """Wheels stopped, then every part let go (torque off); never raises."""
    if robot.is_connected:
        robot.disconnect()


# ----- the operator: signals, keys, pause ------------------------------------------------------------
class SafetyGuard:
    """Stops the wheels the moment SIGINT or SIGTERM arrives, then raises :class:`Interrupted` in the main
    thread so the mission unwinds (its ``finally`` blocks, the arm stowed, the parts let go).

    Python runs a signal handler only between the main thread's bytecodes, which can be late while it is in
    a long native call (a registration, a network's forward pass); the wake-up file descriptor is written by
    the process's own C handler at once, and a thread waiting on it calls ``halt`` then.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, halt: Callable[[], None]):
        self.halt = halt
        self.received: int | None = None
        self._thread: threading.Thread | None = None

    def __enter__(self) -> SafetyGuard:
        self._read, self._write = socket.socketpair()
        self._write.setblocking(False)
        self._old_wakeup = signal.set_wakeup_fd(self._write.fileno(), warn_on_full_buffer=False)
        self._old_handlers = {s: signal.signal(s, self._raise) for s in self.SIGNALS}
        self._thread = threading.Thread(target=self._watch, name="safety-guard", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        for s, handler in self._old_handlers.items():
            signal.signal(s, handler)
        signal.set_wakeup_fd(self._old_wakeup)
        self._write.close()  # the watching thread reads the end of the stream and returns
        self._thread.join(1.0)
        self._read.close()

    def _watch(self) -> None:
        while True:
            try:
                data = self._read.recv(64)
            except OSError:
                return
            if not data:
                return
            if any(b in (int(s) for s in self.SIGNALS) for b in data):
                try:
                    self.halt()
                except Exception as err:  # the stop is tried again in the main thread's unwinding
                    logger.error("could not stop the wheels on a signal: %s", err)

    def _raise(self, signum, _frame) -> None:
        self.received = signum
        raise Interrupted(signum)


class OperatorControls:
    """Pause and stop, asked for from the terminal (or any thread): what they do to the robot."""

    def __init__(self, halt: Callable[[], None], resume: Callable[[], None]):
        self._halt, self._resume = halt, resume
        self._changed = threading.Condition()
        self.paused = False
        self.stop_requested = False
        self.finished = False
        self._outages: set[str] = set()

    def halt_now(self) -> None:
        """Wheels at zero, and held there until a resume."""
        self._halt()

    def outage(self, part: str) -> None:
        """A part is silent: the base holds still until it answers again."""
        with self._changed:
            self._outages.add(part)
            self._halt()

    def outage_over(self, part: str) -> None:
        with self._changed:
            self._outages.discard(part)
            if not (self._outages or self.paused or self.stop_requested or self.finished):
                self._resume()

    def toggle_pause(self) -> None:
        with self._changed:
            self.paused = not self.paused
            if self.paused:
                self._halt()  # at the key press, not at the mission's next command
            self._changed.notify_all()
        print(
            "\npaused: the base holds still; space resumes, q stops" if self.paused else "\nresumed",
            file=sys.stderr,
            flush=True,
        )

    def request_stop(self) -> None:
        with self._changed:
            self.stop_requested = True
            self._halt()
            self._changed.notify_all()

    def finish(self) -> None:
        """The mission is over: commands pass again (to stow the arm), the wheels stay held at zero."""
        with self._changed:
            self.finished = True
            self._changed.notify_all()

    def before_motion(self) -> None:
        """Called before every command that moves the robot: waits while paused, raises on a stop."""
        with self._changed:
            if self.finished:
                return
            was_paused = self.paused
            while self.paused and not self.stop_requested:
                self._changed.wait()
            if self.stop_requested:
                raise StopRequested("stopped by the operator")
            if was_paused:
                self._resume()


class PartLost(ConnectionError):
    """A part stayed silent longer than the mission waits for it (``outage_s``): the mission ends, saying so."""


class OperatorRobot:
    """The robot as the mission sees it: every motion command passes the operator's controls first, and a
    part that falls silent for a moment (a LiDAR rotation that does not come, a servo that does not answer,
    the base's serial link gone) is waited for with the base held at zero, up to ``outage_s``; then the
    mission goes on, or ends with :class:`PartLost` naming the part. The base's own watchdog makes sure no
    command older than its timeout reaches the wheels after such a gap."""

    def __init__(self, robot, controls: OperatorControls, outage_s: float = 5.0, retry_s: float = 0.05):
        self._robot = robot
        self._controls = controls
        self.outage_s, self.retry_s = outage_s, retry_s
        self.outages: list[tuple[str, float]] = []  # (part, seconds silent) of every outage ridden out

    def __getattr__(self, name):
        return getattr(self._robot, name)

    def send_action(self, action):
        self._controls.before_motion()
        if any(k in action for k in ("x.vel", "theta.vel")):
            self._wait_for_base_link()
        return self._ride_out("arm", lambda: self._robot.send_action(action))

    def send_base_velocity(self, v_mps: float, w_radps: float) -> None:
        self._controls.before_motion()
        self._wait_for_base_link()
        self._robot.send_base_velocity(v_mps, w_radps)

    def get_observation(self):
        return self._ride_out("arm", self._robot.get_observation)

    def read_scan(self):
        return self._ride_out("LiDAR", self._robot.read_scan)

    def read_nav_camera(self):
        return self._ride_out("navigation camera", self._robot.read_nav_camera)

    def _wait_for_base_link(self) -> None:
        base = self._robot.base

        def link():
            if not base.link_ok:
                raise ConnectionError("the motor controllers do not answer")

        self._ride_out("base", link)

    def _ride_out(self, part: str, call: Callable):
        silent_since = None
        while True:
            try:
                value = call()
            except (TimeoutError, ConnectionError) as err:
                now = time.monotonic()
                if silent_since is None:
                    silent_since = now
                    logger.info("the %s does not answer (%s); the base holds still while waiting", part, err)
                    self._controls.outage(part)
                if now - silent_since > self.outage_s:
                    raise PartLost(f"the {part} has not answered for {self.outage_s:g} s: {err}") from err
                time.sleep(self.retry_s)
                continue
            if silent_since is not None:
                silent_s = time.monotonic() - silent_since
                self.outages.append((part, round(silent_s, 2)))
                level = logging.WARNING if silent_s >= self.outage_s / 5 else logging.INFO
                logger.log(level, "the %s answers again after %.1f s; going on", part, silent_s)
                self._controls.outage_over(part)
            return value


class KeyReader:
    """Reads single keys from a terminal without waiting for Enter: space pauses or resumes, ``q`` stops.

    Only for a TTY (the terminal is put in cbreak mode while reading, so Ctrl-C still sends SIGINT, and put
    back after); with a pipe or a file as input it does nothing, and the keys a pipe carries are commands.
    """

    def __init__(self, fd: int, controls: OperatorControls, poll_s: float = 0.05):
        self.fd, self.controls, self.poll_s = fd, controls, poll_s
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._saved = None

    def __enter__(self) -> KeyReader:
        if self.fd < 0 or not os.isatty(self.fd):
            return self
        self._saved = termios.tcgetattr(self.fd)
        tty.setcbreak(self.fd)
        self._thread = threading.Thread(target=self._read_keys, name="key-reader", daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(1.0)
        if self._saved is not None:
            termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)

    def _read_keys(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self.fd], [], [], self.poll_s)
            if not ready:
                continue
            try:
                key = os.read(self.fd, 1)
            except OSError:
                return
            if key == b" ":
                self.controls.toggle_pause()
            elif key in (b"q", b"Q"):
                self.controls.request_stop()


# ----- commands ---------------------------------------------------------------------------------------
def _commands(args) -> Iterator[tuple[str, object]]:
    """(out folder name, task graph): the one instruction, or those typed one after another."""
    if args.instruction is not None:
        yield "", parse_command(args.instruction)
        return
    count = 0
    while True:
        print("command (an empty line ends): ", end="", file=sys.stderr, flush=True)
        line = sys.stdin.readline()
        if not line.strip():
            return
        try:
            graph = parse_command(line.strip())
        except BadInput as err:
            print(f"anywherevla: {err}", file=sys.stderr)
            continue
        count += 1
        yield f"command_{count}", graph


def _run_commands(args, config, mission: Mission, controls: OperatorControls) -> int:
    from anywherevla.mission.progress import ProgressDisplay
    from anywherevla.mission.report import mission_record
    from anywherevla.mission.session import write_mission_outputs

    out = Path(args.out)
    title = f"hermesbot {config.id}"
    results = []
    for folder, graph in _commands(args):
        progress = ProgressDisplay(title, enabled=not args.quiet)
        mission.on_tick = progress
        ended = None
        wall = time.perf_counter()
        try:
            with progress, KeyReader(_stdin_fd(), controls):
                report = mission.run(graph)
        except StopRequested as err:
            ended, code = str(err), EXIT_NOT_DONE
        except Interrupted as err:
            ended, code = f"interrupted by {err}", 128 + err.signum
        except PartLost as err:
            ended, code = str(err), EXIT_NOT_DONE
        except Exception as err:
            logger.exception("the mission stopped on an error")
            ended, code = f"error: {type(err).__name__}: {err}", EXIT_NOT_DONE
        wall = time.perf_counter() - wall
        if ended is not None:
            controls.finish()
            _stow(mission)
            report = _report_so_far(mission, graph)
        record = mission_record(graph, report, mission.config.explorer.frontier.exploration_radius_m, wall)
        record["robot"] = str(args.robot)
        record["outages"] = [{"part": part, "silent_s": silent_s} for part, silent_s in mission.robot.outages]
        mission.robot.outages.clear()
        if ended is not None:
            record.update(success=False, robot_success=False, failure=ended)
        write_mission_outputs(out / folder, record, mission, f"{title}: {graph.instruction}")
        summary = {k: record[k] for k in ("success", "time_s", "wall_s", "failure")}
        print(json.dumps(summary))
        print(f"wrote {out / folder / 'report.json'} and {out / folder / 'map.png'}", file=sys.stderr)
        if ended is not None:
            return code
        results.append(record["success"])
    return EXIT_DONE if results and all(results) else EXIT_NOT_DONE


def _stdin_fd() -> int:
    """The terminal's file descriptor for the key reader; -1 (no keys) when standard input is no file."""
    try:
        return sys.stdin.fileno()
    except (AttributeError, OSError, ValueError):
        return -1


def _report_so_far(mission: Mission, graph):
    """The report of a mission that was ended early: its phases until then."""
    from anywherevla.mission.report import MissionReport
    from anywherevla.robots.interface import Pose2D

    now = mission.robot.clock.now()
    report = mission.report or MissionReport(graph.to_dict(), start_pose=Pose2D(0.0, 0.0, 0.0), start_time_s=now)
    return report.finish(now)


def _stow(mission: Mission) -> None:
    """Fold the arm for driving when it can still be commanded (the base stays held at zero); a second
    signal or a dead bus ends the attempt, and the parts are let go anyway."""
    try:
        mission._stow()
    except (Exception, KeyboardInterrupt) as err:
        logger.warning("could not stow the arm: %s", err)
