"""`anywherevla run --robot`: bad input refused (exit 2) before anything moves, every part checked, and the
operator's safety (signals, the pause key, --max-speed, the controllers' own watchdog) on the real drivers
against the emulated hardware: the Modbus controllers on a serial cable of pseudo-terminals, the SO-101's
servo bus, VLP-16 packets over UDP and test-pattern cameras."""

from __future__ import annotations

import ast
import io
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

import anywherevla  # noqa: F401  (registers the robot and camera types)
from anywherevla.app import deploy
from anywherevla.app.cli import main
from anywherevla.app.deploy import KeyReader, OperatorControls, StopRequested, cap_speed
from anywherevla.mission.mission import MissionConfig
from anywherevla.robots.hermesbot import HermesBotConfig
from anywherevla.robots.hermesbot.config_hermesbot import ModbusBaseConfig
from anywherevla.robots.hermesbot.modbus_base import ModbusBase
from anywherevla.robots.interface import WallClock
from anywherevla.sim.twin.motor_controllers import GEAR_RATIO, ModbusControllers
from anywherevla.sim.twin.serial_cable import SerialCable
from anywherevla.sim.twin.so101_arm import calibrated_arm
from anywherevla.sim.twin.vlp16_packets import DEG_PER_US, PACKET_US, packet_stream
from tests.robots.hermesbot.lidar_room import Room

REPO = Path(__file__).resolve().parents[2]
TICKS_PER_REV = 3840.0
# What a stop must do: the wheels at zero this soon after the signal (seconds).
STOP_WITHIN_S = 0.5


def wheel_radps(peer) -> np.ndarray:
    """The controllers' own measured speed (their speed register), as |wheel rad/s|."""
    out = []
    for c in peer.controllers.values():
        with c.lock:
            c.advance(time.monotonic())
            out.append(abs(c.speed) * 2 * math.pi * GEAR_RATIO / TICKS_PER_REV)
    return np.array(out)


def wait_for(condition, timeout_s: float, period_s: float = 0.005) -> float | None:
    """Seconds until ``condition()`` held, or None when it did not within ``timeout_s``."""
    start = time.monotonic()
    while time.monotonic() - start < timeout_s:
        if condition():
            return time.monotonic() - start
        time.sleep(period_s)
    return None


# ----- an emulated robot ----------------------------------------------------------------------------
class LidarSender:
    """VLP-16 data packets for a closed room, a rotation every 0.1 s, to the robot's port."""

    def __init__(self, port: int):
        self.port = port
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        n = round(0.1e6 / PACKET_US)
        azimuth, t_us = 0.0, 0
        while not self._stop.is_set():
            for packet, _ in packet_stream(Room(), azimuth, n, t_us):
                sock.sendto(packet, ("127.0.0.1", self.port))
            azimuth = (azimuth + n * PACKET_US * DEG_PER_US) % 360.0
            t_us += round(n * PACKET_US)
            self._stop.wait(0.1)
        sock.close()

    def close(self):
        self._stop.set()
        self._thread.join(2)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def rig(tmp_path):
    """The arm's servo bus, the base's controllers behind a cable and a LiDAR port (packets started on demand)."""
    calibration = tmp_path / "calibration"
    arm = calibrated_arm(calibration / "test_bot.json")
    cable = SerialCable()
    base = ModbusControllers(cable.device_end)
    parts = {"arm": arm, "cable": cable, "base": base, "lidar_port": free_udp_port(), "tmp": tmp_path}
    yield parts
    if "lidar" in parts:
        parts["lidar"].close()
    base.close()
    cable.close()
    arm.close()


def robot_file(rig, **overrides) -> Path:
    pattern = {"type": "pattern", "width": 64, "height": 48, "fps": 15}
    robot = {
        "type": "hermesbot",
        "id": "test_bot",
        "calibration_dir": str(rig["tmp"] / "calibration"),
        "port": rig["arm"].port,
        "cameras": {"wrist": pattern},
        "base": {"type": "modbus", "port": rig["cable"].robot_end},
        "lidar": {"host": "127.0.0.1", "port": rig["lidar_port"], "sensor_ip": "127.0.0.1"},
        "nav_camera": pattern | {"use_depth": True, "depth_m": 2.0},
        "nav_camera_intrinsics_px": [50.0, 50.0, 32.0, 24.0],
    }
    robot.update(overrides)
    path = rig["tmp"] / "robot.yaml"
    path.write_text(yaml.safe_dump({"robot": robot}))
    return path


def start_lidar(rig) -> None:
    rig["lidar"] = LidarSender(rig["lidar_port"])


def setpoints(rig) -> list[int]:
    return [value for c in rig["base"].controllers.values() for _, value in c.setpoint_log]


# ----- bad input --------------------------------------------------------------------------------------
def test_a_bad_robot_description_names_the_key(tmp_path, capsys):
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump({"robot": {"type": "hermesbot", "base": {"type": "modbus", "track_m": "wide"}}}))
    assert main(["run", "find the bottle", "--robot", str(path)]) == 2
    assert "track_m" in capsys.readouterr().err
    path.write_text(yaml.safe_dump({"robot": {"type": "hermesbot", "lidarr": {}}}))
    assert main(["run", "find the bottle", "--robot", str(path)]) == 2
    assert "lidarr" in capsys.readouterr().err
    assert main(["run", "find the bottle", "--robot", str(tmp_path / "none.yaml")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_world_and_robot_exclude_each_other(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["run", "find the bottle", "--world", "lab", "--robot", "configs/hermesbot.yaml"])
    assert exit_.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_a_missing_checkpoint_is_refused_before_connecting(tmp_path, capsys):
    code = main(["run", "find the bottle", "--robot", str(REPO / "configs/hermesbot.yaml"), "--policy", "nowhere"])
    assert code == 2
    err = capsys.readouterr().err
    assert "'nowhere' is neither 'scripted' nor a checkpoint folder" in err and "did not answer" not in err


def test_the_authors_robot_file_with_no_robot_names_the_arm_port():
    """On a machine with no robot, the paper's robot file ends with exit 2 naming the first part's port."""
    env = dict(os.environ, PYTHONPATH=str(REPO), HF_HUB_OFFLINE="1")
    command = [sys.executable, "-m", "anywherevla.app.cli", "run", "find the bottle"]
    command += ["--robot", "configs/hermesbot.yaml"]
    done = subprocess.run(command, cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 2, done.stderr
    assert "the arm (port /dev/ttyACM0) did not answer" in done.stderr


@pytest.mark.parametrize("silent", ["arm", "base", "LiDAR", "camera wrist"])
def test_a_part_that_does_not_answer_is_named_and_nothing_moves(rig, silent, capsys):
    overrides = {}
    if silent == "arm":
        nobody = SerialCable()  # a port that exists, with nothing behind it
        rig["silent_cable"] = nobody
        overrides["port"] = nobody.robot_end
    elif silent == "base":
        nobody = SerialCable()
        overrides["base"] = {"type": "modbus", "port": nobody.robot_end}
    elif silent == "camera wrist":
        camera = {"type": "opencv", "index_or_path": "/dev/no-such-camera", "fps": 15, "width": 64, "height": 48}
        overrides["cameras"] = {"wrist": camera}
    if silent != "LiDAR":
        start_lidar(rig)
    path = robot_file(rig, **overrides)
    start = time.monotonic()
    code = main(["run", "find the bottle", "--robot", str(path), "--detector", "owlv2"])
    elapsed = time.monotonic() - start
    err = capsys.readouterr().err
    if silent in ("arm", "base"):
        nobody.close()
    assert code == 2
    assert f"the {silent} (" in err and "did not answer" in err
    # The command gives up at the deadline; the slack is for a loaded machine's imports and thread start-up,
    # which at a load average of 8 took several seconds (the deadline itself is the robot's, 10 s).
    assert elapsed <= deploy.DeployConfig().connect_deadline_s + 20.0
    assert not any(setpoints(rig)), "a wheel was commanded"


def test_check_reads_every_sensor_once(rig, capsys):
    start_lidar(rig)
    assert main(["run", "--robot", str(robot_file(rig)), "--check"]) == 0
    out = capsys.readouterr().out
    assert "joints shoulder_pan" in out and "odometry x 0.000 m" in out
    assert "one rotation," in out and "points" in out
    assert "camera wrist" in out and "frame 48x64x3" in out
    assert "depth valid 100 %" in out
    assert not any(setpoints(rig))


def test_owlv2_weights_missing_from_the_cache_say_how_to_fetch_them(rig, tmp_path, monkeypatch, capsys):
    from huggingface_hub import constants

    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    monkeypatch.setattr(constants, "HF_HUB_CACHE", str(tmp_path / "empty_hf_home" / "hub"))
    start_lidar(rig)
    assert main(["run", "find the bottle", "--robot", str(robot_file(rig)), "--detector", "owlv2"]) == 2
    err = capsys.readouterr().err
    assert "huggingface-cli download google/owlv2-base-patch16-ensemble" in err
    assert not any(setpoints(rig))


def test_commands_are_read_one_after_another(monkeypatch):
    class Args:
        instruction = None
        detector = "owlv2"

    monkeypatch.setattr(sys, "stdin", io.StringIO("find the bottle\nfly to the moon\nfind the cup\n\nfind the can\n"))
    commands = list(deploy._commands(Args()))
    assert [(folder, g.target.class_name) for folder, g in commands] == [
        ("command_1", "bottle"),
        ("command_2", "cup"),
    ]


# ----- safety -----------------------------------------------------------------------------------------
DRIVER = """
import sys, time
from anywherevla.app.deploy import Interrupted, SafetyGuard
from anywherevla.robots.hermesbot.config_hermesbot import ModbusBaseConfig
from anywherevla.robots.hermesbot.modbus_base import ModbusBase
from anywherevla.robots.interface import WallClock

base = ModbusBase(ModbusBaseConfig(port=sys.argv[1]))
base.connect()
try:
    with SafetyGuard(base.halt):
        print("driving", flush=True)
        while True:  # what the navigator does: a velocity command every cycle
            base.set_velocity(0.3, 0.0)
            time.sleep(0.04)
except Interrupted as signal_:
    sys.exit(128 + signal_.signum)
finally:
    base.disconnect()
"""


@pytest.fixture
def driven_base():
    """A process driving the emulated controllers forward through the real driver, as the mission does."""
    cable = SerialCable()
    peer = ModbusControllers(cable.device_end)
    env = dict(os.environ, PYTHONPATH=str(REPO))
    process = subprocess.Popen(
        [sys.executable, "-c", DRIVER, cable.robot_end], env=env, stdout=subprocess.PIPE, text=True
    )
    assert process.stdout.readline().strip() == "driving"
    assert wait_for(lambda: wheel_radps(peer).min() > 1.0, 10), "the wheels never turned"
    yield process, peer
    if process.poll() is None:
        process.kill()
    process.wait(10)
    peer.close()
    cable.close()


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_wheels_at_once(driven_base, signum):
    process, peer = driven_base
    process.send_signal(signum)
    stopped_after = wait_for(lambda: not wheel_radps(peer).any(), 2.0)
    assert stopped_after is not None and stopped_after <= STOP_WITHIN_S, stopped_after
    assert process.wait(10) == 128 + signum


def test_a_killed_process_is_stopped_by_the_controllers_watchdog(driven_base):
    """SIGKILL leaves no one to send a stop: the controllers' own 0.5 s command timeout must. The last
    setpoint came at most one control period (0.04 s) before the kill, so the wheels stop 0.5 s after
    it; the bound asserted is that plus the 0.5 s a stop is allowed."""
    process, peer = driven_base
    timeout_s = ModbusBaseConfig().controller_timeout_s
    killed = time.monotonic()
    process.kill()
    process.wait(10)
    stopped_after = wait_for(lambda: not wheel_radps(peer).any(), 3.0)
    assert stopped_after is not None and stopped_after <= timeout_s + STOP_WITHIN_S, stopped_after
    last = max(t for c in peer.controllers.values() for t, _ in c.setpoint_log)
    assert last <= killed + 0.01
    assert all(c.setpoint_log[-1][1] != 0 for c in peer.controllers.values()), "the stop was not the watchdog's"


@pytest.fixture
def base_rig():
    cable = SerialCable()
    peer = ModbusControllers(cable.device_end)
    yield cable, peer
    peer.close()
    cable.close()


def test_max_speed_caps_the_wheels(base_rig):
    cable, peer = base_rig
    config = HermesBotConfig(cameras={}, nav_camera=None, base=ModbusBaseConfig(port=cable.robot_end))
    mission = MissionConfig()
    cap_speed(config, mission, 0.2)
    assert config.base.max_linear_speed_mps == pytest.approx(0.2)
    assert config.base.max_angular_speed_radps == pytest.approx(1.5 * 0.2 / 0.5)
    assert mission.navigator.follower.max_linear_speed_mps == pytest.approx(0.2)
    assert mission.navigator.follower.max_angular_speed_radps == pytest.approx(0.8 * 0.2 / 0.3)
    driver = ModbusBase(config.base)
    driver.connect()
    try:
        end = time.monotonic() + 1.5
        while time.monotonic() < end:
            driver.set_velocity(1.0, 0.0)
            time.sleep(0.04)
        top_radps = 0.2 / config.base.wheel_radius_m
        assert wheel_radps(peer) == pytest.approx([top_radps, top_radps], rel=0.03)
        counts = top_radps * TICKS_PER_REV / (2 * math.pi * GEAR_RATIO)
        assert max(abs(v) for v in setpoints({"base": peer})) <= math.ceil(counts)
    finally:
        driver.disconnect()


def test_space_pauses_and_q_stops_through_a_terminal(base_rig):
    cable, peer = base_rig
    driver = ModbusBase(ModbusBaseConfig(port=cable.robot_end))
    driver.connect()
    controls = OperatorControls(driver.halt, driver.resume)
    ended = []

    def mission():  # what the mission's robot does before every motion command
        try:
            while True:
                controls.before_motion()
                driver.set_velocity(0.2, 0.0)
                time.sleep(0.04)
        except StopRequested as err:
            ended.append(str(err))

    keyboard, terminal = os.openpty()
    try:
        with KeyReader(terminal, controls, poll_s=0.01):
            threading.Thread(target=mission, daemon=True).start()
            assert wait_for(lambda: wheel_radps(peer).min() > 1.0, 5)
            os.write(keyboard, b" ")
            paused_after = wait_for(lambda: not wheel_radps(peer).any(), 2.0)
            assert paused_after is not None and paused_after <= STOP_WITHIN_S
            time.sleep(0.3)
            assert controls.paused and not wheel_radps(peer).any(), "the base moved while paused"
            os.write(keyboard, b" ")
            assert wait_for(lambda: wheel_radps(peer).min() > 1.0, 5), "it did not resume"
            os.write(keyboard, b"q")
            assert wait_for(lambda: not wheel_radps(peer).any(), 2.0) is not None
            assert wait_for(lambda: ended, 2.0) is not None and ended == ["stopped by the operator"]
    finally:
        driver.disconnect()
        os.close(keyboard)
        os.close(terminal)


# ----- layers -----------------------------------------------------------------------------------------
def _anywherevla_imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return {n for n in names if n.startswith("anywherevla.")}


def test_the_robot_side_reads_no_simulator():
    """The deploy path imports neither the simulator nor the evaluation, at module level or in a function."""
    for path in ("app/deploy.py", "app/preflight.py", "mission/assembly.py"):
        imports = _anywherevla_imports(REPO / "anywherevla" / path)
        assert imports and not [n for n in imports if n.startswith(("anywherevla.sim", "anywherevla.eval"))]


# ----- parts falling silent during a mission ---------------------------------------------------------
class FlakyRobot:
    """A robot whose LiDAR is silent while ``lidar_silent`` is set (its newest rotation grows old); its base
    is the real driver."""

    def __init__(self, driver):
        self.base = driver
        self.clock = WallClock()
        self.lidar_silent = threading.Event()
        self._scan = SimpleNamespace(stamp_s=self.clock.now(), seq=1)

    def read_scan(self):
        if not self.lidar_silent.is_set():
            self._scan = SimpleNamespace(stamp_s=self.clock.now(), seq=self._scan.seq + 1)
        return self._scan

    def send_base_velocity(self, v_mps, w_radps):
        self.base.set_velocity(v_mps, w_radps)


def drive(proxy, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        proxy.send_base_velocity(0.2, 0.0)
        time.sleep(0.04)


def test_a_silent_lidar_is_waited_for_with_the_base_held_then_the_mission_goes_on(base_rig):
    from anywherevla.app.deploy import OperatorRobot, PartLost

    cable, peer = base_rig
    driver = ModbusBase(ModbusBaseConfig(port=cable.robot_end))
    driver.connect()
    robot = FlakyRobot(driver)
    proxy = OperatorRobot(robot, OperatorControls(driver.halt, driver.resume), outage_s=1.5)
    try:
        drive(proxy, 1.0)
        assert wheel_radps(peer).min() > 1.0
        robot.lidar_silent.set()
        speeds = []
        sampler = threading.Timer(0.3, lambda: speeds.append(wheel_radps(peer)))  # before the 0.5 s watchdog
        threading.Timer(1.0, robot.lidar_silent.clear).start()
        sampler.start()
        assert proxy.read_scan().seq > 1  # waited for, not raised
        assert not speeds[0].any(), "the base drove while the LiDAR was silent"
        assert [part for part, _ in proxy.outages] == ["LiDAR"] and proxy.outages[0][1] >= 0.9
        drive(proxy, 1.0)
        assert wheel_radps(peer).min() > 1.0, "the base did not go on"
        robot.lidar_silent.set()  # for good: the mission ends, naming the part
        with pytest.raises(PartLost, match="the LiDAR has not answered for 1.5 s"):
            proxy.read_scan()
        assert not wheel_radps(peer).any()
    finally:
        driver.disconnect()


def test_a_lost_base_link_is_waited_for_and_the_wheels_restart_from_rest(base_rig):
    from anywherevla.app.deploy import OperatorRobot

    cable, peer = base_rig
    driver = ModbusBase(ModbusBaseConfig(port=cable.robot_end))
    driver.connect()
    proxy = OperatorRobot(FlakyRobot(driver), OperatorControls(driver.halt, driver.resume), outage_s=5.0)
    try:
        drive(proxy, 1.0)
        cable.unplug()
        threading.Timer(1.0, cable.plug).start()
        drive(proxy, 4.0)  # commands wait while the link is down, then go on
        assert [part for part, _ in proxy.outages] == ["base"]
        assert wheel_radps(peer).min() > 1.0, "the base did not go on after the link came back"
        # Nothing was written while the cable was out; after it, the setpoints ramp up from rest again.
        right = peer.controllers[1].setpoint_log
        gap = max(range(1, len(right)), key=lambda k: right[k][0] - right[k - 1][0])
        assert right[gap][0] - right[gap - 1][0] >= 0.9
        after = [value for _, value in right[gap:]]
        assert after[0] < max(after) and after[0] <= after[-1]
    finally:
        driver.disconnect()


# ----- on the twin ------------------------------------------------------------------------------------
@pytest.fixture
def twin(tmp_path):
    """``anywherevla twin`` of the apartment, seed 0, in a process of its own; yields its folder and a function
    that stops it and returns its truth."""
    out = tmp_path / "twin"
    env = dict(os.environ, PYTHONPATH=str(REPO), HF_HUB_OFFLINE="1")
    command = [sys.executable, "-m", "anywherevla.app.cli", "twin", "--world", "apartment", "--seed", "0"]
    process = subprocess.Popen(
        [*command, "--out", str(out), "--duration", "900"], env=env, stdout=subprocess.PIPE, text=True
    )
    line = process.stdout.readline()
    assert "ready" in line, line

    def stop() -> dict:
        """Stop the twin; its truth.json."""
        process.send_signal(signal.SIGTERM)
        process.wait(120)
        return yaml.safe_load((out / "truth.json").read_text())

    yield out, stop
    if process.poll() is None:
        process.kill()
        process.wait(10)


def test_a_command_runs_on_the_twin_through_the_real_drivers(twin, tmp_path, capsys):
    """The robot-side command on the twin's serial ports, UDP and cameras: every part answers, the mission
    runs its phases and writes its report, and the twin's truth counts no contact."""
    folder, stop_twin = twin
    config = str(folder / "hermesbot_twin.yaml")
    assert main(["run", "--robot", config, "--check"]) == 0
    assert "did not answer" not in capsys.readouterr().err
    out = tmp_path / "run"
    code = main(["run", "find the bottle", "--robot", config, "--detector", "twin", "--radius", "1", "--out", str(out)])
    assert code in (0, 1)
    report = yaml.safe_load((out / "report.json").read_text())
    assert report["phases"][0]["name"] == "explore" and report["robot"] == config
    assert "truth_xyz" not in str(report) and "modules" not in report
    assert (out / "map.png").stat().st_size > 0
    assert code == (0 if report["success"] else 1)
    assert stop_twin()["contacts"] == 0


def test_a_servo_that_does_not_answer_for_a_moment_is_waited_for(rig):
    from anywherevla.app.deploy import OperatorRobot
    from anywherevla.robots.hermesbot import HermesBot

    config = HermesBotConfig.from_yaml(robot_file(rig), cameras={}, lidar=None, nav_camera=None)
    robot = HermesBot(config)
    robot.connect(calibrate=False)
    proxy = OperatorRobot(robot, OperatorControls(robot.base.halt, robot.base.resume), outage_s=3.0)
    try:
        rig["arm"].query("mute", 1, 0.5)  # the shoulder_pan servo ignores every packet for 0.5 s
        observation = proxy.get_observation()
        assert "shoulder_pan.pos" in observation
        assert [part for part, _ in proxy.outages] == ["arm"]
    finally:
        robot.disconnect()
