"""Small worlds and geometry checks shared by the simulator tests."""

from __future__ import annotations

import numpy as np

from anywherevla.sim.world import World
from anywherevla.vocabulary import OBJECT_CLASSES


def one_room_world(**extra) -> dict:
    world = {
        "name": "test_room",
        "rooms": [{"name": "room", "min": [0, 0], "max": [6, 4]}],
        "robot": {"start": {"xy": [2.0, 2.0], "yaw_deg": 0}},
    }
    world.update(extra)
    return world


def world_boxes(world: World) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(centre xyz, half sizes, rotation) of every solid in the world file: walls, furniture, objects."""
    boxes = []
    for wall in world.walls():
        c, h = wall.box()
        boxes.append((np.array([*c, world.wall_height_m / 2]), np.array([*h, world.wall_height_m / 2]), np.eye(3)))
    for f in world.furniture:
        yaw = np.radians(f.yaw_deg)
        rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
        boxes.append((np.array([*f.center, f.top_z_m / 2]), np.array(f.size_m) / 2, rot))
    for obj in world.objects:
        r = obj.footprint_radius_m
        boxes.append((world.object_position(obj), np.array([r, r, obj.height_m / 2]), np.eye(3)))
    return boxes


def distance_to_world(points: np.ndarray, world: World) -> np.ndarray:
    """Distance of world-frame points to the nearest solid of the world file or the floor (0 inside)."""
    best = np.abs(points[:, 2])  # the floor
    for center, half, rot in world_boxes(world):
        local = (points - center) @ rot
        outside = np.maximum(np.abs(local) - half, 0.0)
        best = np.minimum(best, np.linalg.norm(outside, axis=1))
    return best


__all__ = ["OBJECT_CLASSES", "distance_to_world", "one_room_world", "world_boxes"]
