import json
import subprocess
import sys

import pytest

from anywherevla.cli import main


def test_worlds_lists_the_builtins(capsys):
    assert main(["worlds", "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)}
    assert {"apartment", "lab"} <= set(rows)
    assert rows["apartment"]["rooms"] >= 4


def test_bad_world_file_is_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nrooms: [{name: r, min: [0, 0], max: [4, 4]}]\nrobot: {start: {xy: [9, 9]}}\n")
    assert main(["tour", "--world", str(bad), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert str(bad) in err and "robot.start" in err and "outside every room" in err


def test_unknown_world_name_is_exit_2(capsys):
    assert main(["tour", "--world", "castle", "--quiet"]) == 2
    assert "built-in: apartment" in capsys.readouterr().err


def test_usage_error_is_exit_2():
    try:
        main(["frobnicate"])
    except SystemExit as exit_:
        assert exit_.code == 2
    else:
        raise AssertionError("expected a usage error")


def test_tour_writes_its_picture(tmp_path):
    assert main(["tour", "--world", "apartment", "--out", str(tmp_path), "--max-sim-time", "20", "--quiet"]) == 0
    assert (tmp_path / "tour.png").stat().st_size > 50_000
    report = json.loads((tmp_path / "tour.json").read_text())
    assert report["scans"] >= 150 and report["distance_m"] > 1.0


@pytest.mark.parametrize("argv", [["parse", "find the bottle"], ["config"]])
def test_a_closed_pipe_ends_quietly(argv):
    # The reader is gone before the command writes (as `anywherevla config | head -3` once head is done)
    proc = subprocess.Popen(
        [sys.executable, "-m", "anywherevla.cli", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    proc.stdout.close()
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err.decode()
    assert b"Traceback" not in err and b"BrokenPipeError" not in err, err.decode()


def test_run_refuses_an_object_the_simulated_world_lacks_before_starting(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "pick up the stapler", "--world", "apartment", "--out", str(out), "--quiet"]) == 2
    assert (
        "the simulated world has no stapler; it has: bottle, cup, can, book, apple, bowl, box"
        in capsys.readouterr().err
    )
    assert not out.exists()
