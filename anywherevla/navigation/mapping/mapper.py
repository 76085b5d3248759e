"""The mapping loop on a robot: scans into the grids, camera frames and detections into the semantic map.

``Mapper.step()`` is the mapping loop's cycle (the executor runs it once per rotation; a caller may also
step it). It uses the common robot interface only (scan, navigation camera, pose), so it runs unchanged
on the real robot and in the simulator. With a :class:`~anywherevla.perception.detection_worker.DetectionWorker`
the detector works in its own loop: a due camera frame enters the depth and camera grids at once and goes
to the worker; its boxes enter the semantic map at a later step, with the scan and the poses of the frame's
capture time. Without one, the detector runs inside the step. A step, a snapshot, an aggregation and new
classes hold ``lock``, so the loops and the mission's thread may use the mapper at once.

Every rotation the robot delivered since the last step enters the grids once, oldest first, de-skewed
(:mod:`.deskew`; a LiDAR odometry that de-skewed it for its registration hands that over, so a rotation is
de-skewed once) and placed with the pose at its stamp (``pose_source.pose_at``): a scan placed with the
pose of the moment it is used lands where the robot has turned to since. A rotation stamped after the
newest pose the source knows waits for the next step; one older than the pose history is dropped and
counted, except the first step's (the robot's newest rotation, captured up to a rotation before the pose
source's first pose), which is placed with that first pose. The navigation camera's frame is placed with the
pose at its own capture time likewise.
"""

from __future__ import annotations

import threading
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass, field

from anywherevla.navigation.footprint import FootprintConfig
from anywherevla.navigation.mapping.deskew import deskew_scan, rotation_motion
from anywherevla.navigation.mapping.grids import GridConfig, GridSnapshot, NavigationGrids
from anywherevla.navigation.mapping.semantic_map import SemanticFrame, SemanticMap, SemanticMapConfig, normalize_class
from anywherevla.perception.detection import Detector
from anywherevla.robots.interface import LidarScan, Pose2D


@dataclass
class MapperConfig:
    # Semantic-map frames (camera + detections + the latest scan). The paper runs the map at 15 Hz;
    # here one frame per LiDAR rotation (10 Hz) at most.
    camera_period_s: float = 0.1
    # De-skew each rotation with its points' times before the grids and the tracker use it (off: a
    # rotation is used as if seen at one instant; kept to measure what the skew costs the map).
    deskew_scans: bool = True
    # Place each rotation and camera frame with the pose at its capture time (off: with the newest pose, as
    # if captured when used; kept to measure what that costs the map).
    place_at_capture_time: bool = True
    # Placed rotations kept for consumers in other loops (the people tracker): 2 s of the VLP-16's 10 Hz.
    placed_scans_kept: int = 20
    semantic: SemanticMapConfig = field(default_factory=SemanticMapConfig)
    grids: GridConfig = field(default_factory=GridConfig)


@dataclass(frozen=True)
class PlacedScan:
    """A rotation as the grids used it: de-skewed to its stamp, and the base pose (map frame) at that stamp."""

    scan: LidarScan
    pose: Pose2D


class Mapper:
    def __init__(
        self,
        robot,
        detector: Detector,
        pose_source,
        classes: list[str],
        config: MapperConfig | None = None,
        footprint: FootprintConfig | None = None,
        detection=None,
    ):
        """robot: the robot interface; pose_source: a :class:`~anywherevla.navigation.localization.PoseSource`
        (``update() -> Pose2D`` in the map frame, ``history`` and ``pose_at(t)``); footprint: the robot's (the
        grids' obstacle height band), as the mission's config gives it; detection: a ``DetectionWorker`` on
        ``detector`` run by the executor's detection loop (None: detect inside the step)."""
        from anywherevla.perception.detection_worker import SharedDetector

        self.robot = robot
        self.detection = detection
        self.detector = detector if detection is None else SharedDetector(detection)
        self.lock = threading.RLock()
        # Frames are sent to the detector only while this is True (the manipulate phase pauses it).
        self.detecting = True
        self.pose_source = pose_source
        self.classes = list(classes)
        self.config = config or MapperConfig()
        self.semantic_map = SemanticMap(self.config.semantic, classes=self.classes)
        self.grids = NavigationGrids(self.config.grids, footprint)
        self.pose: Pose2D | None = None
        self.placed: list[PlacedScan] = []  # the rotations the last step placed, oldest first
        self.recent: deque[PlacedScan] = deque(maxlen=self.config.placed_scans_kept)  # the newest placed
        self.newest_scan_stamp_s: float | None = None  # capture time of the newest rotation placed
        self._last_scan_seq: int | None = None
        self._last_camera_s = float("-inf")
        self._last_camera_seq: int | None = None
        self.stats: Counter[str] = Counter()
        # Called with the mapper after every step that used a new scan (progress displays, evaluation).
        self.listeners: list[Callable[[Mapper], None]] = []

    def _detect(self, camera) -> list:
        """The detector's boxes on the frame; a detector that reads whole RGB-D frames (``detect_frame``) is
        given the frame, so an image it does not look at is never asked for."""
        detect_frame = getattr(self.detector, "detect_frame", None)
        if detect_frame is not None:
            return detect_frame(camera, self.classes)
        return self.detector.detect(camera.rgb, self.classes)

    def add_classes(self, names) -> None:
        """Also look for these free-text names (a new command's target and references)."""
        with self.lock:
            for name in names:
                if name not in self.classes:
                    self.classes.append(name)
                if self.semantic_map.classes is not None:
                    self.semantic_map.classes.add(normalize_class(name))

    def step(self) -> bool:
        """Integrate what is new since the last call; True when a new scan was used."""
        with self.lock:
            self.pose = self.pose_source.update()
            self.placed = self._place_new_scans()
            self.recent.extend(self.placed)
            self._integrate_detections()
            if not self.placed:
                return False
            latest = self.placed[-1]
            self.newest_scan_stamp_s = latest.scan.stamp_s
            now = self.robot.clock.now()
            due = now - self._last_camera_s >= self.config.camera_period_s - 1e-9
            if due and self.detecting and (self.detection is None or not self.detection.busy):
                self._use_camera(latest, now)
        for listener in self.listeners:
            listener(self)
        return True

    def _use_camera(self, latest: PlacedScan, now: float) -> None:
        """The navigation camera's newest frame into the depth and camera grids, and to the detector (its
        boxes into the semantic map with this rotation and the frame's pose)."""
        camera = self.robot.read_nav_camera()
        camera_pose = self._pose_at_capture(camera.stamp_s)
        if camera.seq == self._last_camera_seq or camera_pose is None:
            return
        self._last_camera_s, self._last_camera_seq = now, camera.seq
        self.stats["camera_frames"] += 1
        camera_to_world = camera_pose.as_matrix() @ camera.camera_to_base
        self.grids.update_depth(camera.depth_m, camera.intrinsics, camera_to_world, (camera_pose.x, camera_pose.y))
        self.grids.update_camera(camera_to_world)
        if self.detection is None:
            self._add_frame(camera, self._detect(camera), latest, camera_pose)
        else:
            self.detection.submit(camera, self.classes, (latest, camera_pose))

    def _integrate_detections(self) -> None:
        if self.detection is None:
            return
        for job, detections in self.detection.take_ready():
            latest, camera_pose = job.context
            self._add_frame(job.frame, detections, latest, camera_pose)

    def _add_frame(self, camera, detections, latest: PlacedScan, camera_pose: Pose2D) -> None:
        self.stats["detections"] += len(detections)
        self.semantic_map.update(SemanticFrame.from_sensors(latest.scan, camera, detections, latest.pose, camera_pose))

    def placed_after(self, seq: int | None) -> list[PlacedScan]:
        """The placed rotations kept (:attr:`recent`) newer than ``seq`` (None: all), oldest first."""
        with self.lock:
            return [p for p in self.recent if seq is None or p.scan.seq > seq]

    def aggregate(self) -> None:
        """Aggregate the semantic map now (Algorithm 1's clustering), between two mapping steps."""
        with self.lock:
            self.semantic_map.aggregate()

    def _place_new_scans(self) -> list[PlacedScan]:
        """Every rotation not yet placed whose pose is known, oldest first, into the grids (the first step
        starts from the robot's newest rotation)."""
        first = self._last_scan_seq is None
        scans = self.robot.read_scans(-1 if first else self._last_scan_seq)
        if first:
            scans = scans[-1:]
        history = self.pose_source.history
        placed = []
        for scan in scans:
            if not history.covers(scan.stamp_s) and scan.stamp_s > history.newest_s:
                break  # the pose source has not reached this rotation's time yet: next step
            self._last_scan_seq = scan.seq
            pose = self._pose_at_capture(scan.stamp_s)
            if pose is None and first and len(history):
                pose = history.pose_at(history.oldest_s)
            if pose is None:
                self.stats["scans_dropped_before_pose_history"] += 1
                continue
            if self.config.deskew_scans and scan.point_time_s is not None:
                scan = self._deskewed(scan)
            self.grids.update_scan(scan, pose.as_matrix() @ scan.lidar_to_base)
            self.stats["scans"] += 1
            placed.append(PlacedScan(scan, pose))
        return placed

    def _deskewed(self, scan: LidarScan) -> LidarScan:
        """The rotation de-skewed: as the pose source's registration de-skewed it when it did (KISS-ICP), else
        here with the motion of the pose history over the rotation's times (unchanged when that is unknown)."""
        shared = getattr(self.pose_source, "deskewed_scan", None)
        deskewed = shared(scan.seq) if shared is not None else None
        if deskewed is None:
            motion = rotation_motion(scan, self.pose_source.pose_at)
            if motion is None:
                return scan
            deskewed = deskew_scan(scan, motion)
        self.stats["scans_deskewed"] += 1
        return deskewed

    def _pose_at_capture(self, stamp_s: float) -> Pose2D | None:
        """The pose to place a sample captured at ``stamp_s`` with (None: the history does not reach it)."""
        if not self.config.place_at_capture_time:
            return self.pose
        history = self.pose_source.history
        return self.pose_source.pose_at(stamp_s) if history.covers(stamp_s) else None

    def snapshot(self) -> GridSnapshot:
        with self.lock:
            return self.grids.snapshot()

    def map_stats(self) -> dict[str, int]:
        """Everything counted so far, including the inputs dropped by the map and the grids."""
        return {
            **self.stats,
            **{f"semantic.{k}": v for k, v in self.semantic_map.stats.items()},
            **{f"grids.{k}": v for k, v in self.grids.stats.items()},
        }
