"""`anywherevla bench`: every module's row, with real numbers, on the screen and in the JSON file."""

from __future__ import annotations

import json
import math
import time

from anywherevla.cli import main
from anywherevla.eval.bench import Stopwatch

# The modules the benchmark must time (the evaluation issue's list, SLAM and the simulator added).
MODULES = (
    "LiDAR scan simulation",
    "SLAM: KISS-ICP + wheel odometry, per scan",
    "semantic map: frame update (5 detections)",
    "semantic map: aggregation (25 000 points)",
    "grid update per scan",
    "frontier selection (with path checks)",
    "global plan across the map",
    "follower step",
    "scripted policy step",
    "scripted plan (once per grasp)",
    "SmolVLA step (tiny, CPU)",
    "mission loop (one control cycle)",
    "simulator (not on the robot)",
)
PAPER = {
    "SLAM: KISS-ICP + wheel odometry, per scan": "25 ms @ 10 Hz",
    "semantic map: frame update (5 detections)": "45 ms @ 15 Hz",
    "SmolVLA step (tiny, CPU)": "20 ms @ 15 Hz",
}


def test_quick_bench_writes_every_row(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["bench", "--quick", "--repetitions", "3", "--out", str(out)]) == 0
    screen = capsys.readouterr().out
    report = json.loads(out.read_text())
    rows = {r["module"]: r for r in report["rows"]}
    assert list(rows) == list(MODULES)
    for name, row in rows.items():
        for key in ("median_ms", "p95_ms", "rate_hz"):
            assert math.isfinite(row[key]) and row[key] > 0, (name, key, row[key])
        assert row["p95_ms"] >= row["median_ms"], name
        assert row["paper"] == PAPER.get(name), name
        assert row["meets_10hz"] == (row["rate_hz"] >= 10.0), name
        assert name in screen, name
        if row["paper"]:
            assert row["paper"] in screen
    assert rows["scripted policy step"]["n"] >= 30 and rows["follower step"]["n"] > 10
    assert all(rows[m]["n"] >= 3 for m in MODULES)
    # A mission-loop cycle is one period of the robot's 0.1 s control clock; the quick run explores for
    # about 3 simulated seconds; the simulator row times the same cycles, and KISS-ICP registers a scan
    # in nearly every one (the LiDAR turns at 10 Hz).
    loop, simulator = rows["mission loop (one control cycle)"], rows["simulator (not on the robot)"]
    mission = report["mission"]
    assert mission["control_period_s"] == 0.1
    assert loop["n"] == simulator["n"] == mission["cycles"]
    assert 2.5 <= mission["simulated_s"] <= 4.0
    assert abs(mission["cycles"] - mission["simulated_s"] / 0.1) <= 2
    assert rows["SLAM: KISS-ICP + wheel odometry, per scan"]["n"] >= mission["cycles"] - 2
    assert abs(loop["rate_hz"] - mission["cycles"] / mission["robot_side_wall_s"]) <= 0.2
    assert not simulator["on_robot"] and not rows["LiDAR scan simulation"]["on_robot"]
    assert report["quick"] and report["repetitions"] == 3
    assert report["machine"]["torch_threads"] >= 1 and report["machine"]["cpus_used"]
    summary = report["summary"]
    vla = "SmolVLA step (tiny, CPU)"
    checked = [r for r in rows.values() if r["on_robot"] and r["periodic"] and r["module"] != vla]
    assert summary["below_10hz"] == [r["module"] for r in checked if not r["meets_10hz"]]
    assert summary["not_periodic"] == ["scripted plan (once per grasp)"]


def test_bad_repetitions_is_exit_2(tmp_path, capsys):
    assert main(["bench", "--repetitions", "0", "--out", str(tmp_path / "b.json")]) == 2
    assert "--repetitions" in capsys.readouterr().err
    assert not (tmp_path / "b.json").exists()


def test_stopwatch_counts_nested_calls_once_and_restores():
    class Simulator:
        def step(self, seconds):
            time.sleep(seconds)

        def scan(self):
            self.step(0.02)  # nested: counted inside scan only
            return "scan"

    sim = Simulator()
    watch = Stopwatch()
    watch.wrap(sim, "step")
    watch.wrap(sim, "scan")
    assert sim.scan() == "scan"
    sim.step(0.01)
    assert 0.03 <= watch.total_s < 0.06
    watch.restore()
    sim.scan()
    assert watch.total_s < 0.06 and "step" not in vars(sim) and "scan" not in vars(sim)
