"""`anywherevla eval`: the paper's trials in the simulator, many seeded episodes per exploration radius.

Plan. For every radius R_e and every episode index i = 0 .. N-1 the episode uses seed S + i (the same seeds
at every radius; the seed places the objects at random within R_e of the start and drives every noise
source) and the command ``INSTRUCTION_VARIANTS[i % len(INSTRUCTION_VARIANTS)]``, phrasings that all parse
to the paper's task. Episodes run in worker processes started with the ``spawn`` method (MuJoCo's EGL
context and torch do not survive ``fork``), one fresh simulated session per episode, their output sent to
``DIR/logs/``. The parent appends each finished report to ``DIR/episodes.jsonl`` at once, so an interrupted
run loses only the episodes in flight: started again with the same ``--out``, it skips every
(world, radius, seed) already recorded. An episode that exceeds the wall-clock timeout, raises, or whose
process dies is recorded as failed with its reason, never as a crashed run.

Results. ``summarize`` gives the overall and per-module success rates (the definitions are
:data:`anywherevla.eval.episode.MODULE_DEFINITIONS` and :data:`OVERALL_DEFINITION`) and the simulated episode
time per radius; ``write_markdown`` puts them beside the paper's real-robot numbers and ``plot_time_vs_radius``
draws the paper's figure of episode time against radius.
"""

from __future__ import annotations

import json
import math
import os
import time
import traceback
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path

INSTRUCTION_VARIANTS = (
    "Pick up the bottle and place it in the blue box. And bring the bottle to me.",
    "put the bottle into the blue box and bring it back",
    "grab the bottle, drop it in the blue box, then come back to me",
    "Pick up the bottle, put it in the blue box and bring it to me.",
)
DEFAULT_RADII_M = (2.5, 5.0, 7.5, 10.0)
DEFAULT_TIMEOUT_S = 1800.0
MODULES = ("slam", "exploration", "navigation", "detection", "manipulation")
MODULE_TITLES = {
    "slam": "SLAM",
    "exploration": "exploration",
    "navigation": "navigation",
    "detection": "detection",
    "manipulation": "manipulation (VLA)",
}
OVERALL_DEFINITION = (
    "the whole task: the object ended inside the blue box and the robot came back to within 0.5 m "
    "of where the command was given"
)
# The paper's real-robot results (50 trials), the reference these runs are put beside.
PAPER_MODULE_SR = {"slam": 1.00, "exploration": 0.75, "navigation": 0.90, "detection": 0.85, "manipulation": 0.80}
PAPER_OVERALL_SR = 0.46
PAPER_TIME = {"5": "< 133 s mean", "10": "< 10 min"}
PAPER_TIME_S = {5.0: 133.0, 10.0: 600.0}

EPISODES_FILE, SUMMARY_JSON, SUMMARY_MD, FIGURE = "episodes.jsonl", "summary.json", "summary.md", "time_vs_radius.png"


# ----- the plan -------------------------------------------------------------------------------------------
def radius_label(radius_m: float) -> str:
    """The key of a radius in summaries: 2.5 -> "2.5", 5.0 -> "5"."""
    return f"{float(radius_m):g}"


def episode_key(world: str, radius_m: float, seed: int) -> tuple[str, str, int]:
    return (str(world), radius_label(radius_m), int(seed))


def record_key(record: dict) -> tuple[str, str, int]:
    return episode_key(record["world"], record["radius_m"], record["seed"])


@dataclass(frozen=True)
class EpisodeSpec:
    """One planned episode."""

    world: str
    radius_m: float
    seed: int
    episode: int
    instruction: str
    policy: str = "scripted"
    pose_source: str = "kiss_icp+wheel"

    @property
    def key(self) -> tuple[str, str, int]:
        return episode_key(self.world, self.radius_m, self.seed)

    @property
    def name(self) -> str:
        return f"r{radius_label(self.radius_m)}_s{self.seed}"


def plan_episodes(
    world: str,
    radii_m,
    episodes: int,
    seed: int = 0,
    policy: str = "scripted",
    pose_source: str = "kiss_icp+wheel",
) -> list[EpisodeSpec]:
    """Episode i at every radius gets seed ``seed + i`` and variant ``i % len(INSTRUCTION_VARIANTS)``. The
    order runs the radii side by side (episode 0 at every radius, then episode 1, ...), so a run cut short
    still covers every radius."""
    return [
        EpisodeSpec(
            world,
            float(r),
            seed + i,
            i,
            INSTRUCTION_VARIANTS[i % len(INSTRUCTION_VARIANTS)],
            policy,
            pose_source,
        )
        for i in range(episodes)
        for r in radii_m
    ]


# ----- the records ------------------------------------------------------------------------------------------
def read_records(path: Path) -> list[dict]:
    """The reports in an episodes.jsonl, one per (world, radius, seed), the last written winning. A line
    that does not parse (a write cut off by an interruption) is skipped; that episode runs again."""
    path = Path(path)
    if not path.exists():
        return []
    by_key: dict = {}
    for line in path.read_text().splitlines():
        line = line.strip()
        if not line:
            continue
        try:
            record = json.loads(line)
            key = record_key(record)
        except (json.JSONDecodeError, KeyError, TypeError, ValueError):
            continue
        by_key[key] = record
    return list(by_key.values())


def append_record(fh, record: dict) -> None:
    """One report as one line, on disk before the next episode is looked at."""
    fh.write(json.dumps(record) + "\n")
    fh.flush()
    os.fsync(fh.fileno())


def failed_record(spec: EpisodeSpec, reason: str, wall_s: float) -> dict:
    """The report of an episode that produced none (timeout, exception, dead worker): every field of
    `anywherevla run`'s report, every module failed, no simulated time."""
    return {
        "instruction": spec.instruction,
        "task": None,
        "world": spec.world,
        "seed": spec.seed,
        "radius_m": spec.radius_m,
        "success": False,
        "time_s": None,
        "wall_s": round(wall_s, 2),
        "phases": [],
        "target": None,
        "modules": {**{m: False for m in MODULES}, "max_pose_error_m": None},
        "collisions": None,
        "robot_success": False,
        "failure": reason,
        "episode": spec.episode,
        "policy": spec.policy,
        "pose_source": spec.pose_source,
    }


# ----- one episode, in a worker process ------------------------------------------------------------------------
def run_episode(spec: EpisodeSpec, maps_dir: Path | None = None, config=None) -> dict:
    """One episode in this process: a fresh session set up by ``config`` (an :class:`AnywhereVLAConfig`;
    default the defaults) with the spec's radius, policy and pose source, the command, the judged report
    (plus the plan's fields)."""
    from anywherevla.eval.episode import open_session, run_instruction
    from anywherevla.sim.world import load_world
    from anywherevla.task import parse_instruction

    world = load_world(spec.world)
    graph = parse_instruction(spec.instruction, room_names=[room.name for room in world.rooms])
    session = open_session(
        spec.world, spec.seed, spec.radius_m, spec.policy, pose_source=spec.pose_source, config=config
    )
    try:
        report = run_instruction(session, graph, None if maps_dir is None else Path(maps_dir) / spec.name)
    finally:
        session.close()
    report.update(episode=spec.episode, policy=spec.policy, pose_source=spec.pose_source)
    return report


def _worker(spec_fields: dict, conn, log_path: str, maps_dir: str | None, config) -> None:
    """Entry point of a worker process: output to its log file, the report (or the error) down the pipe.
    Ctrl-C is the parent's to handle (it stops the workers and keeps what was recorded)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    log = open(log_path, "a", buffering=1)  # noqa: SIM115 (lives as long as the process)
    os.dup2(log.fileno(), 1)
    os.dup2(log.fileno(), 2)
    spec = EpisodeSpec(**spec_fields)
    try:
        report = run_episode(spec, None if maps_dir is None else Path(maps_dir), config)
        conn.send(("ok", report))
    except BaseException as err:  # noqa: BLE001 (any failure is the episode's, reported to the parent)
        traceback.print_exc()
        conn.send(("error", f"{type(err).__name__}: {err}"))
    finally:
        conn.close()


@contextmanager
def _thread_limits(threads: int):
    """Thread-pool sizes for the children (read by the libraries when a spawned interpreter imports them),
    so K workers do not each start a pool per core. A value the user set is kept."""
    names = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")
    set_here = [n for n in names if n not in os.environ]
    for n in set_here:
        os.environ[n] = str(threads)
    try:
        yield
    finally:
        for n in set_here:
            os.environ.pop(n, None)


# ----- the run --------------------------------------------------------------------------------------------------
def run_evaluation(
    specs: list[EpisodeSpec],
    out_dir: Path,
    workers: int = 1,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    show_progress: bool = True,
    save_maps: bool = False,
    config=None,
) -> list[dict]:
    """Run every planned episode not yet in ``out_dir/episodes.jsonl`` in ``workers`` processes, each set up
    by ``config`` (an :class:`AnywhereVLAConfig`, sent to the workers; default the defaults), and return the
    records of the plan (the earlier ones included)."""
    import multiprocessing as mp
    from multiprocessing.connection import wait

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "logs").mkdir(exist_ok=True)
    path = out_dir / EPISODES_FILE
    done = {record_key(r) for r in read_records(path)}
    todo = [s for s in specs if s.key not in done]
    ctx = mp.get_context("spawn")
    threads = max(1, (os.cpu_count() or 1) // workers)
    running: dict = {}  # receiving end -> (process, spec, start time)
    planned = {s.key for s in specs}
    successes = sum(bool(r.get("success")) for r in read_records(path) if record_key(r) in planned)
    if todo and path.exists() and path.stat().st_size and not path.read_bytes().endswith(b"\n"):
        with open(path, "a") as fh:  # a line cut off by an interruption: the next record starts a line of its own
            fh.write("\n")

    with (
        _Progress(len(specs), len(specs) - len(todo), successes, enabled=show_progress) as bar,
        open(path, "a") as fh,
        _terminate_as_interrupt(),
    ):
        try:
            while todo or running:
                while todo and len(running) < workers:
                    spec = todo.pop(0)
                    receiver, sender = ctx.Pipe(duplex=False)
                    log_path = out_dir / "logs" / f"{spec.name}.log"
                    maps = str(out_dir / "episodes") if save_maps else None
                    proc = ctx.Process(
                        target=_worker,
                        args=(asdict(spec), sender, str(log_path), maps, config),
                        name=f"eval-{spec.name}",
                    )
                    with _thread_limits(threads):
                        proc.start()
                    sender.close()
                    running[receiver] = (proc, spec, time.monotonic())
                wait(list(running) + [p.sentinel for p, _, _ in running.values()], timeout=1.0)
                for receiver, (proc, spec, t0) in list(running.items()):
                    record = _collect(receiver, proc, spec, t0, timeout_s)
                    if record is None:
                        continue
                    del running[receiver]
                    receiver.close()
                    proc.join(timeout=10)
                    if proc.is_alive():
                        proc.kill()
                        proc.join()
                    append_record(fh, record)
                    bar.finished(record)
        finally:
            for receiver, (proc, _spec, _t0) in running.items():
                proc.kill()
                proc.join()
                receiver.close()
    return [r for r in read_records(path) if record_key(r) in planned]


@contextmanager
def _terminate_as_interrupt():
    """SIGTERM (a `kill`) stops the run the way Ctrl-C does, so the workers are not left running."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _collect(receiver, proc, spec: EpisodeSpec, t0: float, timeout_s: float) -> dict | None:
    """The finished episode's record, or None while it still runs."""
    elapsed = time.monotonic() - t0
    if receiver.poll():
        try:
            status, payload = receiver.recv()
        except (EOFError, OSError):
            return failed_record(spec, f"worker exited with code {proc.exitcode} before reporting", elapsed)
        if status == "ok":
            return payload
        return failed_record(spec, f"exception: {payload}", elapsed)
    if not proc.is_alive():
        return failed_record(spec, f"worker exited with code {proc.exitcode} before reporting", elapsed)
    if elapsed > timeout_s:
        proc.kill()
        return failed_record(spec, "timeout", elapsed)
    return None


class _Progress:
    """A rich progress bar on stderr, with a line per finished episode above it."""

    def __init__(self, total: int, completed: int, successes: int, enabled: bool = True):
        self.total, self.completed, self.successes, self.enabled = total, completed, successes, enabled
        self._progress = None

    def __enter__(self):
        if self.enabled:
            from rich.console import Console
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._progress = Progress(
                TextColumn("episodes"),
                BarColumn(),
                MofNCompleteColumn(),
                TextColumn("{task.fields[ok]}"),
                TimeElapsedColumn(),
                TextColumn("eta"),
                TimeRemainingColumn(),
                console=Console(stderr=True),
            )
            self._progress.__enter__()
            self._task = self._progress.add_task("eval", total=self.total, completed=self.completed, ok=self._ok())
        return self

    def _ok(self) -> str:
        return f"{self.successes} succeeded"

    def finished(self, record: dict) -> None:
        self.completed += 1
        self.successes += bool(record.get("success"))
        if self._progress is None:
            return
        t = record.get("time_s")
        outcome = "success" if record.get("success") else f"failed ({record.get('failure')})"
        self._progress.console.print(
            f"R_e {radius_label(record['radius_m'])} m seed {record['seed']}: {outcome}, "
            f"{'-' if t is None else f'{t:.1f}'} s simulated, {record.get('wall_s', 0):.0f} s wall"
        )
        self._progress.update(self._task, advance=1, ok=self._ok())

    def __exit__(self, *exc):
        if self._progress is not None:
            self._progress.__exit__(*exc)
            self._progress = None


# ----- summary -------------------------------------------------------------------------------------------------
def _rate(hits: int, n: int) -> float | None:
    return None if n == 0 else round(hits / n, 4)


def summarize(records: list[dict]) -> dict:
    """Success rates and episode times of a list of reports.

    ``module_sr`` is each module's success over all episodes. ``module_sr_reached`` is over the episodes
    whose earlier modules (in the paper's order SLAM, exploration, navigation, detection, manipulation)
    all succeeded, the way the paper's rates multiply to its overall rate. Times are simulated seconds of
    the episodes that report one (not those cut off by the timeout or an error)."""
    import numpy as np

    n = len(records)
    flags = [{m: bool((r.get("modules") or {}).get(m)) for m in MODULES} for r in records]
    module_sr = {m: _rate(sum(f[m] for f in flags), n) for m in MODULES}
    module_counts, reached = {}, {}
    alive = list(range(n))
    for m in MODULES:
        hits = [i for i in alive if flags[i][m]]
        module_counts[m] = {
            "succeeded": sum(f[m] for f in flags),
            "reached": len(alive),
            "succeeded_reached": len(hits),
        }
        reached[m] = _rate(len(hits), len(alive))
        alive = hits
    by_radius: dict = {}
    for r in records:
        by_radius.setdefault(radius_label(r["radius_m"]), []).append(r)
    time_by_radius = {}
    for label in sorted(by_radius, key=float):
        group = by_radius[label]
        times = np.array([r["time_s"] for r in group if r.get("time_s") is not None], dtype=float)
        ok_times = np.array([r["time_s"] for r in group if r.get("success") and r.get("time_s") is not None])

        def stat(fn, arr):
            return None if arr.size == 0 else round(float(fn(arr)), 2)

        time_by_radius[label] = {
            "episodes": len(group),
            "successes": sum(bool(r.get("success")) for r in group),
            "sr": _rate(sum(bool(r.get("success")) for r in group), len(group)),
            "mean_s": stat(np.mean, times),
            "median_s": stat(np.median, times),
            "p90_s": stat(lambda a: np.percentile(a, 90), times),
            "mean_success_s": stat(np.mean, ok_times),
            "timed": int(times.size),
        }
    failures: dict = {}
    for r in records:
        if not r.get("success"):
            reason = r.get("failure") or "task not achieved (robot reported success)"
            failures[reason] = failures.get(reason, 0) + 1
    return {
        "episodes": n,
        "overall_sr": _rate(sum(bool(r.get("success")) for r in records), n),
        "module_sr": module_sr,
        "module_sr_reached": reached,
        "module_counts": module_counts,
        "time_by_radius": time_by_radius,
        "failures": dict(sorted(failures.items(), key=lambda kv: -kv[1])),
        "worlds": sorted({str(r["world"]) for r in records}),
        "policies": sorted({str(r.get("policy", "scripted")) for r in records}),
        "seeds": sorted({int(r["seed"]) for r in records}),
        "collision_episodes": sum(1 for r in records if (r.get("collisions") or 0) > 0),
        "paper": {"module_sr": PAPER_MODULE_SR, "overall_sr": PAPER_OVERALL_SR, "time": PAPER_TIME},
    }


def _pct(rate: float | None) -> str:
    return "-" if rate is None else f"{100 * rate:.0f} %"


def _secs(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f} s"


def summary_markdown(summary: dict) -> str:
    """The tables of a summary beside the paper's real-robot numbers."""
    from anywherevla.eval.episode import MODULE_DEFINITIONS

    n = summary["episodes"]
    counts = summary["module_counts"]
    radii = ", ".join(f"{k} m" for k in summary["time_by_radius"])
    seeds = summary["seeds"]
    seed_text = f"{seeds[0]}..{seeds[-1]}" if seeds else "-"
    lines = [
        f"# Evaluation: {', '.join(summary['worlds'])}, policy {', '.join(summary['policies'])}",
        "",
        f"{n} episode{'s' if n != 1 else ''} (R_e {radii}; seeds {seed_text} at every radius; the command's "
        "phrasings cycled by episode index). Simulator, simulated detector with its default noise; the "
        "paper's numbers are "
        "from 50 trials on the real robot.",
        "",
        "## Success by module",
        "",
        "| module | success when | all episodes | episodes that reached it | paper |",
        "|---|---|---|---|---|",
    ]
    for m in MODULES:
        c = counts[m]
        lines.append(
            f"| {MODULE_TITLES[m]} | {MODULE_DEFINITIONS[m]} | {_pct(summary['module_sr'][m])} ({c['succeeded']}/{n}) "
            f"| {_pct(summary['module_sr_reached'][m])} ({c['succeeded_reached']}/{c['reached']}) "
            f"| {_pct(PAPER_MODULE_SR[m])} |"
        )
    ok = round((summary["overall_sr"] or 0) * n)
    lines += [
        f"| **overall** | {OVERALL_DEFINITION} | **{_pct(summary['overall_sr'])}** ({ok}/{n}) | "
        f"| **{_pct(PAPER_OVERALL_SR)}** |",
        "",
        '"Episodes that reached it": those whose earlier modules in the table all succeeded (the paper\'s '
        "rates multiply to its overall rate this way).",
        "",
        "## Episode time by radius (simulated seconds)",
        "",
        "| R_e | episodes | success | mean | median | p90 | mean of successes | paper |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for label, t in summary["time_by_radius"].items():
        untimed = t["episodes"] - t["timed"]
        note = f" ({untimed} without a time)" if untimed else ""
        lines.append(
            f"| {label} m | {t['episodes']}{note} | {_pct(t['sr'])} | {_secs(t['mean_s'])} | {_secs(t['median_s'])} "
            f"| {_secs(t['p90_s'])} | {_secs(t['mean_success_s'])} | {PAPER_TIME.get(label, '-')} |"
        )
    if summary["failures"]:
        lines += ["", "## Why episodes failed", "", "| reason | episodes |", "|---|---|"]
        lines += [f"| {reason} | {k} |" for reason, k in summary["failures"].items()]
    return "\n".join(lines) + "\n"


def plot_time_vs_radius(records: list[dict], path: Path, title: str | None = None) -> Path:
    """Episode time against exploration radius: successes and failures marked, the mean per radius, and the
    paper's bounds (133 s mean at 5 m, 10 min at 10 m)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(8.0, 4.5), dpi=120)
    radii = sorted({float(r["radius_m"]) for r in records})
    spacing = min(np.diff(radii)) if len(radii) > 1 else 1.0
    untimed = 0
    for success, style in (
        (True, dict(marker="o", color="tab:green", label="success")),
        (False, dict(marker="x", color="tab:red", label="failure")),
    ):
        xs, ys = [], []
        for r in records:
            if bool(r.get("success")) != success:
                continue
            if r.get("time_s") is None:
                untimed += 1
                continue
            jitter = (((int(r["seed"]) * 7919) % 101) / 100.0 - 0.5) * 0.25 * spacing
            xs.append(float(r["radius_m"]) + jitter)
            ys.append(float(r["time_s"]))
        ax.scatter(xs, ys, s=28, alpha=0.75, linestyle="none", **style)
    means = []
    for rad in radii:
        t = [r["time_s"] for r in records if float(r["radius_m"]) == rad and r.get("time_s") is not None]
        means.append(np.mean(t) if t else np.nan)
    ax.plot(radii, means, "-s", color="black", lw=1.2, ms=5, label="mean")
    bounds = [(r, s) for r, s in PAPER_TIME_S.items() if radii and min(radii) - spacing <= r <= max(radii) + spacing]
    if bounds:
        ax.scatter(
            *zip(*bounds, strict=True),
            marker="_",
            s=600,
            color="tab:blue",
            linewidths=2,
            label="paper: < 133 s mean at 5 m, < 10 min at 10 m",
        )
    ax.set_xlabel("exploration radius R_e (m)")
    ax.set_ylabel("episode time (simulated s)")
    ax.set_xticks(radii)
    if radii:
        ax.set_xlim(min(radii) - 0.5 * spacing, max(radii) + 0.5 * spacing)
    tops = [float(r["time_s"]) for r in records if r.get("time_s") is not None] + [s for _, s in bounds]
    ax.set_ylim(0, 1.1 * max(tops) if tops else 1.0)
    ax.grid(alpha=0.3)
    heading = title or "episode time against exploration radius"
    if untimed:
        heading += f" ({untimed} episode{'s' if untimed > 1 else ''} without a time not shown)"
    ax.set_title(heading, fontsize=10)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def write_outputs(records: list[dict], out_dir: Path) -> dict:
    """summary.json, summary.md and time_vs_radius.png of the records, in ``out_dir``; returns the summary."""
    out_dir = Path(out_dir)
    summary = summarize(records)
    (out_dir / SUMMARY_JSON).write_text(json.dumps(summary, indent=2))
    (out_dir / SUMMARY_MD).write_text(summary_markdown(summary))
    n = summary["episodes"]
    policy = summary["policies"][0] if len(summary["policies"]) == 1 else "mixed"
    title = f"{', '.join(summary['worlds'])}, {policy} policy, {n} episode{'s' if n != 1 else ''}"
    plot_time_vs_radius(records, out_dir / FIGURE, title=title)
    return summary


def parse_radii(text: str) -> list[float]:
    """Radii from text: "2.5,5,7.5,10" -> [2.5, 5.0, 7.5, 10.0]; ValueError naming the bad entry otherwise."""
    radii = []
    for part in text.split(","):
        part = part.strip()
        try:
            value = float(part)
        except ValueError:
            raise ValueError(f"--radii: {part!r} is not a number (expected e.g. 2.5,5,7.5,10)") from None
        if not (value > 0 and math.isfinite(value)):
            raise ValueError(f"--radii: every radius must be a positive number of metres, got {part}")
        if value not in radii:
            radii.append(value)
    return radii
