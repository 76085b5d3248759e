"""The exploration loop in small simulated worlds."""

import numpy as np
import pytest

from anywherevla.navigation.exploration.explorer import Explorer, ExplorerConfig
from anywherevla.navigation.mapping.mapper import Mapper, MapperConfig
from anywherevla.navigation.motion.navigator import Navigator
from anywherevla.sim import HermesBotSim
from anywherevla.sim.config_hermesbot_sim import HermesBotSimConfig
from anywherevla.sim.detector import SimulatedDetector
from anywherevla.sim.ground_truth import camera_coverage
from anywherevla.sim.truth_pose import SimTruthPoseSource, start_pose_in_world

WORLD = """
name: three_rooms
rooms:
  - {name: a, min: [0, 0], max: [5, 4]}
  - {name: b, min: [5, 0], max: [9, 4]}
  - {name: c, min: [0, 4], max: [5, 7]}
doors:
  - {at: [5, 1.2], width_m: 1.0}    # a <-> b: the robot fits
  - {at: [2.5, 4], width_m: 0.4}    # a <-> c: too narrow for the robot
furniture:
  - {name: table_b, type: table, center: [7.5, 3.2], size_m: [1.0, 0.7, 0.75]}
  - {name: shelf_a, type: shelf, center: [0.3, 2.0], size_m: [0.4, 1.2, 0.9]}
objects:
  - {class: bottle, on: table_b, offset_m: [0.0, -0.25], color: green}
robot:
  start: {xy: [2.5, 2.9], yaw_deg: 90}   # looking at the narrow door
"""


@pytest.fixture
def setup(tmp_path):
    path = tmp_path / "three_rooms.yaml"
    path.write_text(WORLD)
    robot = HermesBotSim(HermesBotSimConfig(world=str(path), camera_names=[]))
    robot.connect()
    sim = robot.simulation
    mapper = Mapper(
        robot, SimulatedDetector(sim), SimTruthPoseSource(robot), ["bottle"], MapperConfig(camera_period_s=0.2)
    )
    explorer = Explorer(robot, mapper, Navigator(robot, mapper), ExplorerConfig(max_time_s=240))
    yield robot, sim, mapper, explorer
    robot.disconnect()


def test_explores_what_it_can_reach_and_blacklists_the_narrow_door(setup):
    robot, sim, mapper, explorer = setup
    result = explorer.explore(target_class=None, radius_m=8.0)
    assert result.reason in ("explored", "no reachable frontier"), result.to_dict()
    assert sim.collision_steps == 0
    coverage = camera_coverage(sim.world, mapper.snapshot(), start_pose_in_world(sim).as_matrix(), 8.0)
    assert coverage >= 0.85, coverage
    to_odom = np.linalg.inv(start_pose_in_world(sim).as_matrix())
    door_in_odom = to_odom[:2, :2] @ [2.5, 4.0] + to_odom[:2, 3]
    near_door = [b for b in result.blacklisted if np.linalg.norm(np.array(b[:2]) - door_in_odom) < 1.2]
    assert near_door, result.blacklisted  # the frontier behind the narrow door was given up, with a reason
    assert all(isinstance(b[2], str) and b[2] for b in result.blacklisted)
    pose = sim.true_pose()
    assert pose.y < 4.0  # never went through


def test_stops_soon_after_the_target_is_confidently_found(setup):
    robot, sim, mapper, explorer = setup
    first_confident = []
    original = mapper.step

    def step():
        used = original()
        if not first_confident and mapper.semantic_map.best("bottle", explorer.config.target_min_confidence):
            first_confident.append(robot.clock.now())
        return used

    mapper.step = step
    result = explorer.explore(target_class="bottle", radius_m=8.0)
    assert result.success and result.reason == "target found"
    assert result.target.class_name == "bottle"
    to_odom = np.linalg.inv(start_pose_in_world(sim).as_matrix())
    truth = to_odom[:2, :2] @ sim.object_positions()[0][:2] + to_odom[:2, 3]
    assert np.linalg.norm(result.target.centroid[:2] - truth) < 0.15
    assert robot.clock.now() - first_confident[0] <= 5.0  # "within a few seconds"
