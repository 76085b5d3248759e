"""Manipulation policies: SmolVLA (training recipe, checkpoint runner, offline tiny backbone) and others."""

from anywherevla.policies.smolvla import LeRobotPolicyRunner, PolicyRun, make_train_config, run_policy

__all__ = ["LeRobotPolicyRunner", "PolicyRun", "make_train_config", "run_policy"]
