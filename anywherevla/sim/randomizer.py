"""Randomised worlds: every object of a world placed on a random support surface, the same for the same seed.

As in the paper's trials, objects lie within reach of a table edge (``OBJECT_EDGE_BAND_M``), on an edge with
room for the robot in front of it, and optionally only on furniture within a radius of the robot's start.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from anywherevla.sim.plane_geometry import box_corners, distance_to_polygon
from anywherevla.sim.world_error import WorldError

if TYPE_CHECKING:
    from anywherevla.sim.world_model import Furniture, World, WorldObject

# Randomised objects lie at most this far inside a support's edge: within the SO-101's reach from there.
OBJECT_EDGE_BAND_M = 0.13
# Gap between an object and a support's edge, and between two objects on one support.
_OBJECT_GAP_M = 0.03
# Further room between the robot's footprint and the edge it stands at.
_ROBOT_EDGE_GAP_M = 0.08
# Tries of a random spot on each support before the next support is tried.
_TRIES_PER_SUPPORT = 30
# The four edges of a furniture top, as (axis of the edge's normal, side).
_EDGES = ((0, 1), (0, -1), (1, 1), (1, -1))


def randomized(world: World, seed: int, radius_m: float | None, robot_radius_m: float) -> World:
    """``world`` with every object on a random support surface within ``radius_m`` of the robot's start.

    The radius is measured from the start to the nearest point of the furniture's footprint; ``None``
    allows every support surface. ``robot_radius_m``: the footprint that must fit in front of the chosen
    edge. The same world and seed give the same result.
    """
    rng = np.random.default_rng(seed)
    start = np.asarray(world.robot.xy)
    supports = [
        f
        for f in world.furniture
        if f.is_support and (radius_m is None or distance_to_polygon(start, f.footprint()) <= radius_m)
    ]
    if world.objects and not supports:
        raise WorldError(world.source, "randomize", f"no support surface within {radius_m} m of the start")
    placed: dict[str, list[tuple[np.ndarray, float]]] = {}
    new_objects = [
        _place_randomly(world, obj, index, supports, placed, rng, robot_radius_m)
        for index, obj in enumerate(world.objects)
    ]
    return replace(world, objects=tuple(new_objects), seed=seed)


def _place_randomly(world, obj, index, supports, placed, rng, robot_radius_m) -> WorldObject:
    """A free spot near an edge of a support surface that the robot can stand at."""
    radius = obj.footprint_radius_m
    gap = _OBJECT_GAP_M
    for support_index in rng.permutation(len(supports)):
        support = supports[support_index]
        half = np.array(support.size_m[:2]) / 2
        if np.any(half - radius - gap <= 0):
            continue
        edges = [e for e in _EDGES if _edge_has_room(world, support, e, robot_radius_m)]
        if not edges:
            continue
        for _ in range(_TRIES_PER_SUPPORT):
            axis, sign = edges[rng.integers(len(edges))]
            depth = rng.uniform(radius + gap, max(radius + gap, min(OBJECT_EDGE_BAND_M, half[axis])))
            offset = np.zeros(2)
            offset[axis] = sign * (half[axis] - depth)
            other = 1 - axis
            offset[other] = rng.uniform(-(half[other] - radius - gap), half[other] - radius - gap)
            others = placed.get(support.name, [])
            if all(np.linalg.norm(offset - o) > radius + r + gap for o, r in others):
                placed.setdefault(support.name, []).append((offset, radius))
                return replace(obj, on=support.name, offset_m=(float(offset[0]), float(offset[1])))
    raise WorldError(world.source, f"objects[{index}] ({obj.cls})", "no free place on any support surface")


def _edge_has_room(world: World, support: Furniture, edge: tuple[int, int], robot_radius_m: float) -> bool:
    """Whether a robot fits in front of the middle of this edge of the support."""
    axis, sign = edge
    local = np.zeros(2)
    local[axis] = sign * (support.size_m[axis] / 2 + robot_radius_m + _ROBOT_EDGE_GAP_M)
    spot = support.to_world(local)
    if world.room_at(spot) is None:
        return False
    if any(distance_to_polygon(spot, f.footprint()) < robot_radius_m for f in world.furniture):
        return False
    return all(distance_to_polygon(spot, box_corners(*wall.box())) >= robot_radius_m for wall in world.walls())
