"""The arm's reach windows kept on disk, so that one process's IK scans serve every later one.

A :class:`~anywherevla.robots.arm_kinematics.ReachModel` finds, per grasp height, the horizontal distances at
which IK solves, by a scan of IK solutions: seconds a height, tens of seconds an evaluation episode, and every
episode runs in a process of its own. The answer depends only on the arm's description, the IK's tolerances,
the scan's steps and the code that computes it, so a table on disk keyed by all of these (the code by a digest
of its source) gives the same windows without the IK.

Where: ``$ANYWHEREVLA_CACHE_DIR`` (``off``: no table), else ``$XDG_CACHE_HOME/anywherevla``, else
``~/.cache/anywherevla``; one JSON file a key. A table that cannot be read is ignored (the windows are computed
again and the file rewritten); writes go to a temporary file renamed over the old one, so processes writing at
once never leave half a file.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import inspect
import json
import logging
import os
import tempfile
from pathlib import Path

logger = logging.getLogger(__name__)

CACHE_ENV = "ANYWHEREVLA_CACHE_DIR"


def cache_dir() -> Path | None:
    """The folder of the reach tables (None: kept in memory only)."""
    configured = os.environ.get(CACHE_ENV)
    if configured is not None:
        return None if configured.strip().lower() in ("", "off", "none") else Path(configured)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "anywherevla"


@functools.cache
def _code_digest() -> str:
    """The digest of the code the windows come from (the scan and the IK) and of mink's and MuJoCo's versions."""
    import mink
    import mujoco

    from anywherevla.robots.arm_kinematics import ArmKinematics, ReachModel

    digest = hashlib.sha256(f"mink {getattr(mink, '__version__', '?')} mujoco {mujoco.__version__}".encode())
    for function in (ReachModel._scan, ArmKinematics.solve):
        try:
            digest.update(inspect.getsource(function).encode())
        except (OSError, TypeError):  # installed without its sources: the compiled code stands for them
            digest.update(function.__code__.co_code)
    return digest.hexdigest()


def table_key(model) -> str:
    """What a ``ReachModel``'s windows depend on, as a digest: the arm, the IK's tolerances, the scan's steps, the
    source of the scan and of the IK, and the versions of mink and MuJoCo."""
    kinematics = model.kinematics
    described = {
        "geometry": dataclasses.asdict(kinematics.geometry),
        "position_tolerance_m": kinematics.position_tolerance_m,
        "axis_tolerance_deg": kinematics.axis_tolerance_deg,
        "pitch_deg": model.pitch_deg,
        "step_m": model.step_m,
        "max_distance_m": model.max_distance_m,
        "height_step_m": model.height_step_m,
        "code": _code_digest(),
    }
    return hashlib.sha256(json.dumps(described, sort_keys=True).encode()).hexdigest()[:24]


class ReachTable:
    """The windows of one ``ReachModel`` key on disk: ``get(height_key)`` -> (found, window), ``put``."""

    def __init__(self, path: Path | None):
        self.path = path
        self._windows: dict[int, tuple[float, float] | None] = self._read() if path is not None else {}

    @classmethod
    def for_model(cls, model) -> ReachTable:
        folder = cache_dir()
        return cls(None if folder is None else folder / f"reach_{table_key(model)}.json")

    def get(self, height_key: int) -> tuple[bool, tuple[float, float] | None]:
        if height_key in self._windows:
            return True, self._windows[height_key]
        return False, None

    def put(self, height_key: int, window: tuple[float, float] | None) -> None:
        self._windows[height_key] = window
        if self.path is None:
            return
        on_disk = self._read()  # another process may have added heights meanwhile
        on_disk.update(self._windows)
        self._windows = on_disk
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            body = {str(k): (None if w is None else list(w)) for k, w in sorted(on_disk.items())}
            with tempfile.NamedTemporaryFile("w", dir=self.path.parent, suffix=".tmp", delete=False) as out:
                json.dump(body, out)
            os.replace(out.name, self.path)
        except OSError as e:  # a read-only or full disk: the windows stay in memory
            logger.warning("could not write the reach table %s: %s", self.path, e)

    def _read(self) -> dict[int, tuple[float, float] | None]:
        if self.path is None or not self.path.exists():
            return {}
        try:
            body = json.loads(self.path.read_text())
            return {int(k): (None if w is None else (float(w[0]), float(w[1]))) for k, w in body.items()}
        except (OSError, ValueError, TypeError, IndexError, AttributeError) as e:
            logger.warning("ignoring the unreadable reach table %s (%s); computing its windows again", self.path, e)
            return {}
