import math

import numpy as np
import pytest

from anywherevla.navigation.mapping.semantic_map import SemanticFrame, SemanticMap, SemanticMapConfig
from anywherevla.perception.detection import Detection
from anywherevla.robots.interface import LidarScan
from anywherevla.sim.simulator import HermesBotSimulation
from anywherevla.sim.world import parse_world
from tests.navigation.mapping.sim_frames import sim_frame


def table_world(start, yaw_deg, objects=None):
    return parse_world(
        {
            "name": "table_room",
            "rooms": [{"name": "r", "min": [0, 0], "max": [8, 6]}],
            "furniture": [{"name": "t", "type": "table", "center": [4, 3], "size_m": [0.8, 0.8, 0.75]}],
            "objects": objects or [{"class": "bottle", "on": "t", "offset_m": [0, 0]}],
            "robot": {"start": {"xy": start, "yaw_deg": yaw_deg}},
        }
    )


def observe(semantic_map, start, yaw_deg, frames=10, objects=None):
    sim = HermesBotSimulation(table_world(start, yaw_deg, objects))
    for _ in range(frames):
        sim.step(0.1)
        semantic_map.update(sim_frame(sim))
    truth = sim.object_positions()
    sim.close()
    return truth


def test_bottle_seen_from_two_sides_has_higher_coverage():
    one_side, two_sides = SemanticMap(), SemanticMap()
    truth = observe(one_side, [2.2, 3.0], 0)
    observe(two_sides, [2.2, 3.0], 0)
    observe(two_sides, [5.8, 3.0], 180)
    a, b = one_side.aggregate(), two_sides.aggregate()
    assert len(a) == 1 and len(b) == 1  # one object, not one per side
    assert b[0].coverage > a[0].coverage + 0.3
    assert b[0].confidence > a[0].confidence
    assert a[0].coverage == pytest.approx(140 / 360, abs=0.03)
    assert np.linalg.norm(b[0].centroid[:2] - truth[0][:2]) < 0.05
    assert b[0].class_name == "bottle" and b[0].num_views == 20


def test_ids_are_stable_and_confidence_rises_with_views():
    semantic_map = SemanticMap()
    sim = HermesBotSimulation(
        table_world(
            [2.2, 3.0],
            0,
            objects=[
                {"class": "bottle", "on": "t", "offset_m": [0.0, 0.25]},
                {"class": "cup", "on": "t", "offset_m": [0.0, -0.25]},
            ],
        )
    )
    history = []
    for _ in range(30):
        sim.step(0.1)
        semantic_map.update(sim_frame(sim))
        history.append({o.class_name: (o.id, o.confidence) for o in semantic_map.aggregate()})
    ids = {name for h in history for name in h}
    assert ids == {"bottle", "cup"}
    for name in ids:
        seen = [h[name] for h in history if name in h]
        assert len({i for i, _ in seen}) == 1  # same id at every aggregation
        confidences = [c for _, c in seen]
        assert confidences[-1] > confidences[0]
    assert semantic_map.best("bottle").id != semantic_map.best("cup").id
    assert semantic_map.best("bottle", min_confidence=0.99) is None
    assert semantic_map.best("sofa") is None
    sim.close()


def _synthetic_frame(points, detections, pose_stamp=0.0, scan_stamp=0.0, ring=None, azimuth=None):
    n = len(points)
    ring = np.full(n, 8) if ring is None else ring
    azimuth = np.zeros(n) if azimuth is None else azimuth
    scan = LidarScan(
        np.asarray(points, np.float32),
        np.asarray(ring, np.uint8),
        np.asarray(azimuth, np.float32),
        scan_stamp,
        np.eye(4),
    )
    # camera looking along the LiDAR's x axis: optical z = lidar x, optical x = -lidar y, optical y = -lidar z
    lidar_to_camera = np.array([[0, -1, 0, 0], [0, 0, -1, 0], [1, 0, 0, 0], [0, 0, 0, 1]], dtype=float)
    K = np.array([[300.0, 0, 320], [0, 300.0, 240], [0, 0, 1]])
    return SemanticFrame(scan, detections, (640, 480), K, lidar_to_camera, np.eye(4), pose_stamp)


def _cluster_points(n=60, seed=0):
    rng = np.random.default_rng(seed)
    return np.array([2.0, 0.0, 0.0]) + rng.normal(0, 0.02, size=(n, 3))


GOOD = Detection("bottle", 0.8, (300.0, 220.0, 340.0, 260.0))


def test_bad_inputs_are_dropped_and_counted():
    m = SemanticMap(SemanticMapConfig(densify_interpolants=0, voxel_size_m=0.001), classes=["bottle"])
    pts = _cluster_points()
    assert m.update(_synthetic_frame(np.zeros((0, 3)), [GOOD])) == 0
    assert m.stats["frames_dropped_empty_scan"] == 1
    nan_points = pts.copy()
    nan_points[:5] = np.nan
    nan_points[5] = np.inf
    assert m.update(_synthetic_frame(nan_points, [GOOD])) == 1
    assert m.stats["points_dropped_nonfinite"] == 6
    assert m.update(_synthetic_frame(np.full((10, 3), np.nan), [GOOD])) == 0  # all points bad: empty
    assert m.stats["frames_dropped_empty_scan"] == 2
    bad_detections = [
        Detection("bottle", 0.8, (700.0, 10.0, 760.0, 40.0)),  # outside the image
        Detection("bottle", 0.8, (320.0, 240.0, 320.0, 260.0)),  # zero width
        Detection("bottle", math.nan, (300.0, 220.0, 340.0, 260.0)),  # no score
        Detection("bottle", 0.8, (300.0, math.nan, 340.0, 260.0)),  # NaN box
        Detection("giraffe", 0.8, (300.0, 220.0, 340.0, 260.0)),  # not a mapped class
        Detection("", 0.8, (300.0, 220.0, 340.0, 260.0)),
        Detection("bottle", 0.8, (0.0, 0.0, 10.0, 10.0)),  # a corner with no points
    ]
    assert m.update(_synthetic_frame(pts, bad_detections)) == 0
    for key in (
        "detections_dropped_outside_image",
        "detections_dropped_empty_box",
        "detections_dropped_bad_score",
        "detections_dropped_bad_box",
        "detections_dropped_too_few_points",
    ):
        assert m.stats[key] == 1, key
    assert m.stats["detections_dropped_unknown_class"] == 2
    stale = _synthetic_frame(pts, [GOOD], pose_stamp=1.0, scan_stamp=2.0)  # pose older than the scan
    assert m.update(stale) == 0 and m.stats["frames_dropped_stale_pose"] == 1
    bad_transform = _synthetic_frame(pts, [GOOD])
    object.__setattr__(bad_transform, "lidar_to_world", np.full((4, 4), np.nan))
    assert m.update(bad_transform) == 0 and m.stats["frames_dropped_bad_lidar_to_world"] == 1
    # the map is intact: the one good frame's points and nothing else
    assert m.num_points("bottle") == len(pts) - 6
    assert m.class_names() == ["bottle"]


def test_depth_gate_keeps_the_nearest_surface():
    m = SemanticMap(SemanticMapConfig(densify_interpolants=0, voxel_size_m=0.01, dbscan_min_points=5, min_views=1))
    near = _cluster_points(40)
    wall = np.array([3.0, 0.0, 0.0]) + np.random.default_rng(1).uniform(-0.05, 0.05, size=(40, 3))
    m.update(_synthetic_frame(np.concatenate([near, wall]), [GOOD]))
    (obj,) = m.aggregate()
    assert obj.centroid[0] == pytest.approx(2.0, abs=0.03)  # the wall 1 m behind is gated out
