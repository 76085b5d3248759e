"""The place is verified with the robot's own sensors: a knocked-over object is not a success, a placed one is
confirmed, and a policy that cannot say it is done stops as soon as the check sees the object in the box."""

import math
import time

import pytest
import yaml

from anywherevla.config import AnywhereVLAConfig
from anywherevla.eval.episode import open_session, run_instruction
from anywherevla.mission.place_check import PlaceCheck, PlaceCheckConfig, box_region_px, overlap_fraction
from anywherevla.policies.scripted import ScriptedGraspPolicy
from anywherevla.robots.hermesbot_description import HermesBotGeometry
from anywherevla.sim.pickplace import object_in_box
from anywherevla.sim.world import parse_world
from anywherevla.task import parse_instruction

COMMAND = "pick up the bottle and put it in the blue box"
TIMEOUT_S = 40.0


@pytest.fixture
def table_world(tmp_path):
    """One bottle on a table right in front of the start: the mission finds it without driving around."""
    world = {
        "name": "one_table",
        "rooms": [{"name": "kitchen", "min": [0, 0], "max": [4, 3]}],
        "furniture": [{"name": "table", "type": "table", "center": [2.3, 1.5], "size_m": [0.8, 1.0, 0.75]}],
        "objects": [{"class": "bottle", "on": "table", "offset_m": [-0.25, 0.0]}],
        "robot": {"start": {"xy": [1.0, 1.5], "yaw_deg": 0}},
    }
    parse_world(world)
    path = tmp_path / "one_table.yaml"
    path.write_text(yaml.safe_dump(world, sort_keys=False))
    return path


def _session(path, timeout_s=TIMEOUT_S):
    config = AnywhereVLAConfig()
    config.mission.manipulate_timeout_s = timeout_s
    return open_session(str(path), seed=None, radius_m=2.0, pose_source="sim_truth", config=config)


def _manipulate(report):
    return [p for p in report["phases"] if p["name"] == "manipulate"][-1]


def test_a_placed_bottle_is_confirmed_by_the_check(table_world, tmp_path):
    session = _session(table_world)
    try:
        report = run_instruction(session, parse_instruction(COMMAND))
        phase = _manipulate(report)
        assert phase["success"] and report["success"], report["failure"]
        details = phase["details"]
        assert details["verdict"] == "the object is in the box"
        assert details["in_box_frames"] >= PlaceCheckConfig().in_box_min_detections
        assert not details["gripper_holding"] and details["points_left_at_the_place"] <= 15
        assert object_in_box(session.robot.simulation, 0)  # the truth agrees (the test's check only)
    finally:
        session.close()


class _KnockOver:
    """A policy that knocks the bottle over: on its first step the simulator tips it onto its side, pushed to
    the far half of the table (out of the arm's reach); then the arm holds still. It says when it is done."""

    def __init__(self, robot, push_m: float = 0.45):
        self.robot, self.push_m = robot, push_m
        self.last_step_s, self._t0 = 0.0, None

    def reset(self):
        self._t0 = None

    def step(self, observation, task):
        import mujoco

        sim = self.robot.simulation
        if self._t0 is None:
            self._t0 = self.robot.clock.now()
            x, y, _ = sim.object_positions()[0]
            joint = sim.model.body_jntadr[mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, "object_0")]
            adr = sim.model.jnt_qposadr[joint]
            sim.data.qpos[adr : adr + 7] = [
                x + self.push_m,
                y,
                0.75 + 0.035,
                math.cos(math.pi / 4),
                math.sin(math.pi / 4),
                0,
                0,
            ]
            mujoco.mj_forward(sim.model, sim.data)
        return {k: float(v) for k, v in observation.items() if k.endswith(".pos")}

    @property
    def done(self):
        return self._t0 is not None and self.robot.clock.now() - self._t0 > 1.0


def test_a_knocked_over_bottle_is_not_a_success(table_world):
    session = _session(table_world)
    try:
        session.mission.policy_factory = _KnockOver
        report = run_instruction(session, parse_instruction(COMMAND))
        phase = _manipulate(report)
        assert not phase["success"] and not report["success"]
        assert "the bottle was knocked over and lies out of reach" in phase["reason"], phase["reason"]
        assert phase["details"]["relocated"]["lying"] and phase["details"]["in_box_frames"] == 0
        assert [p["name"] for p in report["phases"]][-1] == "manipulate"  # it does not drive home
    finally:
        session.close()


class _NoDone:
    """The scripted pick and place behind a learned policy's face: it never says it is done."""

    def __init__(self, robot, detector):
        self._policy = ScriptedGraspPolicy(robot, detector)
        self.prepare, self.reset = self._policy.prepare, self._policy.reset

    def step(self, observation, task):
        return self._policy.step(observation, task)

    @property
    def last_step_s(self):
        return self._policy.last_step_s


def test_a_policy_without_done_stops_once_the_check_sees_the_bottle_in_the_box(table_world):
    session = _session(table_world)
    try:
        detector = session.mission.mapper.detector
        session.mission.policy_factory = lambda robot: _NoDone(robot, detector)
        report = run_instruction(session, parse_instruction(COMMAND))
        phase = _manipulate(report)
        assert phase["success"] and report["success"], report["failure"]
        details = phase["details"]
        assert details["stopped_early"] and details["stopped_by_check"]
        assert details["policy_s"] < 0.5 * TIMEOUT_S, details
    finally:
        session.close()


def test_the_box_projected_into_the_navigation_image_holds_a_bottle_standing_in_it():
    """The box's volume from the robot's description, projected with the frame's own intrinsics and mounting,
    covers the image box of a bottle standing in it, and not that of the bottle on the table (the simulator's
    truth of the frame, for the test only)."""
    from anywherevla.sim.config_hermesbot_sim import HermesBotSimConfig
    from anywherevla.sim.hermesbot_sim import HermesBotSim
    from anywherevla.sim.simulated_detector import SimulatedDetector

    robot = HermesBotSim(HermesBotSimConfig(world="apartment", seed=0, scene="pickplace", camera_names=[]))
    robot.connect()
    try:
        sim, g, config = robot.simulation, HermesBotGeometry(), PlaceCheckConfig()
        index = robot.pickplace.target_index
        frame = robot.read_nav_camera()
        on_the_table = SimulatedDetector(sim).visibility()[index].box_xyxy
        assert overlap_fraction(on_the_table, box_region_px(frame, g, config)) < config.in_box_min_overlap
        pose = sim.true_pose()
        bx, by = g.place_box_xy_m
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        sim.set_object_position(index, [pose.x + c * bx - s * by, pose.y + s * bx + c * by, g.deck_height_m + 0.125])
        frame = robot.read_nav_camera()
        region = box_region_px(frame, g, config)
        truth = SimulatedDetector(sim).visibility()[index].box_xyxy
        assert region is not None and truth is not None
        assert overlap_fraction(truth, region) > 0.9, (truth, region)
    finally:
        robot.disconnect()


def test_the_stop_rules_looks_run_off_the_arm_loop_with_the_executors_submit():
    """A look that takes 0.3 s (a real detector on the robot's computer) never holds a call of the stop rule,
    which the arm's 15 Hz loop makes every period: the looks run in the executor's background worker and are
    counted once done."""
    from types import SimpleNamespace

    from anywherevla.mission.place_check import PlaceStopRule
    from anywherevla.robots.interface import WallClock
    from anywherevla.runtime import ThreadedExecutor

    class SlowCheck:
        config = PlaceCheckConfig(stop_settle_s=0.0, stop_check_period_s=0.05, gripper_hold_min_s=0.1)
        robot = SimpleNamespace(clock=WallClock())
        holding = PlaceCheck.holding

        def in_box_score(self, class_name):
            time.sleep(0.3)
            return 0.8

    executor = ThreadedExecutor(WallClock())
    with executor:
        rule = PlaceStopRule(SlowCheck(), "bottle", submit=executor.submit)
        start, longest, stopped = time.monotonic(), 0.0, False
        while not stopped and time.monotonic() - start < 5.0:
            elapsed = time.monotonic() - start
            gripper = 50.0 if elapsed < 0.3 else 100.0  # held the bottle, then let go over the box
            call = time.monotonic()
            stopped = rule({"gripper.pos": gripper})
            longest = max(longest, time.monotonic() - call)
            time.sleep(1 / 15)
    assert stopped and rule.looks == rule.hits == SlowCheck.config.stop_min_detections
    assert longest < 0.05, longest  # inline, a call with a look would take the look's 0.3 s
