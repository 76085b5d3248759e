"""World files: a floor of axis-aligned rooms, doors, furniture, objects, the robot's start and people.

A world file is YAML, validated on load. Every mistake is a :class:`WorldError` that names the file,
the entry and the reason; nothing is silently fixed. The same file and seed always give the same world.

Coordinates are metres in the world frame (x east, y north, z up); yaw is counter-clockwise in degrees.
An object's ``offset_m`` is measured on the furniture's top in the furniture's own frame.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

WALL_THICKNESS_M = 0.10
# Distance within which a door's point counts as lying on a wall.
DOOR_ON_WALL_TOLERANCE_M = 0.05
# Footprint radius of HermesBot used to check that the start pose is free (DESIGN.md: robot radius 0.28 m).
ROBOT_RADIUS_M = 0.28
# Randomised objects lie at most this far inside a support's edge: within the SO-101's reach from there.
OBJECT_EDGE_BAND_M = 0.13
# The four edges of a furniture top, as (axis of the edge's normal, side).
_EDGES = ((0, 1), (0, -1), (1, 1), (1, -1))

# Furniture types. "support" types carry objects when a seed randomises a world; "legs" types are a top
# slab on four legs (the LiDAR sees through under them), the others are solid blocks.
FURNITURE_TYPES: dict[str, dict[str, bool]] = {
    "table": {"support": True, "legs": True},
    "desk": {"support": True, "legs": True},
    "shelf": {"support": True, "legs": False},
    "counter": {"support": True, "legs": False},
    "cabinet": {"support": True, "legs": False},
    "chair": {"support": False, "legs": False},
    "sofa": {"support": False, "legs": False},
    "bed": {"support": False, "legs": False},
}

# Object classes: primitive shape, size (cylinder: radius, height; box: x, y, z; sphere: radius), mass (kg)
# and default colour. Sizes are those of everyday objects; the bottle fits the SO-101 gripper.
OBJECT_CLASSES: dict[str, dict[str, Any]] = {
    "bottle": {"shape": "cylinder", "size_m": (0.033, 0.22), "mass_kg": 0.25, "color": "green"},
    "cup": {"shape": "cylinder", "size_m": (0.040, 0.10), "mass_kg": 0.15, "color": "white"},
    "can": {"shape": "cylinder", "size_m": (0.033, 0.12), "mass_kg": 0.20, "color": "red"},
    "box": {"shape": "box", "size_m": (0.10, 0.07, 0.06), "mass_kg": 0.10, "color": "brown"},
    "book": {"shape": "box", "size_m": (0.15, 0.22, 0.03), "mass_kg": 0.40, "color": "blue"},
    "apple": {"shape": "sphere", "size_m": (0.04,), "mass_kg": 0.15, "color": "red"},
    "bowl": {"shape": "cylinder", "size_m": (0.075, 0.06), "mass_kg": 0.25, "color": "white"},
}

COLORS: dict[str, tuple[float, float, float, float]] = {
    "red": (0.85, 0.12, 0.10, 1.0),
    "green": (0.10, 0.70, 0.20, 1.0),
    "blue": (0.10, 0.25, 0.85, 1.0),
    "yellow": (0.95, 0.85, 0.10, 1.0),
    "orange": (0.95, 0.50, 0.05, 1.0),
    "purple": (0.55, 0.20, 0.70, 1.0),
    "white": (0.92, 0.92, 0.92, 1.0),
    "black": (0.08, 0.08, 0.08, 1.0),
    "gray": (0.50, 0.50, 0.50, 1.0),
    "brown": (0.50, 0.32, 0.15, 1.0),
    "pink": (0.95, 0.55, 0.70, 1.0),
}

BUILTIN_WORLDS_PACKAGE = "anywherevla.sim.worlds"


class _WorldYamlLoader(yaml.SafeLoader):
    """YAML 1.2 booleans: only true/false. YAML 1.1 would read the key ``on:`` as the boolean True."""


_WorldYamlLoader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_WorldYamlLoader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)


class WorldError(ValueError):
    """A world file that cannot be used: names the file, the entry and the reason."""

    def __init__(self, source: str, entry: str, reason: str):
        self.source = source
        self.entry = entry
        self.reason = reason
        super().__init__(f"{source}: {entry}: {reason}")


@dataclass(frozen=True)
class Room:
    name: str
    min: tuple[float, float]
    max: tuple[float, float]

    def contains(self, xy, margin_m: float = 0.0) -> bool:
        x, y = xy
        return (
            self.min[0] + margin_m <= x <= self.max[0] - margin_m
            and self.min[1] + margin_m <= y <= self.max[1] - margin_m
        )

    @property
    def area_m2(self) -> float:
        return (self.max[0] - self.min[0]) * (self.max[1] - self.min[1])


@dataclass(frozen=True)
class Door:
    at: tuple[float, float]
    width_m: float


@dataclass(frozen=True)
class Furniture:
    name: str
    type: str
    center: tuple[float, float]
    size_m: tuple[float, float, float]
    yaw_deg: float = 0.0

    @property
    def top_z_m(self) -> float:
        return self.size_m[2]

    @property
    def is_support(self) -> bool:
        return FURNITURE_TYPES[self.type]["support"]

    def footprint(self) -> np.ndarray:
        """Corners (4, 2) of the footprint, counter-clockwise."""
        hx, hy = self.size_m[0] / 2, self.size_m[1] / 2
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        return local @ _rot2(self.yaw_deg).T + np.asarray(self.center)

    def to_world(self, offset_xy) -> np.ndarray:
        return _rot2(self.yaw_deg) @ np.asarray(offset_xy, dtype=float) + np.asarray(self.center)


@dataclass(frozen=True)
class WorldObject:
    cls: str
    on: str
    offset_m: tuple[float, float] = (0.0, 0.0)
    color: str | None = None
    name: str | None = None

    @property
    def color_name(self) -> str:
        return self.color or OBJECT_CLASSES[self.cls]["color"]

    @property
    def footprint_radius_m(self) -> float:
        spec = OBJECT_CLASSES[self.cls]
        if spec["shape"] == "box":
            return 0.5 * math.hypot(spec["size_m"][0], spec["size_m"][1])
        return spec["size_m"][0]

    @property
    def height_m(self) -> float:
        spec = OBJECT_CLASSES[self.cls]
        if spec["shape"] == "cylinder":
            return spec["size_m"][1]
        if spec["shape"] == "box":
            return spec["size_m"][2]
        return 2 * spec["size_m"][0]


@dataclass(frozen=True)
class RobotStart:
    xy: tuple[float, float]
    yaw_deg: float = 0.0


@dataclass(frozen=True)
class Person:
    """Someone walking the waypoints back and forth. A person stops while the robot's base is within
    ``stop_distance_m`` of the way just ahead (people do not walk into a robot standing in their way;
    they do not step aside either); 0 walks on regardless."""

    waypoints: tuple[tuple[float, float], ...]
    speed_mps: float = 0.8
    stop_distance_m: float = 0.3


@dataclass(frozen=True)
class WallSegment:
    """A straight wall: from ``start`` to ``end`` (metres), ``WALL_THICKNESS_M`` thick."""

    start: tuple[float, float]
    end: tuple[float, float]

    def box(self) -> tuple[np.ndarray, np.ndarray]:
        """Centre (x, y) and half sizes (hx, hy) of the wall as an axis-aligned box."""
        (x0, y0), (x1, y1) = self.start, self.end
        center = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
        half = np.array([abs(x1 - x0) / 2, abs(y1 - y0) / 2]) + WALL_THICKNESS_M / 2
        return center, half


@dataclass(frozen=True)
class World:
    name: str
    rooms: tuple[Room, ...]
    doors: tuple[Door, ...] = ()
    furniture: tuple[Furniture, ...] = ()
    objects: tuple[WorldObject, ...] = ()
    robot: RobotStart = field(default_factory=lambda: RobotStart((0.0, 0.0)))
    people: tuple[Person, ...] = ()
    wall_height_m: float = 2.5
    source: str = "<memory>"
    seed: int | None = None

    # ----- geometry -------------------------------------------------------------------------------
    def walls(self) -> list[WallSegment]:
        return compute_walls(self.rooms, self.doors, self.source)

    def furniture_by_name(self, name: str) -> Furniture:
        for f in self.furniture:
            if f.name == name:
                return f
        raise KeyError(name)

    def room_at(self, xy) -> Room | None:
        for room in self.rooms:
            if room.contains(xy):
                return room
        return None

    def object_position(self, obj: WorldObject) -> np.ndarray:
        """World position (x, y, z) of the object's centre when resting on its furniture."""
        support = self.furniture_by_name(obj.on)
        xy = support.to_world(obj.offset_m)
        return np.array([xy[0], xy[1], support.top_z_m + obj.height_m / 2])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = np.min([r.min for r in self.rooms], axis=0) - WALL_THICKNESS_M
        hi = np.max([r.max for r in self.rooms], axis=0) + WALL_THICKNESS_M
        return lo, hi

    @property
    def area_m2(self) -> float:
        return sum(r.area_m2 for r in self.rooms)

    # ----- randomisation --------------------------------------------------------------------------
    def randomized(self, seed: int, radius_m: float | None = None) -> World:
        """Place every object on a random support surface within ``radius_m`` of the robot's start.

        The radius is measured from the start to the nearest point of the furniture's footprint;
        ``None`` allows every support surface. The same world and seed give the same result.
        """
        rng = np.random.default_rng(seed)
        start = np.asarray(self.robot.xy)
        supports = [
            f
            for f in self.furniture
            if f.is_support and (radius_m is None or _distance_to_polygon(start, f.footprint()) <= radius_m)
        ]
        if self.objects and not supports:
            raise WorldError(self.source, "randomize", f"no support surface within {radius_m} m of the start")
        placed: dict[str, list[tuple[np.ndarray, float]]] = {}
        new_objects = []
        for index, obj in enumerate(self.objects):
            new_objects.append(self._place_randomly(obj, index, supports, placed, rng))
        return replace(self, objects=tuple(new_objects), seed=seed)

    def _place_randomly(self, obj, index, supports, placed, rng) -> WorldObject:
        """A free spot near an edge of a support surface that the robot can stand at.

        As in the paper's trials, objects are placed within reach of a table edge
        (``OBJECT_EDGE_BAND_M``), on an edge with room for the robot in front of it.
        """
        radius = obj.footprint_radius_m
        for support_index in rng.permutation(len(supports)):
            support = supports[support_index]
            half = np.array(support.size_m[:2]) / 2
            if np.any(half - radius - 0.03 <= 0):
                continue
            edges = [e for e in _EDGES if self._edge_has_room(support, e)]
            if not edges:
                continue
            for _ in range(30):
                axis, sign = edges[rng.integers(len(edges))]
                depth = rng.uniform(radius + 0.03, max(radius + 0.03, min(OBJECT_EDGE_BAND_M, half[axis])))
                offset = np.zeros(2)
                offset[axis] = sign * (half[axis] - depth)
                other = 1 - axis
                offset[other] = rng.uniform(-(half[other] - radius - 0.03), half[other] - radius - 0.03)
                others = placed.get(support.name, [])
                if all(np.linalg.norm(offset - o) > radius + r + 0.03 for o, r in others):
                    placed.setdefault(support.name, []).append((offset, radius))
                    return replace(obj, on=support.name, offset_m=(float(offset[0]), float(offset[1])))
        raise WorldError(self.source, f"objects[{index}] ({obj.cls})", "no free place on any support surface")

    def _edge_has_room(self, support: Furniture, edge: tuple[int, int]) -> bool:
        """Whether a robot fits in front of the middle of this edge of the support."""
        axis, sign = edge
        local = np.zeros(2)
        local[axis] = sign * (support.size_m[axis] / 2 + ROBOT_RADIUS_M + 0.08)
        spot = support.to_world(local)
        if self.room_at(spot) is None:
            return False
        for f in self.furniture:
            if _distance_to_polygon(spot, f.footprint()) < ROBOT_RADIUS_M:
                return False
        for wall in self.walls():
            c, h = wall.box()
            corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * h + c
            if _distance_to_polygon(spot, corners) < ROBOT_RADIUS_M:
                return False
        return True


# ------------------------------------------------------------------------------------------------
# Loading and validation
# ------------------------------------------------------------------------------------------------

_TOP_KEYS = {"name", "wall_height_m", "rooms", "doors", "furniture", "objects", "robot", "people"}
_ROOM_KEYS = {"name", "min", "max"}
_DOOR_KEYS = {"at", "width_m"}
_FURNITURE_KEYS = {"name", "type", "center", "size_m", "yaw_deg"}
_OBJECT_KEYS = {"class", "on", "offset_m", "color", "name"}
_ROBOT_KEYS = {"start"}
_START_KEYS = {"xy", "yaw_deg"}
_PERSON_KEYS = {"waypoints", "speed_mps", "stop_distance_m"}


def builtin_worlds() -> list[str]:
    files = resources.files(BUILTIN_WORLDS_PACKAGE).iterdir()
    return sorted(p.name.removesuffix(".yaml") for p in files if p.name.endswith(".yaml"))


def resolve_world_path(name_or_path: str | Path) -> Path:
    """A built-in world's name or a path to a world file."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        if not path.is_file():
            raise WorldError(str(path), "file", "no such world file")
        return path
    if str(name_or_path) in builtin_worlds():
        return Path(str(resources.files(BUILTIN_WORLDS_PACKAGE) / f"{name_or_path}.yaml"))
    raise WorldError(
        str(name_or_path), "world", f"not a world file nor a built-in world; built-in: {', '.join(builtin_worlds())}"
    )


def load_world(name_or_path: str | Path, seed: int | None = None, radius_m: float | None = None) -> World:
    """Load and validate a world; with a ``seed`` the objects are placed at random (see ``World.randomized``)."""
    path = resolve_world_path(name_or_path)
    try:
        data = yaml.load(path.read_text(), Loader=_WorldYamlLoader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as err:
        raise WorldError(str(path), "file", f"not valid YAML: {err}") from err
    world = parse_world(data, source=str(path))
    return world.randomized(seed, radius_m) if seed is not None else world


def parse_world(data: Any, source: str = "<memory>") -> World:
    """Validate a world description (the parsed YAML) and build a :class:`World`."""
    data = copy.deepcopy(data)
    v = _Validator(source)
    v.mapping(data, "world", _TOP_KEYS, required={"name", "rooms", "robot"})
    name = v.string(data["name"], "name")
    wall_height = v.positive(data.get("wall_height_m", 2.5), "wall_height_m")

    rooms = tuple(_parse_room(v, entry, i) for i, entry in enumerate(v.seq(data["rooms"], "rooms", min_len=1)))
    _check_unique_names(v, [r.name for r in rooms], "rooms")
    for i, a in enumerate(rooms):
        for j in range(i):
            b = rooms[j]
            overlap_x = min(a.max[0], b.max[0]) - max(a.min[0], b.min[0])
            overlap_y = min(a.max[1], b.max[1]) - max(a.min[1], b.min[1])
            if overlap_x > 1e-6 and overlap_y > 1e-6:
                v.fail(f"rooms[{i}] ({a.name})", f"overlaps room '{b.name}'")

    doors = tuple(_parse_door(v, entry, i) for i, entry in enumerate(v.seq(data.get("doors", []), "doors")))
    compute_walls(rooms, doors, source)  # a door on no wall fails here

    furniture = tuple(
        _parse_furniture(v, entry, i) for i, entry in enumerate(v.seq(data.get("furniture", []), "furniture"))
    )
    _check_unique_names(v, [f.name for f in furniture], "furniture")
    for i, f in enumerate(furniture):
        entry = f"furniture[{i}] ({f.name})"
        corners = f.footprint()
        inner = WALL_THICKNESS_M / 2
        if not any(all(room.contains(c, margin_m=inner - 1e-6) for c in corners) for room in rooms):
            v.fail(entry, "footprint is not inside one room (it crosses a wall or lies outside every room)")
        for j in range(i):
            if _polygons_overlap(corners, furniture[j].footprint()):
                v.fail(entry, f"overlaps furniture '{furniture[j].name}'")

    by_name = {f.name: f for f in furniture}
    objects = tuple(
        _parse_object(v, entry, i, by_name) for i, entry in enumerate(v.seq(data.get("objects", []), "objects"))
    )

    robot_data = v.mapping(data["robot"], "robot", _ROBOT_KEYS, required={"start"})
    start_data = v.mapping(robot_data["start"], "robot.start", _START_KEYS, required={"xy"})
    start = RobotStart(
        v.point(start_data["xy"], "robot.start.xy"), v.number(start_data.get("yaw_deg", 0.0), "robot.start.yaw_deg")
    )
    people = tuple(_parse_person(v, entry, i, rooms) for i, entry in enumerate(v.seq(data.get("people", []), "people")))

    world = World(
        name=name,
        rooms=rooms,
        doors=doors,
        furniture=furniture,
        objects=objects,
        robot=start,
        people=people,
        wall_height_m=wall_height,
        source=source,
    )
    _check_robot_start(v, world)
    return world


def _parse_room(v: _Validator, data, i) -> Room:
    entry = f"rooms[{i}]"
    v.mapping(data, entry, _ROOM_KEYS, required=_ROOM_KEYS)
    room = Room(
        v.string(data["name"], f"{entry}.name"),
        v.point(data["min"], f"{entry}.min"),
        v.point(data["max"], f"{entry}.max"),
    )
    if not (room.min[0] < room.max[0] and room.min[1] < room.max[1]):
        v.fail(f"{entry} ({room.name})", "min must be below max on both axes")
    return room


def _parse_door(v: _Validator, data, i) -> Door:
    entry = f"doors[{i}]"
    v.mapping(data, entry, _DOOR_KEYS, required=_DOOR_KEYS)
    return Door(v.point(data["at"], f"{entry}.at"), v.positive(data["width_m"], f"{entry}.width_m"))


def _parse_furniture(v: _Validator, data, i) -> Furniture:
    entry = f"furniture[{i}]"
    v.mapping(data, entry, _FURNITURE_KEYS, required={"name", "type", "center", "size_m"})
    name = v.string(data["name"], f"{entry}.name")
    kind = v.string(data["type"], f"{entry}.type")
    if kind not in FURNITURE_TYPES:
        v.fail(f"{entry} ({name})", f"unknown furniture type '{kind}'; known: {', '.join(FURNITURE_TYPES)}")
    size = v.vector(data["size_m"], f"{entry}.size_m", 3)
    if min(size) <= 0:
        v.fail(f"{entry} ({name})", "size_m must be positive on every axis")
    return Furniture(
        name,
        kind,
        v.point(data["center"], f"{entry}.center"),
        size,
        v.number(data.get("yaw_deg", 0.0), f"{entry}.yaw_deg"),
    )


def _parse_object(v: _Validator, data, i, furniture: dict[str, Furniture]) -> WorldObject:
    entry = f"objects[{i}]"
    v.mapping(data, entry, _OBJECT_KEYS, required={"class", "on"})
    cls = v.string(data["class"], f"{entry}.class")
    if cls not in OBJECT_CLASSES:
        v.fail(entry, f"unknown object class '{cls}'; known: {', '.join(OBJECT_CLASSES)}")
    on = v.string(data["on"], f"{entry}.on")
    if on not in furniture:
        known = ", ".join(furniture) or "none"
        v.fail(f"{entry} ({cls})", f"is on furniture '{on}', which does not exist; furniture: {known}")
    color = data.get("color")
    if color is not None and color not in COLORS:
        v.fail(f"{entry} ({cls})", f"unknown color '{color}'; known: {', '.join(COLORS)}")
    offset = v.point(data.get("offset_m", [0.0, 0.0]), f"{entry}.offset_m")
    obj = WorldObject(cls, on, offset, color, data.get("name"))
    half = np.array(furniture[on].size_m[:2]) / 2
    if np.any(np.abs(offset) > half):
        v.fail(f"{entry} ({cls})", f"offset_m {list(offset)} lies off the top of '{on}' (half size {half.tolist()})")
    return obj


def _parse_person(v: _Validator, data, i, rooms) -> Person:
    entry = f"people[{i}]"
    v.mapping(data, entry, _PERSON_KEYS, required={"waypoints"})
    points = tuple(
        v.point(p, f"{entry}.waypoints[{k}]")
        for k, p in enumerate(v.seq(data["waypoints"], f"{entry}.waypoints", min_len=2))
    )
    for k, p in enumerate(points):
        if not any(r.contains(p) for r in rooms):
            v.fail(entry, f"waypoint {k} {list(p)} is outside every room")
    stop = v.number(data.get("stop_distance_m", 0.3), f"{entry}.stop_distance_m")
    if stop < 0:
        v.fail(f"{entry}.stop_distance_m", f"must be metres >= 0 (0: never stops), got {stop}")
    return Person(points, v.positive(data.get("speed_mps", 0.8), f"{entry}.speed_mps"), stop)


def _check_robot_start(v: _Validator, world: World) -> None:
    start = np.asarray(world.robot.xy)
    if world.room_at(start) is None:
        v.fail("robot.start", f"xy {list(world.robot.xy)} is outside every room")
    for f in world.furniture:
        if _distance_to_polygon(start, f.footprint()) < ROBOT_RADIUS_M:
            v.fail(
                "robot.start",
                f"the robot (radius {ROBOT_RADIUS_M} m) at {list(world.robot.xy)} overlaps furniture '{f.name}'",
            )
    for wall in world.walls():
        center, half = wall.box()
        corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half + center
        if _distance_to_polygon(start, corners) < ROBOT_RADIUS_M:
            v.fail("robot.start", f"the robot (radius {ROBOT_RADIUS_M} m) at {list(world.robot.xy)} overlaps a wall")


def _check_unique_names(v: _Validator, names: list[str], key: str) -> None:
    seen = set()
    for i, n in enumerate(names):
        if n in seen:
            v.fail(f"{key}[{i}] ({n})", "name is used twice")
        seen.add(n)


class _Validator:
    def __init__(self, source: str):
        self.source = source

    def fail(self, entry: str, reason: str):
        raise WorldError(self.source, entry, reason)

    def mapping(self, data, entry, allowed: set[str], required: set[str] = frozenset()) -> dict:
        if not isinstance(data, dict):
            self.fail(entry, f"must be a mapping, got {type(data).__name__}")
        unknown = sorted(set(data) - allowed)
        if unknown:
            self.fail(entry, f"unknown key '{unknown[0]}'; allowed: {', '.join(sorted(allowed))}")
        missing = sorted(required - set(data))
        if missing:
            self.fail(entry, f"missing key '{missing[0]}'")
        return data

    def seq(self, data, entry, min_len: int = 0) -> list:
        if not isinstance(data, list):
            self.fail(entry, f"must be a list, got {type(data).__name__}")
        if len(data) < min_len:
            self.fail(entry, f"needs at least {min_len} entries")
        return data

    def string(self, data, entry) -> str:
        if not isinstance(data, str) or not data:
            self.fail(entry, "must be a non-empty string")
        return data

    def number(self, data, entry) -> float:
        if isinstance(data, bool) or not isinstance(data, (int, float)) or not math.isfinite(data):
            self.fail(entry, f"must be a number, got {data!r}")
        return float(data)

    def positive(self, data, entry) -> float:
        value = self.number(data, entry)
        if value <= 0:
            self.fail(entry, f"must be positive, got {value}")
        return value

    def vector(self, data, entry, n: int) -> tuple[float, ...]:
        if not isinstance(data, (list, tuple)) or len(data) != n:
            self.fail(entry, f"must be a list of {n} numbers, got {data!r}")
        return tuple(self.number(x, entry) for x in data)

    def point(self, data, entry) -> tuple[float, float]:
        return self.vector(data, entry, 2)  # type: ignore[return-value]


# ------------------------------------------------------------------------------------------------
# Walls
# ------------------------------------------------------------------------------------------------


def compute_walls(rooms, doors, source: str = "<memory>") -> list[WallSegment]:
    """Walls on every room boundary (one wall where two rooms share an edge), with the doors cut out.

    Collinear edges are merged into intervals per line; each door removes ``width_m`` centred on its
    point from the one wall line it lies on. Wall ends are extended by half a wall thickness so that
    corners close, except at door jambs.
    """
    # line key: ("h", y) for horizontal lines, ("v", x) for vertical ones -> list of [a, b] intervals
    lines: dict[tuple[str, float], list[list[float]]] = {}
    for r in rooms:
        (x0, y0), (x1, y1) = r.min, r.max
        for key, a, b in ((("h", y0), x0, x1), (("h", y1), x0, x1), (("v", x0), y0, y1), (("v", x1), y0, y1)):
            lines.setdefault((key[0], round(key[1], 6)), []).append([a, b])
    merged = {key: _merge_intervals(iv) for key, iv in lines.items()}
    # each interval carries flags: (a, b, a_is_jamb, b_is_jamb)
    segments = {key: [(a, b, False, False) for a, b in iv] for key, iv in merged.items()}

    for i, door in enumerate(doors):
        hits = []
        for key, ivs in segments.items():
            axis, c = key
            along, across = (door.at[0], door.at[1]) if axis == "h" else (door.at[1], door.at[0])
            if abs(across - c) <= DOOR_ON_WALL_TOLERANCE_M and any(a - 1e-9 <= along <= b + 1e-9 for a, b, *_ in ivs):
                hits.append((key, along))
        if not hits:
            raise WorldError(
                source, f"doors[{i}] at {list(door.at)}", "is on no wall (no room boundary passes through it)"
            )
        if len(hits) > 1:
            raise WorldError(
                source, f"doors[{i}] at {list(door.at)}", "lies on a corner of two walls; move it along one wall"
            )
        key, along = hits[0]
        lo, hi = along - door.width_m / 2, along + door.width_m / 2
        cut = []
        for a, b, ja, jb in segments[key]:
            if hi <= a or lo >= b:
                cut.append((a, b, ja, jb))
                continue
            if lo < a - 1e-9 or hi > b + 1e-9:
                raise WorldError(
                    source, f"doors[{i}] at {list(door.at)}", f"width {door.width_m} m is wider than its wall"
                )
            if lo - a > 1e-6:
                cut.append((a, lo, ja, True))
            if b - hi > 1e-6:
                cut.append((hi, b, True, jb))
        segments[key] = cut

    half = WALL_THICKNESS_M / 2
    walls = []
    for (axis, c), ivs in sorted(segments.items()):
        for a, b, ja, jb in ivs:
            a2 = a if ja else a - half
            b2 = b if jb else b + half
            # the box adds half a thickness on every side, so shorten by it here
            a2, b2 = a2 + half, b2 - half
            if b2 < a2:
                a2 = b2 = (a2 + b2) / 2
            start, end = ((a2, c), (b2, c)) if axis == "h" else ((c, a2), (c, b2))
            walls.append(WallSegment(start, end))
    return walls


def _merge_intervals(intervals: list[list[float]]) -> list[list[float]]:
    out: list[list[float]] = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1] + 1e-9:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return out


# ------------------------------------------------------------------------------------------------
# 2-D geometry helpers
# ------------------------------------------------------------------------------------------------


def _rot2(yaw_deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    return np.array([[c, -s], [s, c]])


def _distance_to_polygon(point: np.ndarray, corners: np.ndarray) -> float:
    """Distance from a point to a convex polygon (0 inside)."""
    edges = np.roll(corners, -1, axis=0) - corners
    rel = point - corners
    cross = edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]
    if np.all(cross >= 0) or np.all(cross <= 0):
        return 0.0
    t = np.clip(np.sum(rel * edges, axis=1) / np.sum(edges * edges, axis=1), 0.0, 1.0)
    closest = corners + t[:, None] * edges
    return float(np.min(np.linalg.norm(point - closest, axis=1)))


def _polygons_overlap(a: np.ndarray, b: np.ndarray, tol: float = 1e-6) -> bool:
    """Separating-axis test for two convex polygons; touching edges do not count as overlap."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        for edge in edges:
            axis = np.array([-edge[1], edge[0]])
            pa, pb = a @ axis, b @ axis
            if pa.max() <= pb.min() + tol * np.linalg.norm(axis) or pb.max() <= pa.min() + tol * np.linalg.norm(axis):
                return False
    return True
