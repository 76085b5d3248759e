"""The executor interface: loops at their own rates, lockstep (deterministic, on a clock that moves when slept)
and threaded (each loop in its own thread; a failing loop stops the executor and its error reaches the
mission's thread)."""

import threading
import time

import pytest

from anywherevla.robots.interface import WallClock
from anywherevla.runtime import LockstepExecutor, ThreadedExecutor, make_executor


class SteppedClock:
    """A clock that moves only when slept, in 2 ms steps (as the simulator's)."""

    def __init__(self):
        self.steps = 0

    def now(self) -> float:
        return self.steps * 0.002

    def sleep(self, duration_s: float) -> None:
        if duration_s > 0:
            self.steps += max(1, round(duration_s / 0.002))


def _lockstep_trace():
    clock = SteppedClock()
    executor = LockstepExecutor(clock)
    trace = []
    executor.add_loop("mapping", 0.1, lambda: trace.append(("mapping", round(clock.now(), 3))))
    executor.add_loop("control", 0.05, lambda: trace.append(("control", round(clock.now(), 3))))
    executor.start()
    for _ in range(5):
        executor.clock.sleep(0.1)
    return trace, executor, clock


def test_lockstep_runs_each_loop_at_its_rate_in_registration_order():
    trace, executor, clock = _lockstep_trace()
    assert clock.now() == pytest.approx(0.5)
    control = [t for name, t in trace if name == "control"]
    mapping = [t for name, t in trace if name == "mapping"]
    assert control == pytest.approx([0.05 * i for i in range(11)])
    assert mapping == pytest.approx([0.1 * i for i in range(6)])
    # at a shared due time, the loop registered first runs first
    assert trace[0] == ("mapping", 0.0) and trace[1] == ("control", 0.0)
    assert executor.stats()["control"]["ticks"] == 11 and executor.stats()["control"]["late_ticks"] == 0


def test_lockstep_is_deterministic():
    assert _lockstep_trace()[0] == _lockstep_trace()[0]


def test_a_wait_inside_a_lockstep_tick_only_moves_the_clock():
    clock = SteppedClock()
    executor = LockstepExecutor(clock)
    ticks = []

    def legacy():
        ticks.append(clock.now())
        executor.clock.sleep(0.01)

    executor.add_loop("legacy", 0.1, legacy)
    executor.start()
    executor.clock.sleep(0.25)
    assert len(ticks) == 3 and clock.now() == pytest.approx(0.25)


def test_threads_run_a_fast_loop_while_a_slow_one_blocks():
    executor = ThreadedExecutor(WallClock())
    fast, slow = [], []
    executor.add_loop("control", 0.02, lambda: fast.append(time.monotonic()))
    executor.add_loop("detection", 0.02, lambda: (slow.append(time.monotonic()), time.sleep(0.5)))
    with executor:
        executor.clock.sleep(0.6)
    # the slow loop ran once or twice; the fast one kept its rate meanwhile (generous: a loaded machine)
    assert 1 <= len(slow) <= 2
    assert len(fast) >= 10
    assert not any(t.name.startswith("loop-") for t in threading.enumerate())


def test_a_failing_loop_stops_the_executor_and_is_raised_in_the_waiting_thread():
    executor = ThreadedExecutor(WallClock())

    def broken():
        raise ValueError("scan malformed")

    executor.add_loop("mapping", 0.01, broken)
    executor.start()
    try:
        with pytest.raises(ValueError, match="scan malformed") as raised:
            executor.clock.sleep(2.0)
        assert "raised in the robot's 'mapping' loop" in raised.value.__notes__
    finally:
        executor.shutdown()


def test_bad_loops_and_names_are_refused():
    executor = make_executor("lockstep", SteppedClock())
    executor.add_loop("control", 0.05, lambda: None)
    with pytest.raises(ValueError, match="already registered"):
        executor.add_loop("control", 0.05, lambda: None)
    with pytest.raises(ValueError, match="period_s"):
        executor.add_loop("mapping", 0.0, lambda: None)
    with pytest.raises(ValueError, match="unknown executor 'ros'"):
        make_executor("ros", SteppedClock())


def test_threads_set_the_switch_interval_while_they_run():
    import sys

    before = sys.getswitchinterval()
    executor = ThreadedExecutor(WallClock(), switch_interval_s=0.002)
    executor.add_loop("control", 0.05, lambda: None)
    with executor:
        assert sys.getswitchinterval() == pytest.approx(0.002)
    assert sys.getswitchinterval() == pytest.approx(before)


def test_threads_freeze_what_is_alive_at_start_so_a_full_collection_does_not_walk_it():
    import gc

    loaded = [[i] for i in range(50_000)]  # what the stack holds once loaded (torch, LeRobot, Open3D)
    executor = ThreadedExecutor(WallClock(), freeze_gc=True)
    executor.add_loop("control", 0.05, lambda: None)
    with executor:
        assert gc.get_freeze_count() >= len(loaded)
        gc.collect()  # walks none of them
        assert gc.get_freeze_count() >= len(loaded)
    assert gc.get_freeze_count() == 0


def test_submit_runs_a_job_off_the_callers_thread_on_threads_and_at_once_in_lockstep():
    def slow():
        time.sleep(0.3)
        return threading.current_thread().name

    executor = ThreadedExecutor(WallClock())
    with executor:
        start = time.monotonic()
        future = executor.submit(slow)
        assert time.monotonic() - start < 0.05 and not future.done()  # the caller goes on
        assert future.result(timeout=2.0).startswith("executor-background")
    lockstep = LockstepExecutor(SteppedClock())
    with lockstep:
        future = lockstep.submit(lambda: threading.current_thread().name)
        assert future.done() and future.result() == threading.current_thread().name  # deterministic: inline
        failed = lockstep.submit(lambda: 1 / 0)
        assert failed.done() and isinstance(failed.exception(), ZeroDivisionError)


def test_freeze_heap_freezes_what_a_phase_finds_alive():
    import gc

    executor = ThreadedExecutor(WallClock(), freeze_gc=True)
    with executor:
        before = gc.get_freeze_count()
        built = [[i] for i in range(20_000)]  # what the mission built since the start (the map, the poses)
        executor.freeze_heap()
        assert gc.get_freeze_count() >= before + len(built)
    assert gc.get_freeze_count() == 0
    LockstepExecutor(SteppedClock()).freeze_heap()  # nothing to freeze there


def test_a_loop_between_commands_starts_its_ticks_just_after_the_holders_commands():
    """While a commander holds the window, each tick of a ``between_commands`` loop starts just after one of its
    commands (a tick whose C calls keep the interpreter lock then falls in the commander's slack); released,
    the loop keeps its own phase again."""
    executor = ThreadedExecutor(WallClock())
    events: list[tuple[str, float]] = []
    numbers = [float(i % 997) for i in range(60_000)]

    def mapping():
        events.append(("tick", time.monotonic()))
        sorted(numbers)  # one C call that keeps the interpreter lock

    executor.add_loop("mapping", 0.1, mapping, between_commands=True)
    window = executor.window
    with executor:
        window.hold()
        end = time.monotonic() + 1.5
        while time.monotonic() < end:  # a 15 Hz commander
            events.append(("command", time.monotonic()))
            window.commanded()
            executor.clock.sleep(1 / 15)
        window.release()
        held = len(events)
        executor.clock.sleep(0.35)
    after_command = []
    for i, (kind, t) in enumerate(events[:held]):
        if kind == "tick" and i > 0:
            last_command = max(s for k, s in events[:i] if k == "command")
            after_command.append(t - last_command)
    assert len(after_command) >= 8 and window.waits >= len(after_command)
    # at its own phase a tick would start anywhere in the 67 ms between two commands (median ~33 ms)
    assert sorted(after_command)[len(after_command) // 2] < 0.015, after_command
    assert window.missed == 0
    assert [k for k, _ in events[held:]].count("tick") >= 2  # released: ticks at the loop's own period
    assert executor.stats()["mapping"]["command_waits"] == window.waits
