import math

import numpy as np

from anywherevla.navigation.mapping.grids import FREE, OCCUPIED, UNKNOWN, GridConfig, NavigationGrids
from anywherevla.robots.interface import LidarScan
from anywherevla.sim.simulator import HermesBotSimulation
from anywherevla.sim.world import parse_world
from tests.sim.helpers import one_room_world


def _spin_and_map(sim, grids, turns=40):
    for _ in range(turns):
        sim.set_base_velocity(0.0, 0.8)
        sim.step(0.1)
        scan = sim.scan()
        pose = sim.true_pose().as_matrix()
        grids.update_scan(scan, pose @ scan.lidar_to_base)
        grids.update_camera(pose @ sim.camera_to_base("nav"))


def test_walls_occupied_inside_free_outside_unknown():
    sim = HermesBotSimulation(parse_world(one_room_world()))  # room 6 x 4 m, robot at (2, 2)
    grids = NavigationGrids()
    _spin_and_map(sim, grids)
    snap = grids.snapshot()
    occ = snap.occupancy
    xy = snap.cell_to_world(np.stack(np.indices(occ.shape), axis=-1))
    inside = (xy[..., 0] > 0.3) & (xy[..., 0] < 5.7) & (xy[..., 1] > 0.3) & (xy[..., 1] < 3.7)
    outside = (xy[..., 0] < -0.2) | (xy[..., 0] > 6.2) | (xy[..., 1] < -0.2) | (xy[..., 1] > 4.2)
    assert np.mean(occ[inside] == FREE) > 0.9
    assert not np.any(occ[outside] == FREE)  # beams never clear behind walls
    for wall_xy in ([6.0, 2.0], [0.0, 1.0], [3.0, 4.0], [3.0, 0.0]):
        r, c = snap.world_to_cell(wall_xy)
        assert OCCUPIED in occ[r - 1 : r + 2, c - 1 : c + 2], wall_xy
    r, c = snap.world_to_cell([2.0, 2.0])
    assert occ[r, c] == FREE
    # round trip of the cell maths
    assert np.allclose(snap.cell_to_world(snap.world_to_cell([1.23, 2.34])), [1.24, 2.32], atol=snap.resolution_m)
    sim.close()


def test_camera_coverage_is_the_wedge_and_stops_at_walls():
    world = parse_world(one_room_world(robot={"start": {"xy": [4.8, 2.0], "yaw_deg": 0}}))  # wall 1.15 m ahead
    sim = HermesBotSimulation(world)
    grids = NavigationGrids()
    sim.step(0.1)
    scan = sim.scan()
    pose = sim.true_pose().as_matrix()
    for _ in range(5):
        grids.update_scan(scan, pose @ scan.lidar_to_base)
    grids.update_camera(pose @ sim.camera_to_base("nav"))
    snap = grids.snapshot()
    seen_xy = snap.cell_to_world(np.argwhere(snap.camera_seen))
    camera_xy = (pose @ sim.camera_to_base("nav"))[:2, 3]
    rel = seen_xy - camera_xy
    dist = np.linalg.norm(rel, axis=1)
    bearing = np.degrees(np.arctan2(rel[:, 1], rel[:, 0]))
    assert len(seen_xy) > 50
    assert dist.max() <= 1.8 + snap.resolution_m and dist.min() >= 0.2 - snap.resolution_m
    assert np.abs(bearing[dist > 0.6]).max() <= 35 + 6  # cells near the apex are coarse in angle
    assert seen_xy[:, 0].max() <= 6.05 + snap.resolution_m  # nothing behind the wall
    state = snap.coverage_state()
    assert np.all(state[~snap.camera_seen] == UNKNOWN)
    sim.close()


def test_grids_grow_with_the_robot_and_keep_what_they_knew():
    grids = NavigationGrids(GridConfig(max_clear_range_m=3.0, grow_margin_m=1.0))
    az = np.arange(0, 360, 1.0)
    ring = np.full(len(az), 7)
    wall = np.stack([2.04 * np.cos(np.radians(az)), 2.04 * np.sin(np.radians(az)), np.zeros_like(az)], axis=1)
    scan = LidarScan(wall.astype(np.float32), ring.astype(np.uint8), az.astype(np.float32), 0.0, np.eye(4))
    lift = np.eye(4)
    lift[2, 3] = 0.5  # a LiDAR 0.5 m above the floor: the ring at 0 deg stays inside the height band
    grids.update_scan(scan, lift)
    first = grids.snapshot()
    r, c = first.world_to_cell([2.04, 0.0])
    assert first.occupancy[r, c] == OCCUPIED
    far = lift.copy()
    far[:2, 3] = [20.0, -15.0]
    grids.update_scan(scan, far)
    second = grids.snapshot()
    assert second.shape[0] > first.shape[0] and second.shape[1] > first.shape[1]
    r, c = second.world_to_cell([2.04, 0.0])
    assert second.occupancy[r, c] == OCCUPIED  # still there after the arrays grew
    r, c = second.world_to_cell([22.04, -15.0])
    assert second.occupancy[r, c] == OCCUPIED


def test_bad_scans_are_counted_not_fatal():
    grids = NavigationGrids()
    empty = LidarScan(np.zeros((0, 3), np.float32), np.zeros(0, np.uint8), np.zeros(0, np.float32), 0.0, np.eye(4))
    grids.update_scan(empty, np.eye(4))
    pts = np.array([[1.0, 0.0, 0.0], [np.nan, 0.0, 0.0], [np.inf, 1.0, 1.0]], np.float32)
    grids.update_scan(LidarScan(pts, np.array([7, 7, 7], np.uint8), np.zeros(3, np.float32), 0.0, np.eye(4)), np.eye(4))
    grids.update_scan(LidarScan(pts, np.array([7], np.uint8), np.zeros(1, np.float32), 0.0, np.eye(4)), np.eye(4))
    grids.update_camera(np.full((4, 4), math.nan))
    assert grids.stats["scans_dropped_empty"] == 1
    assert grids.stats["points_dropped_nonfinite"] == 2
    assert grids.stats["scans_dropped_malformed"] == 1
    assert grids.stats["camera_poses_dropped"] == 1
    assert grids.stats["scans"] == 1
