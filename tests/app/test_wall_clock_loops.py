"""The robot side's loops on the wall clock: `run --robot` on the twin commands the base steadily (the
intervals between the mission's `send_base_velocity` commands within the robot's bounds: p99 <= 100 ms, max
<= 300 ms), also when the detector takes a second per frame, and KISS-ICP registers the rotations."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import anywherevla  # noqa: F401  (registers the robot and camera types)
from anywherevla.app.cli import main

REPO = Path(__file__).resolve().parents[2]
# The bounds on the intervals between base commands (seconds).
P99_BOUND_S, MAX_BOUND_S = 0.100, 0.300
# Share of the rotations the LiDAR odometry must register.
REGISTERED_SHARE = 0.95


@pytest.fixture(scope="module")
def twin(tmp_path_factory):
    """``anywherevla twin`` of the apartment, seed 0, in a process of its own; yields its robot file."""
    out = tmp_path_factory.mktemp("twin")
    env = dict(os.environ, PYTHONPATH=str(REPO), HF_HUB_OFFLINE="1")
    command = [sys.executable, "-m", "anywherevla.app.cli", "twin", "--world", "apartment", "--seed", "0"]
    process = subprocess.Popen(
        [*command, "--out", str(out), "--duration", "900"], env=env, stdout=subprocess.PIPE, text=True
    )
    line = process.stdout.readline()
    assert "ready" in line, line
    yield out / "hermesbot_twin.yaml"
    process.send_signal(signal.SIGTERM)
    try:
        process.wait(120)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait(10)


@pytest.mark.parametrize("detector", ["twin", "twin_slow"])
def test_the_base_is_commanded_steadily_while_the_robot_looks_for_the_bottle(twin, detector, tmp_path):
    out = tmp_path / "run"
    args = ["run", "find the bottle", "--robot", str(twin), "--detector", detector, "--radius", "1", "--out", str(out)]
    code = main(args)
    assert code in (0, 1)
    report = yaml.safe_load((out / "report.json").read_text())
    commands = report["base_commands"]
    assert commands["commands"] >= 100, commands  # the controller drove the base for seconds
    assert commands["interval_p99_s"] <= P99_BOUND_S, commands
    assert commands["interval_max_s"] <= MAX_BOUND_S, commands
    assert report["loops"]["detection"]["ticks"] >= 1
    odometry = report["localization"]
    delivered = odometry["rotations"] + odometry["rotations_missed"]
    assert odometry["scans_used"] >= REGISTERED_SHARE * delivered, odometry
