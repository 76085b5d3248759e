"""Instances the arm cannot reach are set aside, and the mission goes on for one it can reach."""

import re

import pytest
import yaml

from anywherevla.eval.episode import open_session, run_instruction
from anywherevla.sim.pickplace import object_in_box
from anywherevla.sim.world import parse_world
from anywherevla.task import parse_instruction

COMMAND = "pick up the bottle and put it in the blue box"
COUNTER_TOP_M = 0.95  # a bottle on it has its centre at 1.06 m


def _surface_height_m(reason: str) -> float:
    """The height of the surface a set-aside reason names (the map's estimate)."""
    return float(re.search(r"on a surface (\d+\.\d+) m high", reason).group(1))


def _world_file(tmp_path, with_reachable_bottle: bool):
    """A bottle on a 0.95 m counter in front of the start (its centre out of the arm's reach) and,
    optionally, one on a table behind the robot."""
    world = {
        "name": "high_counter",
        "rooms": [{"name": "kitchen", "min": [0, 0], "max": [5.5, 4]}],
        "furniture": [
            {"name": "counter", "type": "counter", "center": [4.0, 2.0], "size_m": [0.6, 1.4, COUNTER_TOP_M]},
            {"name": "table", "type": "table", "center": [0.9, 2.0], "size_m": [0.8, 1.2, 0.75]},
        ],
        "objects": [{"class": "bottle", "on": "counter", "offset_m": [-0.15, 0.0]}],
        "robot": {"start": {"xy": [2.2, 2.0], "yaw_deg": 0}},
    }
    if with_reachable_bottle:
        world["objects"].append({"class": "bottle", "on": "table", "offset_m": [0.28, 0.0]})
    parse_world(world)  # a valid world
    path = tmp_path / "high_counter.yaml"
    path.write_text(yaml.safe_dump(world, sort_keys=False))
    return path


@pytest.fixture
def session_in(tmp_path):
    sessions = []

    def open_world(with_reachable_bottle):
        path = _world_file(tmp_path, with_reachable_bottle)
        sessions.append(open_session(str(path), seed=None, radius_m=3.0, pose_source="sim_truth"))
        return sessions[-1]

    yield open_world
    for session in sessions:
        session.close()


def test_the_bottle_out_of_reach_is_set_aside_and_the_other_one_picked(session_in, tmp_path):
    session = session_in(with_reachable_bottle=True)
    sim = session.robot.simulation
    report = run_instruction(session, parse_instruction(COMMAND), tmp_path / "out")
    assert report["success"], report["failure"]
    on_table = next(i for i, o in enumerate(sim.world.objects) if o.on == "table")
    on_counter = next(i for i, o in enumerate(sim.world.objects) if o.on == "counter")
    assert object_in_box(sim, on_table) and not object_in_box(sim, on_counter)
    (aside,) = report["set_aside"]
    assert aside["class"] == "bottle" and aside["estimate_xyz"][2] > 1.0
    assert _surface_height_m(aside["reason"]) == pytest.approx(COUNTER_TOP_M, abs=0.03), aside["reason"]
    assert "reaches object centres" in aside["reason"]
    approaches = [p for p in report["phases"] if p["name"] == "approach"]
    assert [p["success"] for p in approaches] == [False, True]


def test_when_no_instance_is_in_reach_the_failure_says_why(session_in):
    session = session_in(with_reachable_bottle=False)
    report = run_instruction(session, parse_instruction(COMMAND))
    assert not report["success"]
    failure = report["failure"]
    assert failure.startswith("explore: the only bottle found is on a surface"), failure
    assert _surface_height_m(failure) == pytest.approx(COUNTER_TOP_M, abs=0.03), failure
    lowest, highest = _reach_heights()
    assert f"reaches object centres {lowest:.2f}-{highest:.2f} m high" in failure


def _reach_heights():
    from anywherevla.navigation.approach import ApproachConfig, default_reach_model, reachable_heights

    return reachable_heights(ApproachConfig(), default_reach_model())
