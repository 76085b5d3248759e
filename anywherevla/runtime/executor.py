"""The executor: the robot side's loops, each at its own rate, behind one interface (ROS 2's executors).

A loop is a name, a period and a ``tick()`` that does one cycle of its work and returns (it never sleeps):
the controller's base command, the mapping of the new rotations, the detector's next frame. The mission's
own thread (the behaviour: navigation runs, exploration, approach) waits on the executor's clock,
``executor.clock.sleep(dt)``, and reads what the loops publish.

- :class:`LockstepExecutor` (the simulator's): one thread. ``clock.sleep(dt)`` advances the robot's clock
  to each loop's next due time in turn and runs the loop there, so every loop runs at its rate in simulated
  time, in an order fixed by time and registration: the same seed gives the same run.
- :class:`ThreadedExecutor` (the robot's): one thread per loop on the wall clock (ROS 2's multi-threaded
  executor, one callback group per loop), so a slow loop never delays another. A loop that raises stops
  the executor; its error (its own type, a note naming the loop) is raised again in the mission's thread at
  its next wait.

Both count each loop's ticks, late starts and longest tick (:class:`LoopStats`).

``submit(fn)`` runs a one-off job off the caller's thread and returns its ``Future`` (ROS 2's asynchronous
service call): on threads in the executor's background worker, so a loop with a deadline (the arm's) never
waits for a detection; in lockstep at once, in the caller's thread (the future is done when it returns), so a
run stays deterministic. ``freeze_heap()`` moves what is alive now to the garbage collector's permanent
generation where the executor froze it at start (a phase with a deadline begins with nothing old to walk).

A loop registered with ``between_commands=True`` (the mapping loop) starts its ticks just after a command of
the loop that holds the executor's :class:`CommandWindow` (the manipulate phase's 15 Hz arm loop), while
that loop runs: on threads, a C call that keeps Python's interpreter lock through a long computation
(KISS-ICP's registration keeps it for most of its time) then falls in the commander's slack instead of
across its next command.
"""

from __future__ import annotations

import gc
import logging
import math
import sys
import threading
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Protocol

logger = logging.getLogger(__name__)

# A loop due within this much of the clock's time is due now (a simulator's clock moves in whole physics
# steps, and a sleep of a rounding error would advance it by one).
DUE_TOLERANCE_S = 1e-6


@dataclass
class LoopStats:
    """What one loop did: ticks run, ticks that started later than a period after they were due, the
    longest tick (seconds on the executor's clock) and the total time spent in ticks."""

    ticks: int = 0
    late_ticks: int = 0
    max_tick_s: float = 0.0
    busy_s: float = 0.0

    def to_dict(self) -> dict:
        return {
            "ticks": self.ticks,
            "late_ticks": self.late_ticks,
            "max_tick_s": round(self.max_tick_s, 4),
            "busy_s": round(self.busy_s, 3),
        }


class CommandWindow:
    """A commanding loop's slack, for the loops registered ``between_commands``: while a commander holds it
    (``hold()`` ... ``release()``) and says after each command that it sent one (``commanded()``), ``wait()``
    returns just after the next command, or after ``max_wait_s`` if none comes; otherwise at once."""

    def __init__(self, max_wait_s: float = 0.1):
        self.max_wait_s = max_wait_s
        self._commanded = threading.Event()
        self.held = False
        self.waits = 0  # ticks that waited for a command
        self.missed = 0  # ... of which no command came within max_wait_s

    def hold(self) -> None:
        self._commanded.clear()
        self.held = True

    def release(self) -> None:
        self.held = False
        self._commanded.set()

    def commanded(self) -> None:
        self._commanded.set()

    def wait(self) -> None:
        if not self.held:
            return
        self._commanded.clear()
        self.waits += 1
        if not self._commanded.wait(self.max_wait_s):
            self.missed += 1


@dataclass
class Loop:
    """One periodic piece of work."""

    name: str
    period_s: float
    tick: Callable[[], None]
    order: int = 0  # registration order: ties at the same due time run in it
    between_commands: bool = False  # start each tick just after a command of the window's holder (threads)
    next_s: float = -math.inf  # when the next tick is due (the executor's clock)
    stats: LoopStats = field(default_factory=LoopStats)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.period_s) and self.period_s > 0):
            raise ValueError(
                f"loop {self.name!r}: period_s must be a positive number of seconds, got {self.period_s!r}"
            )


class Executor(Protocol):
    """What the mission and the loops' owners use; see the module docstring."""

    clock: ExecutorClock

    window: CommandWindow

    def add_loop(
        self, name: str, period_s: float, tick: Callable[[], None], between_commands: bool = False
    ) -> Loop: ...

    def start(self) -> None: ...

    def shutdown(self) -> None: ...

    def stats(self) -> dict[str, dict]: ...

    def submit(self, job: Callable[[], object]) -> Future: ...

    def freeze_heap(self) -> None: ...


class ExecutorClock:
    """The robot's clock as the mission's thread sees it: ``now()`` is the robot's; ``sleep()`` is where the
    executor runs (lockstep) or lets run (threads) the loops meanwhile."""

    def __init__(self, base, executor):
        self.base = base
        self._executor = executor

    def now(self) -> float:
        return self.base.now()

    def sleep(self, duration_s: float) -> None:
        self._executor.wait(duration_s)


class _ExecutorBase:
    def __init__(self, clock):
        """clock: the robot's (``now()``, ``sleep(dt)``): simulated time in the simulator, wall time on the
        robot."""
        self.base_clock = clock
        self.clock = ExecutorClock(clock, self)
        self.loops: list[Loop] = []
        self.running = False
        self.window = CommandWindow()

    def add_loop(self, name: str, period_s: float, tick: Callable[[], None], between_commands: bool = False) -> Loop:
        if any(loop.name == name for loop in self.loops):
            raise ValueError(f"a loop named {name!r} is already registered")
        loop = Loop(name, float(period_s), tick, order=len(self.loops), between_commands=between_commands)
        self.loops.append(loop)
        if self.running:
            self._started(loop)
        return loop

    def stats(self) -> dict[str, dict]:
        stats = {loop.name: loop.stats.to_dict() for loop in self.loops}
        for loop in self.loops:
            if loop.between_commands and self.window.waits:
                stats[loop.name].update(command_waits=self.window.waits, command_waits_missed=self.window.missed)
        return stats

    def _run_tick(self, loop: Loop, due_s: float) -> None:
        start = self.base_clock.now()
        if start - due_s > loop.period_s:
            loop.stats.late_ticks += 1
        loop.tick()
        took = self.base_clock.now() - start
        loop.stats.ticks += 1
        loop.stats.busy_s += took
        loop.stats.max_tick_s = max(loop.stats.max_tick_s, took)

    def _started(self, loop: Loop) -> None:
        loop.next_s = self.base_clock.now()

    def freeze_heap(self) -> None:
        """Nothing to freeze (only the threaded executor freezes the collector's heap)."""

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.shutdown()


class LockstepExecutor(_ExecutorBase):
    """Every loop in the caller's thread, at its rate on the robot's clock; deterministic."""

    def __init__(self, clock):
        super().__init__(clock)
        self._in_tick = False

    def start(self) -> None:
        self.running = True
        for loop in self.loops:
            self._started(loop)

    def shutdown(self) -> None:
        self.running = False

    def submit(self, job: Callable[[], object]) -> Future:
        """``job`` run now, in the caller's thread: the returned future is done."""
        future: Future = Future()
        try:
            future.set_result(job())
        except Exception as error:  # the caller sees it in future.result(), as on threads
            future.set_exception(error)
        return future

    def wait(self, duration_s: float) -> None:
        """Advance the clock by ``duration_s``, running each loop whenever it falls due on the way (ties in
        registration order). A wait inside a tick (a loop must not wait, but a legacy call may) only moves
        the clock."""
        base = self.base_clock
        if self._in_tick or not self.running:
            base.sleep(duration_s)
            return
        end = base.now() + max(0.0, duration_s)
        while self.loops:
            loop = min(self.loops, key=lambda candidate: (candidate.next_s, candidate.order))
            if loop.next_s > end + DUE_TOLERANCE_S:
                break
            gap = loop.next_s - base.now()
            if gap > DUE_TOLERANCE_S:
                base.sleep(gap)
            due = loop.next_s
            self._in_tick = True
            try:
                self._run_tick(loop, due)
            finally:
                self._in_tick = False
            # the next period from the due time (no drift); periods the clock has passed are skipped
            loop.next_s = due + loop.period_s
            now = base.now()
            if loop.next_s < now - DUE_TOLERANCE_S:
                loop.next_s += math.ceil((now - loop.next_s) / loop.period_s) * loop.period_s
        gap = end - base.now()
        if gap > DUE_TOLERANCE_S:
            base.sleep(gap)


class ThreadedExecutor(_ExecutorBase):
    """One daemon thread per loop, each at its period on the robot's (wall) clock. switch_interval_s: Python's
    thread switch interval while the executor runs (``sys.setswitchinterval``; None: left as it is).
    freeze_gc: at start, move every object alive to the garbage collector's permanent generation
    (``gc.freeze``; unfrozen at shutdown): a full collection walks every object the process holds, and one
    with PyTorch, LeRobot and Open3D loaded (about 580 000) stops every thread for about 0.4 s on a 2 GHz
    core; what the loops allocate later is still collected."""

    def __init__(self, clock, switch_interval_s: float | None = None, freeze_gc: bool = False):
        super().__init__(clock)
        self.switch_interval_s = switch_interval_s
        self.freeze_gc = freeze_gc
        self._saved_switch_interval_s: float | None = None
        self._stop = threading.Event()
        self._threads: dict[str, threading.Thread] = {}
        self._background: ThreadPoolExecutor | None = None
        self.error: BaseException | None = None
        self.failed_loop: str | None = None

    def start(self) -> None:
        self._stop.clear()
        self.running = True
        if self.switch_interval_s is not None:
            self._saved_switch_interval_s = sys.getswitchinterval()
            sys.setswitchinterval(self.switch_interval_s)
        if self.freeze_gc:
            gc.freeze()
        for loop in self.loops:
            self._started(loop)

    def submit(self, job: Callable[[], object]) -> Future:
        """``job`` run in the executor's background worker (one thread, jobs in order)."""
        if self._background is None:
            self._background = ThreadPoolExecutor(max_workers=1, thread_name_prefix="executor-background")
        return self._background.submit(job)

    def freeze_heap(self) -> None:
        """``gc.freeze()`` again, when the executor froze the heap at start."""
        if self.freeze_gc and self.running:
            gc.freeze()

    def _started(self, loop: Loop) -> None:
        super()._started(loop)
        thread = threading.Thread(target=self._spin, args=(loop,), name=f"loop-{loop.name}", daemon=True)
        self._threads[loop.name] = thread
        thread.start()

    def _spin(self, loop: Loop) -> None:
        clock = self.base_clock
        while not self._stop.is_set():
            due = loop.next_s
            try:
                if loop.between_commands:
                    self.window.wait()
                self._run_tick(loop, due)
            except BaseException as error:  # the mission's thread raises it again
                logger.exception("loop %r failed; stopping the executor", loop.name)
                self.error, self.failed_loop = error, loop.name
                self._stop.set()
                return
            loop.next_s = due + loop.period_s
            now = clock.now()
            if loop.next_s < now:  # overran: start the next period now, no backlog
                loop.next_s = now
            self._stop.wait(max(0.0, loop.next_s - now))

    def wait(self, duration_s: float) -> None:
        """Sleep on the robot's clock while the loops run; raises a loop's error (and the executor is stopped)."""
        self._raise_if_failed()
        if duration_s <= 0:
            return
        if not self.running:
            self.base_clock.sleep(duration_s)
            return
        self._stop.wait(duration_s)  # returns early when a loop fails
        self._raise_if_failed()

    def _raise_if_failed(self) -> None:
        """The failed loop's own error (its type kept: a part lost, an operator's stop), noting the loop."""
        error = self.error
        if error is not None:
            note = f"raised in the robot's {self.failed_loop!r} loop"
            if note not in getattr(error, "__notes__", ()):
                error.add_note(note)
            raise error

    def shutdown(self) -> None:
        self._stop.set()
        self.running = False
        current = threading.current_thread()
        for thread in self._threads.values():
            if thread is not current:
                thread.join(timeout=5.0)
        self._threads.clear()
        if self._background is not None:
            self._background.shutdown(wait=True, cancel_futures=True)
            self._background = None
        if self._saved_switch_interval_s is not None:
            sys.setswitchinterval(self._saved_switch_interval_s)
            self._saved_switch_interval_s = None
        if self.freeze_gc:
            gc.unfreeze()


EXECUTORS: dict[str, type] = {"lockstep": LockstepExecutor, "threads": ThreadedExecutor}


def make_executor(name: str, clock, **options):
    """The executor called ``name`` (:data:`EXECUTORS`) on ``clock``, with its own ``options``."""
    if name not in EXECUTORS:
        raise ValueError(f"unknown executor {name!r}; known: {', '.join(EXECUTORS)}")
    return EXECUTORS[name](clock, **options)
