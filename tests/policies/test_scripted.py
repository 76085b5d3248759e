"""The scripted grasp policy works from perception alone: the semantic map's estimate, refined with depth."""

import numpy as np
import pytest

from anywherevla.policies.pick_place import base_frame
from anywherevla.policies.runner import run_policy
from anywherevla.policies.scripted import ScriptedGraspPolicy
from anywherevla.sim.config_hermesbot_sim import HermesBotSimConfig
from anywherevla.sim.hermesbot_sim import HermesBotSim
from anywherevla.sim.pickplace import map_target_from_here, object_in_box
from anywherevla.sim.simulated_detector import SimulatedDetector


@pytest.mark.parametrize("seed", [0, 2])
def test_scripted_policy_picks_and_places_from_the_map_estimate(seed):
    robot = HermesBotSim(
        HermesBotSimConfig(world="apartment", seed=seed, scene="pickplace", use_base=False, camera_names=[])
    )
    robot.connect()
    try:
        sim, scene = robot.simulation, robot.pickplace
        obj, pose = map_target_from_here(robot, "bottle")
        assert obj is not None
        estimate = base_frame(obj.centroid, pose)
        policy = ScriptedGraspPolicy(robot, SimulatedDetector(sim))
        refinement = policy.prepare("bottle", estimate)
        truth = base_frame(sim.object_positions()[scene.target_index], sim.true_pose())  # test's check only
        assert refinement.used_depth and refinement.num_points >= 25
        assert np.linalg.norm(refinement.refined_base - truth) < np.linalg.norm(estimate - truth)
        assert np.linalg.norm(refinement.refined_base - truth) < 0.04
        assert not policy.done
        run = run_policy(
            robot, policy, "Pick up the bottle and place it in the blue box", should_stop=lambda _: policy.done
        )
        assert run.stopped_early and policy.done and policy.grasp_detected
        intervals = run.command_intervals()  # one arm command per 1/15 s period (in whole physics steps)
        assert intervals["command_interval_max_s"] <= 1 / 15 + 0.003 and run.overruns == 0
        assert object_in_box(sim, scene.target_index) is True  # a Python bool: the twin writes it into truth.json
        assert sim.collision_steps == 0
    finally:
        robot.disconnect()


def test_no_detection_keeps_the_estimate_and_says_why():
    robot = HermesBotSim(
        HermesBotSimConfig(world="apartment", seed=0, scene="pickplace", use_base=False, camera_names=[])
    )
    robot.connect()
    try:

        class Blind:
            def detect(self, rgb, class_names):
                return []

        policy = ScriptedGraspPolicy(robot, Blind())
        estimate = np.array([0.45, 0.0, 0.86])
        refinement = policy.prepare("bottle", estimate)
        assert not refinement.used_depth and "no bottle detected" in refinement.reason
        assert np.allclose(refinement.refined_base, estimate)
        with pytest.raises(RuntimeError, match="prepare"):
            ScriptedGraspPolicy(robot, Blind()).step({}, "task")
    finally:
        robot.disconnect()


def test_the_scripted_motion_reads_no_vla_camera():
    """run_policy asks the robot for the cameras the policy names (the scripted grasp: none), so the robot's
    VLA cameras are not read while the scripted motion drives the arm."""
    robot = HermesBotSim(
        HermesBotSimConfig(
            world="apartment",
            seed=0,
            scene="pickplace",
            use_base=False,
            camera_names=["wrist"],
            camera_width=64,
            camera_height=48,
        )
    )
    robot.connect()
    try:
        asked = []
        get_observation = robot.get_observation

        def recording(cameras=None):
            asked.append(cameras)
            return get_observation(cameras=cameras)

        robot.get_observation = recording
        policy = ScriptedGraspPolicy(robot, None)
        obj, pose = map_target_from_here(robot, "bottle")
        policy.prepare("bottle", base_frame(obj.centroid, pose))
        run_policy(robot, policy, "Pick up the bottle", max_steps=5)
        assert asked == [[]] * 5
    finally:
        robot.disconnect()
