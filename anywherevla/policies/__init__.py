"""Manipulation policies: SmolVLA (training recipe, checkpoint runner, offline tiny backbone), the scripted
grasp policy, and the pick-and-place motion they share with the simulator expert."""

from anywherevla.policies.pick_place import PickPlaceConfig, PickPlaceError, plan_pick_place
from anywherevla.policies.scripted import ScriptedGraspConfig, ScriptedGraspPolicy
from anywherevla.policies.smolvla import LeRobotPolicyRunner, PolicyRun, make_train_config, run_policy

__all__ = [
    "LeRobotPolicyRunner",
    "PickPlaceConfig",
    "PickPlaceError",
    "PolicyRun",
    "ScriptedGraspConfig",
    "ScriptedGraspPolicy",
    "make_train_config",
    "plan_pick_place",
    "run_policy",
]
