import math

import numpy as np
import pytest

from anywherevla.navigation.approach import ApproachConfig, approach_pose
from anywherevla.navigation.footprint import FootprintConfig
from anywherevla.navigation.mapping.grids import FREE, OCCUPIED, UNKNOWN, GridSnapshot, NavigationGrids
from anywherevla.robots.arm_kinematics import ArmKinematics
from anywherevla.sim.plane_geometry import distance_to_polygon
from anywherevla.sim.simulator import HermesBotSimulation
from anywherevla.sim.tour import free_space_grid
from anywherevla.sim.world import load_world

RES = 0.08


def grid_with_table(table_cells=(slice(40, 50), slice(40, 55))):
    state = np.full((100, 100), FREE, dtype=np.int8)
    state[table_cells] = OCCUPIED
    state[:5] = UNKNOWN
    return GridSnapshot(state, np.full(state.shape, 0.5, np.float32), state != UNKNOWN, (0.0, 0.0), RES)


def test_pose_faces_the_nearest_edge_at_the_standoff():
    grid = grid_with_table()  # table x 3.2..4.4, y 3.2..4.0
    obj = np.array([3.8, 3.3, 0.85])  # 0.1 m inside the south edge
    result = approach_pose(obj, grid)
    assert result.success, result.reason
    assert result.edge_normal_xy == pytest.approx([0.0, -1.0], abs=0.05)
    assert result.pose.yaw == pytest.approx(math.pi / 2, abs=math.radians(6))  # facing north, at the table
    standoff = 3.2 - result.pose.y
    assert standoff >= FootprintConfig().radius_m
    assert 0.05 <= result.reach_m <= 0.42


def test_slides_along_the_edge_when_the_middle_is_blocked():
    grid = grid_with_table()
    grid.occupancy[34, 45] = OCCUPIED  # a post just in front of the object
    result = approach_pose(np.array([3.8, 3.3, 0.85]), grid)
    assert result.success, result.reason
    assert abs(result.pose.x - 3.8) >= 0.1  # slid sideways


def test_fails_with_a_reason_when_everything_fails():
    grid = grid_with_table()
    result = approach_pose(np.array([3.8, 3.6, 0.85]), grid)  # 0.4 m deep from every edge: out of reach
    assert not result.success and "out of reach" in result.reason and result.candidates_checked > 0
    nothing = approach_pose(np.array([1.0, 1.0, 0.85]), grid)
    assert not nothing.success and "no support surface" in nothing.reason
    blocked = approach_pose(np.array([3.8, 3.3, 0.85]), grid, path_check=lambda xy: np.zeros(len(xy), bool))
    assert not blocked.success and "no path" in blocked.reason


def _map_around(sim, viewpoints, table_xy):
    """Put the robot at each viewpoint and spin once there, mapping with the true pose."""
    adr = [sim.model.jnt_qposadr[sim.model.joint(j).id] for j in ("base_x", "base_y", "base_yaw")]
    grids = NavigationGrids()
    for viewpoint_xy in viewpoints:
        sim.data.qpos[adr[0]], sim.data.qpos[adr[1]] = viewpoint_xy
        sim.data.qpos[adr[2]] = math.atan2(table_xy[1] - viewpoint_xy[1], table_xy[0] - viewpoint_xy[0])
        sim.step(0.3)
        for _ in range(45):  # one turn at 1.5 rad/s
            sim.set_base_velocity(0.0, 1.5)
            sim.step(0.1)
            scan = sim.scan()
            grids.update_scan(scan, sim.true_pose().as_matrix() @ scan.lidar_to_base)
    return grids.snapshot()


def _nearest_edge_normal(table, xy):
    """Outward normal (world) of the table edge nearest to a point on it."""
    yaw = math.radians(table.yaw_deg)
    rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    local = rot.T @ (np.asarray(xy) - np.asarray(table.center))
    half = np.array(table.size_m[:2]) / 2
    axis = int(np.argmin(half - np.abs(local)))
    normal = np.zeros(2)
    normal[axis] = np.sign(local[axis])
    return rot @ normal


@pytest.mark.parametrize("world_name", ["apartment", "lab"])
def test_approach_poses_put_table_objects_in_reach(world_name):
    ik = ArmKinematics()
    tried = 0
    for seed in range(10):
        world = load_world(world_name, seed=seed, radius_m=6.0)
        targets = [o for o in world.objects if world.furniture_by_name(o.on).type in ("table", "desk")]
        if not targets:
            continue
        obj = targets[0]
        table = world.furniture_by_name(obj.on)
        truth = world.object_position(obj)
        free, clearance = free_space_grid(world)
        lo = world.bounds()[0]
        # a free viewpoint 1.2-2 m from the object
        cells = np.argwhere(free)
        xy = (cells[:, ::-1] + 0.5) * 0.1 + lo
        d = np.linalg.norm(xy - truth[:2], axis=1)
        room = world.room_at(truth[:2])
        same_room = np.array([room.contains(p, margin_m=0.3) for p in xy])
        far = xy[np.argmin(np.where(same_room, np.abs(d - 1.5), np.inf))]
        front = truth[:2] + _nearest_edge_normal(table, truth[:2]) * 1.2  # where the robot would look from
        near = xy[np.argmin(np.where(same_room, np.linalg.norm(xy - front, axis=1), np.inf))]
        sim = HermesBotSimulation(world)
        grid = _map_around(sim, [far, near], truth[:2])
        sim.close()
        estimate = truth + np.random.default_rng(seed).normal(0, 0.02, 3)  # a semantic-map centroid's error
        result = approach_pose(estimate, grid)
        assert result.success, f"{world_name} seed {seed} {obj.cls} on {obj.on}: {result.reason}"
        base = np.array([result.pose.x, result.pose.y])
        gap = distance_to_polygon(base, table.footprint())
        assert gap > 0.25, f"{world_name} seed {seed}: base {base} {gap:.3f} m from {table.name}"  # chassis radius
        c, s = math.cos(result.pose.yaw), math.sin(result.pose.yaw)
        rel = truth - np.array([*base, 0.0])
        in_base = np.array([c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1], truth[2]])
        mount = np.array([*ApproachConfig().arm_mount_xy_m, 0.0])
        axis = in_base - mount
        axis[2] = 0.0
        # a side grasp somewhere on the object's height band (as ApproachConfig allows) must be solvable
        errors = []
        guesses = ({"shoulder_lift": 20, "elbow_flex": 60}, {"shoulder_lift": -20, "elbow_flex": 90, "wrist_flex": 20})
        for dz in np.arange(-0.06, 0.021, 0.02):
            for guess in guesses:
                errors.append(ik.solve(in_base + [0, 0, dz], approach_axis=axis, initial_deg=guess).position_error_m)
                if errors[-1] <= ik.position_tolerance_m:
                    break
            if errors[-1] <= ik.position_tolerance_m:
                break
        assert min(errors) <= ik.position_tolerance_m, f"{world_name} seed {seed}: IK error {min(errors):.3f} m"
        tried += 1
    assert tried >= 8
