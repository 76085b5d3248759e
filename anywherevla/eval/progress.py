"""The progress of an evaluation on stderr: a rich progress bar with a line per finished episode above it."""

from __future__ import annotations

from anywherevla.eval.plan import radius_label


class EpisodeProgress:
    """Episodes done of ``total`` (``completed`` of them before this run, ``successes`` among those)."""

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
