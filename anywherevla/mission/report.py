"""What a mission did: its phases with their outcome, time and reason, and the target it acted on."""

from __future__ import annotations

from dataclasses import dataclass, field

from anywherevla.navigation.mapping.semantic_map import SemanticObject
from anywherevla.robots.interface import Pose2D


@dataclass
class PhaseResult:
    name: str  # explore, approach, close_look, manipulate, deliver
    success: bool
    time_s: float  # on the robot's clock
    reason: str
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "success": self.success,
            "time_s": round(self.time_s, 2),
            "reason": self.reason,
            **({"details": self.details} if self.details else {}),
        }


@dataclass
class MissionReport:
    task: dict  # the task graph
    start_pose: Pose2D  # where the command was given (map frame)
    start_time_s: float
    phases: list[PhaseResult] = field(default_factory=list)
    target: SemanticObject | None = None
    success: bool = False  # every phase the task needs succeeded, on the robot's own evidence
    time_s: float = 0.0

    def add(self, phase: PhaseResult) -> None:
        self.phases.append(phase)

    def set_target(self, obj: SemanticObject) -> None:
        self.target = obj

    def phase(self, name: str) -> PhaseResult | None:
        """The last result of a phase (a phase may run more than once)."""
        found = [p for p in self.phases if p.name == name]
        return found[-1] if found else None

    def finish(self, now_s: float) -> MissionReport:
        self.time_s = now_s - self.start_time_s
        needed = {"find": "explore", "approach": "approach", "manipulate": "manipulate", "navigate": "deliver"}
        names = [needed[n["type"]] for n in self.task["nodes"]]
        self.success = all((p := self.phase(n)) is not None and p.success for n in names)
        return self

    @property
    def failure_reason(self) -> str | None:
        failed = [p for p in self.phases if not p.success]
        return f"{failed[-1].name}: {failed[-1].reason}" if failed and not self.success else None

    def to_dict(self) -> dict:
        t = self.target
        return {
            "task": self.task,
            "success": self.success,
            "time_s": round(self.time_s, 2),
            "phases": [p.to_dict() for p in self.phases],
            "target": None
            if t is None
            else {
                "class": t.class_name,
                "estimate_xyz": [round(float(v), 4) for v in t.centroid],
                "confidence": round(t.confidence, 4),
            },
            "failure": self.failure_reason,
        }


def mission_record(graph, report: MissionReport, radius_m: float, wall_s: float) -> dict:
    """The fields of ``report.json`` wherever the mission ran: the command, the phases and the robot's own
    verdict (``success`` here is that verdict; the simulator replaces it with the truth's)."""
    return {
        "instruction": graph.instruction,
        "task": report.task,
        "radius_m": radius_m,
        "success": report.success,
        "time_s": round(report.time_s, 2),
        "wall_s": round(wall_s, 2),
        "phases": [p.to_dict() for p in report.phases],
        "target": report.to_dict()["target"],
        "robot_success": report.success,
        "failure": report.failure_reason,
    }
