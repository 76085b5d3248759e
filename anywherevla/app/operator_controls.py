"""The operator's hold on the robot during a mission: signals stop the wheels at once, keys pause and end it,
and a part that falls silent for a moment is waited for with the base held still."""

from __future__ import annotations

import logging
import os
import select
import signal
import socket
import sys
import termios
import threading
import time
import tty
from collections.abc import Callable

from anywherevla.robots.interface import SensorNotReady, observe

logger = logging.getLogger(__name__)


class StopRequested(BaseException):
    """The operator asked the mission to end (``q``); not an Exception, so no phase mistakes it for a failure."""


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived; the wheels were stopped when it did."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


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

    def __init__(
        self, robot, controls: OperatorControls, outage_s: float = 5.0, retry_s: float = 0.05, stale_scan_s: float = 0.5
    ):
        """stale_scan_s: a LiDAR whose newest rotation is older than this (seconds) counts as silent."""
        self._robot = robot
        self._controls = controls
        self.outage_s, self.retry_s, self.stale_scan_s = outage_s, retry_s, stale_scan_s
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

    def get_observation(self, cameras=None):
        return self._ride_out("arm", lambda: observe(self._robot, cameras))

    def read_scan(self):
        return self._ride_out("LiDAR", self._fresh_scan)

    def read_scans(self, after_seq: int):
        def fresh_scans():
            self._fresh_scan()
            return self._robot.read_scans(after_seq)

        return self._ride_out("LiDAR", fresh_scans)

    def _fresh_scan(self):
        """The newest rotation; TimeoutError (silent) when there is none yet or it is older than ``stale_scan_s``."""
        try:
            scan = self._robot.read_scan()
        except SensorNotReady as err:
            raise TimeoutError(str(err)) from err
        age_s = self._robot.clock.now() - scan.stamp_s
        if age_s > self.stale_scan_s:
            raise TimeoutError(f"the newest VLP-16 rotation is {age_s:.2f} s old")
        return scan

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

    def __init__(self, fd: int, controls: OperatorControls, poll_s: float):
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
