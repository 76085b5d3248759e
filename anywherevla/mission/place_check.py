"""Was the object placed in the box? The robot's own sensors answer, after the manipulation policy ran.

Which camera sees into the place box: the navigation camera (the mast's RGB-D camera, 25 deg down) has the
box on its deck in the lower left corner of its image, but the box lies about 0.28 m from it along its optical
axis, at the D435's minimum range, and an object standing in it is nearer still: its depth reads nothing
there. So the check is made in the image: the box's volume (its inner footprint from its floor up to
``object_above_rim_m`` above its rim, widened by ``box_margin_m``), from the robot's description, is projected
into the navigation frame with the frame's own intrinsics and mounting (``CameraFrame.camera_to_base``), and a
detection of the object's class must lie mostly inside that region (``in_box_min_overlap`` of its box) in
``in_box_min_detections`` of ``look_frames`` frames (the detector misses objects seen this close and cut by the
image's edge about half the time). The VLA cameras are RGB too and the detector is the navigation camera's.

The gripper's reading tells the rest: a gripper at rest between ``gripper_holding_min_pct`` and
``gripper_holding_max_pct`` has its jaws stopped on something (fully closed is below, open above), so the object
is still in the hand, not in the box.

When the object is neither in its place nor in the box, :meth:`PlaceCheck.relocate` looks for it with the
navigation camera's depth: a detection of its class whose nearest points (``object_depth_band_m`` behind the
nearest) lie within ``search_radius_m`` of where it stood, outside the box: on the floor, lower, or lying on its
surface (knocked over: its visible height is less than ``lying_max_height_ratio`` of its mapped height).

:class:`PlaceStopRule` ends a learned policy's run as soon as the task is done (policies that have no ``done``):
see its docstring for the rule.

Nothing here knows of a simulator: it reads ``robot.read_nav_camera()``, the detector and the gripper's position.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass

import numpy as np

from anywherevla.perception.camera import backproject
from anywherevla.perception.detection import Detection
from anywherevla.robots.hermesbot_description import HermesBotGeometry
from anywherevla.robots.interface import CameraFrame

# Where a relocated object lies: on the floor, on something lower than where it stood (the deck, a lower
# surface), or on the surface it stood on
FLOOR, LOWER, SURFACE = "floor", "lower", "surface"


@dataclass
class PlaceCheckConfig:
    """How the place is verified with the navigation camera and the gripper, and how the learned phase stops."""

    # The box's volume, widened by this on every side (metres): calibration and detection-box slack
    box_margin_m: float = 0.03
    # An object standing in the box reaches this far above its rim (metres): the volume's top
    object_above_rim_m: float = 0.22
    # A detection is in the box when this fraction of its image box lies in the projected volume
    in_box_min_overlap: float = 0.6
    # Detections scoring less are not counted (the detector's false positives score low)
    in_box_min_score: float = 0.3
    # Frames looked at for the verdict, this far apart on the robot's clock (seconds)
    look_frames: int = 12
    look_period_s: float = 0.1
    # Frames with the object in the box needed for the verdict
    in_box_min_detections: int = 2
    # Gripper reading (0 closed .. 100 open) at rest between these: the jaws stopped on something, it holds it
    gripper_holding_min_pct: float = 15.0
    gripper_holding_max_pct: float = 90.0
    # The object is looked for this far around the place it was taken from (metres)
    search_radius_m: float = 1.2
    # Depth points needed for a detection to say where the object is, and the depth band behind its nearest
    # point that counts as the object (the rest of its image box is what lies behind it)
    found_min_points: int = 25
    object_depth_band_m: float = 0.08
    depth_min_m: float = 0.2
    depth_max_m: float = 3.0
    # Found this much lower than it stood (metres): it fell; with its centre below floor_max_height_m, to the floor
    fell_min_drop_m: float = 0.15
    floor_max_height_m: float = 0.25
    # Seen less tall than this fraction of its mapped height, on its surface: knocked over
    lying_max_height_ratio: float = 0.6
    # The learned phase's stop check: how often it looks (seconds of robot clock), after the gripper held
    # something at least gripper_hold_min_s and let go, and how many looks must see the object in the box
    stop_check_period_s: float = 1.0
    gripper_hold_min_s: float = 0.5
    # ... a gripper holding something is at rest: its reading changes slower than this (percent per second; an
    # opening or closing gripper passes through the holding range faster)
    gripper_still_max_pct_per_s: float = 15.0
    # ... and the first look comes this long after it let go (seconds): the object settles in the box and the
    # policy takes its arm back (the mission's stow from over the box would sweep the object out)
    stop_settle_s: float = 2.0
    stop_min_detections: int = 2

    def __post_init__(self):
        for name in ("box_margin_m", "object_above_rim_m", "look_period_s", "object_depth_band_m"):
            if getattr(self, name) < 0:
                raise ValueError(f"place_check.{name} must be >= 0, got {getattr(self, name)}")
        for name in ("look_frames", "in_box_min_detections", "found_min_points", "stop_min_detections"):
            if getattr(self, name) < 1:
                raise ValueError(f"place_check.{name} must be >= 1, got {getattr(self, name)}")
        if self.in_box_min_detections > self.look_frames:
            raise ValueError(
                f"place_check.in_box_min_detections ({self.in_box_min_detections}) exceeds look_frames "
                f"({self.look_frames}): the object could never be seen in the box"
            )
        if not 0.0 < self.in_box_min_overlap <= 1.0:
            raise ValueError(f"place_check.in_box_min_overlap must be in (0, 1], got {self.in_box_min_overlap}")
        if not 0.0 <= self.gripper_holding_min_pct < self.gripper_holding_max_pct <= 100.0:
            raise ValueError(
                "place_check.gripper_holding_min_pct < gripper_holding_max_pct, both in 0..100, got "
                f"{self.gripper_holding_min_pct} and {self.gripper_holding_max_pct}"
            )
        if self.stop_check_period_s <= 0 or self.search_radius_m <= 0:
            raise ValueError("place_check.stop_check_period_s and search_radius_m must be positive")


@dataclass(frozen=True)
class BoxLook:
    """What the navigation camera saw of the box: frames with the object in it, of how many."""

    hits: int
    frames: int
    best_score: float = 0.0

    def to_dict(self) -> dict:
        return {"in_box_frames": self.hits, "frames": self.frames, "best_score": round(self.best_score, 3)}


@dataclass(frozen=True)
class Relocation:
    """Where the object was found again (base frame), and how it lies."""

    position_base: np.ndarray
    num_points: int
    where: str  # "floor", "lower" (a lower surface, the deck), "surface" (where it stood)
    lying: bool  # seen less tall than it is: knocked over
    visible_height_m: float

    def to_dict(self) -> dict:
        return {
            "found_at_base": [round(float(v), 3) for v in self.position_base],
            "points": self.num_points,
            "where": self.where,
            "lying": self.lying,
            "visible_height_m": round(self.visible_height_m, 3),
        }


def box_volume_base(geometry: HermesBotGeometry, config: PlaceCheckConfig) -> tuple[np.ndarray, np.ndarray]:
    """The place box's volume in the base frame, (low xyz, high xyz): its inner footprint widened by the margin,
    from the deck up to ``object_above_rim_m`` above its rim."""
    g = geometry
    half = np.array(g.place_box_inner_m[:2]) / 2 + config.box_margin_m
    center = np.asarray(g.place_box_xy_m, dtype=float)
    rim = g.deck_height_m + 0.01 + g.place_box_inner_m[2]
    low = np.array([*(center - half), g.deck_height_m])
    high = np.array([*(center + half), rim + config.object_above_rim_m])
    return low, high


def box_region_px(frame: CameraFrame, geometry: HermesBotGeometry, config: PlaceCheckConfig):
    """The image box (x0, y0, x1, y1) of the place box's volume in ``frame``, clipped to the image; None when the
    volume is behind the camera or outside the image."""
    low, high = box_volume_base(geometry, config)
    corners = np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])])
    base_to_camera = np.linalg.inv(frame.camera_to_base)
    optical = corners @ base_to_camera[:3, :3].T + base_to_camera[:3, 3]
    if np.any(optical[:, 2] <= 1e-3):
        return None
    pixels = optical[:, :2] / optical[:, 2:3] * np.diag(frame.intrinsics)[:2] + frame.intrinsics[:2, 2]
    h, w = frame.depth_m.shape
    x0, y0 = np.clip(pixels.min(axis=0), 0, [w, h])
    x1, y1 = np.clip(pixels.max(axis=0), 0, [w, h])
    if x1 - x0 < 1 or y1 - y0 < 1:
        return None
    return float(x0), float(y0), float(x1), float(y1)


def overlap_fraction(box_xyxy, region_xyxy) -> float:
    """The fraction of ``box_xyxy``'s area inside ``region_xyxy``."""
    x0, y0, x1, y1 = box_xyxy
    area = max(x1 - x0, 0.0) * max(y1 - y0, 0.0)
    if area <= 0:
        return 0.0
    ix = max(min(x1, region_xyxy[2]) - max(x0, region_xyxy[0]), 0.0)
    iy = max(min(y1, region_xyxy[3]) - max(y0, region_xyxy[1]), 0.0)
    return ix * iy / area


class PlaceCheck:
    """The place's verification on one robot: ``robot`` (``read_nav_camera``, ``clock``), the navigation camera's
    ``detector``, the robot's description ``geometry``."""

    def __init__(
        self, robot, detector, config: PlaceCheckConfig | None = None, geometry: HermesBotGeometry | None = None
    ):
        self.robot = robot
        self.detector = detector
        self.config = config or PlaceCheckConfig()
        self.geometry = geometry or HermesBotGeometry()

    # ----- the gripper ------------------------------------------------------------------------------
    def holding(self, gripper_pct: float) -> bool:
        """Whether a gripper at rest reading ``gripper_pct`` has its jaws on something."""
        c = self.config
        return c.gripper_holding_min_pct <= float(gripper_pct) <= c.gripper_holding_max_pct

    # ----- the box ----------------------------------------------------------------------------------
    def in_box_score(self, class_name: str) -> float:
        """One navigation frame: the best score of a detection of ``class_name`` inside the box (0: none)."""
        c = self.config
        frame = self.robot.read_nav_camera()
        region = box_region_px(frame, self.geometry, c)
        if region is None:
            return 0.0
        best = 0.0
        for d in self.detector.detect(frame.rgb, [class_name]):
            if d.class_name != class_name or d.score < c.in_box_min_score:
                continue
            if overlap_fraction(d.box_xyxy, region) >= c.in_box_min_overlap:
                best = max(best, float(d.score))
        return best

    def look_in_box(self, class_name: str) -> BoxLook:
        """``look_frames`` frames, ``look_period_s`` apart: in how many the object is seen in the box."""
        c = self.config
        hits, best = 0, 0.0
        for k in range(c.look_frames):
            if k:
                self.robot.clock.sleep(c.look_period_s)
            score = self.in_box_score(class_name)
            hits += score > 0
            best = max(best, score)
        return BoxLook(hits, c.look_frames, best)

    def in_box(self, look: BoxLook) -> bool:
        return look.hits >= self.config.in_box_min_detections

    # ----- where did it go --------------------------------------------------------------------------
    def relocate(self, class_name: str, place_base, height_m: float) -> Relocation | None:
        """The object found with depth within ``search_radius_m`` of ``place_base`` (where it stood, base frame),
        outside the box, over ``look_frames`` frames (the one with most points); None when not seen."""
        c = self.config
        place = np.asarray(place_base, dtype=float)
        low, high = box_volume_base(self.geometry, c)
        best: np.ndarray | None = None
        for k in range(c.look_frames):
            if k:
                self.robot.clock.sleep(c.look_period_s)
            frame = self.robot.read_nav_camera()
            for d in self.detector.detect(frame.rgb, [class_name]):
                if d.class_name != class_name or d.score < c.in_box_min_score:
                    continue
                points = self._object_points(frame, d, place, low, high)
                if len(points) >= c.found_min_points and (best is None or len(points) > len(best)):
                    best = points
        if best is None:
            return None
        position = np.median(best, axis=0)
        top, bottom = np.percentile(best[:, 2], [95, 5])
        return self.found_at(position, place[2], float(top - bottom), height_m, len(best))

    def found_at(self, position_base, place_z_m: float, visible_height_m: float, height_m: float, num_points=0):
        """A :class:`Relocation` of an object seen at ``position_base``, ``visible_height_m`` tall, that stood with
        its centre ``place_z_m`` high and is ``height_m`` tall: on the floor, lower, or on its surface (lying
        when seen much less tall than it is)."""
        c = self.config
        z = float(position_base[2])
        where = FLOOR if z < c.floor_max_height_m else LOWER if z < place_z_m - c.fell_min_drop_m else SURFACE
        lying = where == SURFACE and visible_height_m < c.lying_max_height_ratio * height_m
        return Relocation(np.asarray(position_base, dtype=float), num_points, where, bool(lying), visible_height_m)

    def _object_points(self, frame: CameraFrame, detection: Detection, place, low, high) -> np.ndarray:
        """The detection's nearest depth points (base frame), those within the search radius and not in the box."""
        c = self.config
        points, _ = backproject(frame.depth_m, frame.intrinsics, 1, detection.box_xyxy, c.depth_min_m, c.depth_max_m)
        if len(points) == 0:
            return points
        nearest = np.percentile(points[:, 2], 5)
        points = points[points[:, 2] <= nearest + c.object_depth_band_m]
        points = points @ frame.camera_to_base[:3, :3].T + frame.camera_to_base[:3, 3]
        in_box = np.all((points >= low) & (points <= high), axis=1)
        near = np.linalg.norm(points - place, axis=1) <= c.search_radius_m
        return points[near & ~in_box]


@dataclass
class PlaceStopRule:
    """``should_stop`` for a policy that does not say when it is done: stop once the object is in the box.

    The rule: the check is armed once the gripper has held something (its reading in the holding range and
    changing slower than ``gripper_still_max_pct_per_s``: at rest on an object) for ``gripper_hold_min_s`` of
    robot clock, and has since let go (its reading out of that range: opened, or closed fully). From
    ``stop_settle_s`` later on, every ``stop_check_period_s``, while the gripper does not hold anything, one
    navigation frame is looked at; once ``stop_min_detections`` of those looks saw the object in the box, the run
    stops. A regrasp (the gripper holding again) disarms it. Each look is one frame and one detection; with
    ``submit`` (the executor's) it runs off the control loop, and its answer is counted at the first call after
    it is done (the next look starts ``stop_check_period_s`` after the last one started, and never while one is
    out): a detector that takes a second then never holds the arm's commands. Without ``submit`` it runs inside
    the call. The full verdict (:meth:`PlaceCheck.look_in_box`) comes after the run.
    """

    check: PlaceCheck
    class_name: str
    submit: Callable[[Callable[[], float]], Future] | None = None
    pending: Future | None = None  # the look out now
    held_since_s: float | None = None
    armed: bool = False
    next_look_s: float = -math.inf
    hits: int = 0
    looks: int = 0
    stopped_at_s: float | None = None
    last: tuple[float, float] | None = None  # (time, gripper reading) of the previous call

    def __call__(self, observation: dict) -> bool:
        c = self.check.config
        now = self.check.robot.clock.now()
        gripper = float(observation["gripper.pos"])
        previous, self.last = self.last, (now, gripper)
        if previous is not None and now > previous[0]:
            moving = abs(gripper - previous[1]) / (now - previous[0]) > c.gripper_still_max_pct_per_s
        else:
            moving = False
        if self.check.holding(gripper) and moving:
            return False  # passing through the holding range: neither holding nor let go
        if self.check.holding(gripper):
            self.held_since_s = now if self.held_since_s is None else self.held_since_s
            if self.armed:  # holding again: a regrasp; start over (a look out now is not counted)
                self.armed, self.hits, self.pending = False, 0, None
            return False
        if self.held_since_s is not None and now - self.held_since_s >= c.gripper_hold_min_s:
            self.armed = True
            self.next_look_s = now + c.stop_settle_s
        self.held_since_s = None
        if self.pending is not None:
            if not self.pending.done():
                return False
            look, self.pending = self.pending, None
            if self.armed and self._count(look.result() > 0):
                self.stopped_at_s = now
                return True
        if not self.armed or now < self.next_look_s:
            return False
        self.next_look_s = now + c.stop_check_period_s
        if self.submit is not None:
            self.pending = self.submit(lambda: self.check.in_box_score(self.class_name))
            return False
        if self._count(self.check.in_box_score(self.class_name) > 0):
            self.stopped_at_s = now
            return True
        return False

    def _count(self, hit: bool) -> bool:
        """One look's answer counted; True once enough looks saw the object in the box."""
        self.looks += 1
        self.hits += hit
        return self.hits >= self.check.config.stop_min_detections

    def to_dict(self) -> dict:
        stopped = self.stopped_at_s is not None
        return {"stop_looks": self.looks, "stop_in_box_looks": self.hits, "stopped_by_check": stopped}
