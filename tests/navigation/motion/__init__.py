"""Tests of the motion stack; hand-made grids shared by the test modules."""

from __future__ import annotations

import numpy as np

from anywherevla.navigation.mapping.grids import FREE, OCCUPIED, GridConfig, GridSnapshot

RES = GridConfig().resolution_m  # the grids' cell size: hand-made grids on the lattice the robot maps on


def snapshot(occupancy: np.ndarray, origin_xy=(0.0, 0.0), resolution_m: float = RES) -> GridSnapshot:
    """A grid snapshot of a hand-made int8 occupancy array (rows = y, cols = x)."""
    occupancy = np.asarray(occupancy, dtype=np.int8)
    probability = np.where(occupancy == OCCUPIED, 0.9, np.where(occupancy == FREE, 0.2, 0.5)).astype(np.float32)
    return GridSnapshot(occupancy, probability, np.zeros(occupancy.shape, bool), tuple(origin_xy), resolution_m)


def walled_room(width_m: float, height_m: float, resolution_m: float = RES) -> np.ndarray:
    """Free space with a one-cell wall all round; origin (0, 0) at the lower-left corner."""
    rows, cols = int(round(height_m / resolution_m)), int(round(width_m / resolution_m))
    occupancy = np.zeros((rows, cols), dtype=np.int8)
    occupancy[[0, -1], :] = OCCUPIED
    occupancy[:, [0, -1]] = OCCUPIED
    return occupancy


def wall_x(occupancy: np.ndarray, x_m: float, door_y_m: tuple[float, float] | None = None, resolution_m: float = RES):
    """Add a wall along x = x_m (one cell thick), with an opening between door_y_m[0] and door_y_m[1]."""
    col = int(x_m / resolution_m)
    occupancy[:, col] = OCCUPIED
    if door_y_m is not None:
        lo, hi = (int(round(y / resolution_m)) for y in door_y_m)
        occupancy[lo:hi, col] = FREE
    return occupancy
