"""The mission: a task graph carried out phase by phase on any robot with the mobile-manipulator interface."""

from anywherevla.mission.mission import Mission, MissionConfig
from anywherevla.mission.report import MissionReport, PhaseResult

__all__ = ["Mission", "MissionConfig", "MissionReport", "PhaseResult"]
