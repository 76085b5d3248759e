"""A synthetic scene for the VLP-16 decoder tests: ranges along rays, computed in closed form."""

from __future__ import annotations

import numpy as np


class Room:
    """Walls of an axis-aligned room around the sensor, the floor, an open strip (a window: no return)
    above ``window_z_m`` on the walls, and a table-sized box."""

    def __init__(self):
        self.lo = np.array([-3.0, -2.5, -1.08])
        self.hi = np.array([4.0, 3.5, 50.0])
        self.window_z_m = 1.0
        self.box_lo = np.array([1.0, -0.4, -1.08])
        self.box_hi = np.array([1.6, 0.4, -0.35])

    def ranges(self, origin: np.ndarray, direction: np.ndarray) -> np.ndarray:
        """Distance along each ray to the first surface, 0 where the beam leaves through the window."""
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / direction
            # leaving the room: the nearest plane ahead on each axis
            t_room = np.min(np.maximum((self.lo - origin) * inv, (self.hi - origin) * inv), axis=1)
            # entering the box (slab method)
            t0, t1 = (self.box_lo - origin) * inv, (self.box_hi - origin) * inv
            t_near = np.max(np.minimum(t0, t1), axis=1)
            t_far = np.min(np.maximum(t0, t1), axis=1)
        hits_box = (t_near <= t_far) & (t_near > 0)
        t = np.where(hits_box & (t_near < t_room), t_near, t_room)
        z = origin[:, 2] + t * direction[:, 2]
        on_wall = ~(hits_box & (t_near < t_room)) & (z > self.lo[2] + 1e-6)
        return np.where(on_wall & (z > self.window_z_m), 0.0, t)
