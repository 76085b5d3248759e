"""`lerobot-calibrate --robot.type=hermesbot` (plain draccus, no plugin arguments read) finds the robot
through the `lerobot_robot_hermesbot` plugin distribution and runs LeRobot's SO-101 calibration against
the emulated servos: Enter at the middle pose, the joints moved through their ranges, Enter again."""

import importlib.metadata
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

from anywherevla.sim.twin.servo_bus import HOMING, MAX_LIMIT, MIN_LIMIT, FeetechBus, _sign_magnitude
from anywherevla.sim.twin.so101_arm import SO101_IDS

REPO = Path(__file__).resolve().parents[3]
START_STEPS = {i: 1900 + 25 * i for i in SO101_IDS.values()}  # the arm resting near its middle
LOW, HIGH = 600, 700  # how far each joint is moved below and above the middle


def plugin_environment(tmp_path: Path) -> dict[str, str]:
    """The environment with the plugin distribution visible: installed (`pip install -e
    lerobot_robot_hermesbot`), or else the same metadata a pip install writes, on PYTHONPATH."""
    env = dict(os.environ)
    try:
        importlib.metadata.distribution("lerobot_robot_hermesbot")
    except importlib.metadata.PackageNotFoundError:
        info = tmp_path / "site" / "lerobot_robot_hermesbot-0.1.0.dist-info"
        info.mkdir(parents=True)
        (info / "METADATA").write_text("Metadata-Version: 2.1\nName: lerobot_robot_hermesbot\nVersion: 0.1.0\n")
        env["PYTHONPATH"] = os.pathsep.join([str(tmp_path / "site"), str(REPO), env.get("PYTHONPATH", "")])
    return env


class Console:
    """The calibration's terminal: its output collected, lines typed into its input."""

    def __init__(self, process: subprocess.Popen):
        self.process = process
        self.output = ""
        self._lock = threading.Lock()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for chunk in iter(lambda: self.process.stdout.read1(4096), b""):
            with self._lock:
                self.output += chunk.decode(errors="replace")

    def wait_for(self, text: str, timeout_s: float) -> None:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            with self._lock:
                if text in self.output:
                    return
            if self.process.poll() is not None:
                break
            time.sleep(0.05)
        raise AssertionError(f"'{text}' never appeared; the calibration printed:\n{self.output[-3000:]}")

    def enter(self) -> None:
        self.process.stdin.write(b"\n")
        self.process.stdin.flush()


def test_lerobot_calibrate_runs_the_so101_calibration(tmp_path):
    arm = FeetechBus(list(SO101_IDS.values()), positions=START_STEPS)
    calibration_dir = tmp_path / "calibration"
    command = [
        str(Path(sys.executable).parent / "lerobot-calibrate"),
        "--robot.type=hermesbot",
        "--robot.discover_packages_path=anywherevla",
        "--robot.id=bench",
        f"--robot.calibration_dir={calibration_dir}",
        f"--robot.port={arm.port}",
        "--robot.arm_reply_timeout_ms=250",
        "--robot.use_base=false",
        "--robot.base=null",
        "--robot.lidar=null",
        "--robot.nav_camera=null",
        "--robot.cameras={}",
    ]
    process = subprocess.Popen(
        command,
        cwd=tmp_path,  # not the repository: the plugin must come from the installed distribution
        env=plugin_environment(tmp_path),
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
    )
    console = Console(process)
    try:
        console.wait_for("middle of its range of motion", 120)
        console.enter()
        console.wait_for("Recording positions", 20)
        # Each joint (but the fully turning wrist_roll) through its range, relative to the new middle 2047.
        for motor, i in SO101_IDS.items():
            if motor != "wrist_roll":
                for steps in (2047 - LOW, 2047 + HIGH, 2047):
                    arm.query("set_position", i, steps)
                    time.sleep(0.15)
        console.enter()
        assert process.wait(60) == 0, console.output[-3000:]
    finally:
        if process.poll() is None:
            process.kill()
    try:
        saved = json.loads((calibration_dir / "bench.json").read_text())
        assert "Calibration saved to" in console.output
        assert set(saved) == set(SO101_IDS)
        for motor, i in SO101_IDS.items():
            # LeRobot's half-turn homing puts the resting pose at 2047; the ranges are what the joints did.
            assert saved[motor]["homing_offset"] == START_STEPS[i] - 2047, motor
            expected = (0, 4095) if motor == "wrist_roll" else (2047 - LOW, 2047 + HIGH)
            assert (saved[motor]["range_min"], saved[motor]["range_max"]) == expected, motor
            # ... and the servos hold the same calibration now.
            assert _sign_magnitude(arm.query("word", i, HOMING), 11) == START_STEPS[i] - 2047
            assert (arm.query("word", i, MIN_LIMIT), arm.query("word", i, MAX_LIMIT)) == expected
    finally:
        arm.close()
