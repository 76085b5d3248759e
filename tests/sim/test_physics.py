import math

import numpy as np
import pytest

from anywherevla.sim.simulator import HermesBotSimulation
from anywherevla.sim.world import parse_world
from tests.sim.helpers import one_room_world

GRASP_POSE = {"shoulder_pan": 0.0, "shoulder_lift": 45.0, "elbow_flex": 90.0, "wrist_flex": 45.0, "wrist_roll": 0.0}
LIFTED_POSE = {"shoulder_pan": 0.0, "shoulder_lift": 5.0, "elbow_flex": 90.0, "wrist_flex": 85.0, "wrist_roll": 0.0}


@pytest.fixture(scope="module")
def room_sim():
    sim = HermesBotSimulation(parse_world(one_room_world()))
    yield sim
    sim.close()


def test_straight_drive_distance(room_sim):
    sim = room_sim
    sim.reset()
    start = sim.true_pose()
    for _ in range(20):
        sim.set_base_velocity(0.3, 0.0)
        sim.step(0.1)
    end = sim.true_pose()
    assert math.hypot(end.x - start.x, end.y - start.y) == pytest.approx(0.6, abs=0.05)
    assert abs(end.y - start.y) < 0.01  # along its heading (yaw 0)


def test_turn_in_place_90_deg(room_sim):
    sim = room_sim
    sim.reset()
    target = math.pi / 2
    for _ in range(500):
        error = target - sim.odometry_pose().yaw
        if abs(error) < 0.01:
            break
        sim.set_base_velocity(0.0, float(np.clip(2.0 * error, -0.8, 0.8)))
        sim.step(0.02)
    sim.stop_base()
    sim.step(0.5)
    pose = sim.true_pose()
    assert math.degrees(pose.yaw) == pytest.approx(90.0, abs=3.0)
    assert math.hypot(pose.x - 2.0, pose.y - 2.0) < 0.02


def test_driving_into_a_wall_stops_at_it(room_sim):
    sim = room_sim
    sim.reset()
    for _ in range(150):  # 15 s at 0.3 m/s would be 4.5 m; the wall is 3.7 m away
        sim.set_base_velocity(0.3, 0.0)
        sim.step(0.1)
    wall_face = 6.0 - 0.05
    assert sim.true_pose().x <= wall_face - sim.geometry.chassis_radius_m + 0.01
    assert sim.true_pose().x >= wall_face - sim.geometry.chassis_radius_m - 0.05


def test_watchdog_stops_the_base_without_commands(room_sim):
    sim = room_sim
    sim.reset()
    sim.set_base_velocity(0.3, 0.0)
    sim.step(2.0)
    x = sim.true_pose().x
    sim.step(1.0)
    assert sim.true_pose().x - x < 0.05


def test_arm_reaches_joint_targets(room_sim):
    sim = room_sim
    sim.reset()
    target = {"shoulder_pan": 30, "shoulder_lift": 20, "elbow_flex": 45, "wrist_flex": -30, "wrist_roll": 60}
    sim.set_arm_targets(target)
    sim.step(2.0)
    reached = sim.arm_positions_deg()
    for joint, value in target.items():
        assert reached[joint] == pytest.approx(value, abs=2.0), joint


def test_gripper_holds_a_bottle_while_lifting():
    # Find where the tool centre point is in the grasp pose, then put a bottle there on a stand.
    probe = HermesBotSimulation(parse_world(one_room_world()))
    probe.set_arm_targets({**GRASP_POSE, "gripper": 100})
    probe.step(2.0)
    tcp = probe.tcp_position()
    probe.close()
    bottle_center_z = tcp[2] - 0.05  # grasp the upper part of a 0.22 m bottle
    stand = {
        "name": "stand",
        "type": "cabinet",
        "center": [float(tcp[0]) + 0.03, float(tcp[1])],
        "size_m": [0.12, 0.12, float(bottle_center_z - 0.11)],
    }
    world = parse_world(
        one_room_world(furniture=[stand], objects=[{"class": "bottle", "on": "stand", "offset_m": [-0.03, 0.0]}])
    )
    sim = HermesBotSimulation(world)
    sim.set_arm_targets({**GRASP_POSE, "gripper": 100})
    sim.step(2.0)
    before = sim.object_positions()[0]
    assert np.linalg.norm(before[:2] - sim.tcp_position()[:2]) < 0.01
    sim.set_arm_targets({"gripper": 0})
    sim.step(1.0)
    assert sim.arm_positions_deg()["gripper"] > 50  # the jaws stopped on the bottle
    for s in np.linspace(0.0, 1.0, 30):
        sim.set_arm_targets({k: GRASP_POSE[k] + (LIFTED_POSE[k] - GRASP_POSE[k]) * s for k in GRASP_POSE})
        sim.step(1 / 30)
    sim.step(1.0)
    after = sim.object_positions()[0]
    assert after[2] - before[2] >= 0.10
    assert np.linalg.norm(after - sim.tcp_position()) < 0.07  # still between the jaws
    sim.close()


def test_collisions_with_walls_are_counted(room_sim):
    sim = room_sim
    sim.reset()
    sim.step(1.0)
    assert sim.collision_steps == 0
    for _ in range(150):
        sim.set_base_velocity(0.3, 0.0)
        sim.step(0.1)
    assert sim.collision_steps > 0


@pytest.mark.parametrize("stop_distance_m", [0.3, 0.0])
def test_a_person_stops_for_the_robot_in_the_way_unless_told_to_walk_blind(stop_distance_m):
    person = {"waypoints": [[0.5, 2.0], [5.5, 2.0]], "speed_mps": 0.8, "stop_distance_m": stop_distance_m}
    sim = HermesBotSimulation(parse_world(one_room_world(people=[person])))  # the robot stands at (2, 2)
    try:
        sim.step(3.0)
        person_x = float(sim.data.mocap_pos[0][0])
        if stop_distance_m > 0:
            assert sim.collision_steps == 0
            # body (0.2) + robot (0.28) + at most the stop distance apart, and standing there
            assert 2.0 - 0.48 - 0.3 - 0.01 <= person_x <= 2.0 - 0.48
            sim.step(1.0)
            assert float(sim.data.mocap_pos[0][0]) == pytest.approx(person_x)
        else:
            assert sim.collision_steps > 0  # it walks into the robot
    finally:
        sim.close()
