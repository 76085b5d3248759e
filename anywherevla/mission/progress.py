"""A live line for a person watching a mission: phase, time, explored area, objects found."""

from __future__ import annotations

import time

import numpy as np

from anywherevla.navigation.mapping.grids import FREE


class ProgressDisplay:
    """``on_tick`` for :class:`~anywherevla.mission.mission.Mission`; use as a context manager."""

    def __init__(self, title: str, refresh_s: float = 0.5, enabled: bool = True):
        self.title = title
        self.refresh_s = refresh_s
        self.enabled = enabled
        self._last = 0.0
        self._live = None
        self._t0 = None

    def __enter__(self):
        if self.enabled:
            from rich.console import Console
            from rich.live import Live

            self._live = Live("", console=Console(stderr=True), refresh_per_second=4, transient=False)
            self._live.__enter__()
        return self

    def __exit__(self, *exc):
        if self._live is not None:
            self._live.__exit__(*exc)
            self._live = None

    def __call__(self, mission) -> None:
        if self._live is None:
            return
        now = time.perf_counter()
        if now - self._last < self.refresh_s:
            return
        self._last = now
        self._live.update(self.line(mission))

    def line(self, mission) -> str:
        clock = mission.robot.clock.now()
        if self._t0 is None:
            self._t0 = clock
        snapshot = mission.mapper.snapshot()
        seen_m2 = (
            float(np.count_nonzero((snapshot.occupancy == FREE) & snapshot.camera_seen)) * snapshot.resolution_m**2
        )
        objects = mission.mapper.semantic_map.objects()
        names = ", ".join(f"{o.class_name} {o.confidence:.2f}" for o in objects[:6]) or "none yet"
        return (
            f"[bold]{self.title}[/bold]  phase [cyan]{mission.phase}[/cyan]  t {clock - self._t0:6.1f} s  "
            f"seen {seen_m2:5.1f} m²  objects: {names}"
        )
