import gymnasium as gym
import numpy as np

from anywherevla.policies.pick_place import base_frame, plan_pick_place
from anywherevla.robots.hermesbot_description import MOTORS, STOW_POSE_DEG
from anywherevla.sim.pickplace_env import GYM_ID, HermesBotPickPlaceEnvConfig, task_prompt


def test_env_config_has_the_data_set_features():
    cfg = HermesBotPickPlaceEnvConfig()
    assert cfg.type == "hermesbot_pickplace"
    assert cfg.features["agent_pos"].shape == (6,) and cfg.features["action"].shape == (6,)
    assert {cfg.features_map[f"pixels/{c}"] for c in ("wrist", "base", "third_person")} == {
        "observation.images.wrist",
        "observation.images.base",
        "observation.images.third_person",
    }
    assert cfg.features_map["agent_pos"] == "observation.state"


def test_episode_succeeds_when_the_object_lands_in_the_box():
    env = gym.make(GYM_ID, cameras=(), max_episode_steps=400)
    try:
        obs, info = env.reset(seed=4)
        assert env.unwrapped.task_description == task_prompt("bottle") and not info["is_success"]
        robot = env.unwrapped.robot
        sim = robot.simulation
        target = base_frame(sim.object_positions()[robot.pickplace.target_index], sim.true_pose())
        traj = plan_pick_place(target, STOW_POSE_DEG)  # the expert's motion, from the truth (test only)
        t, terminated, truncated, reward = 0.0, False, False, 0.0
        while not (terminated or truncated):
            sample = traj.sample(t)
            obs, reward, terminated, truncated, info = env.step(np.array([sample[m] for m in MOTORS]))
            t += 1 / 15
        assert terminated and info["is_success"] and reward == 1.0
    finally:
        env.close()


def test_a_still_arm_is_truncated_and_cameras_are_observed():
    env = gym.make(GYM_ID, cameras=("wrist",), max_episode_steps=8)
    try:
        obs, _ = env.reset(seed=5)
        assert obs["pixels"]["wrist"].shape == (480, 640, 3) and obs["pixels"]["wrist"].dtype == np.uint8
        assert obs["agent_pos"].shape == (6,)
        first_scene = env.unwrapped.robot.pickplace.seed
        still = np.array([STOW_POSE_DEG[m] for m in MOTORS])
        for step in range(8):
            _, reward, terminated, truncated, info = env.step(still)
            assert truncated == (step == 7) and not terminated and reward == 0.0 and not info["is_success"]
        env.reset(seed=6)
        assert env.unwrapped.robot.pickplace.seed != first_scene
    finally:
        env.close()
