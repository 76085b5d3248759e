"""The arm's reach windows are computed by IK once and read back from disk by a later process, keyed by what
they depend on; an unreadable table is computed again, and the cache can be switched off."""

from __future__ import annotations

import pytest

from anywherevla.robots import reach_table
from anywherevla.robots.arm_kinematics import ArmKinematics, ReachModel

HEIGHT_M = 0.86  # a bottle's centre on a 0.75 m table


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv(reach_table.CACHE_ENV, str(tmp_path))
    return tmp_path


def _no_ik(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("the window should have come from the table, not from IK")

    monkeypatch.setattr(ArmKinematics, "solve", refuse)


def test_a_window_computed_once_is_read_back_without_ik(cache, monkeypatch):
    computed = ReachModel().horizontal_range(HEIGHT_M)
    assert computed is not None and computed[0] < computed[1]
    assert len(list(cache.glob("reach_*.json"))) == 1
    _no_ik(monkeypatch)
    assert ReachModel().horizontal_range(HEIGHT_M) == computed  # a new model, as in a new process


def test_the_key_follows_what_the_windows_depend_on(cache):
    side = reach_table.table_key(ReachModel())
    assert reach_table.table_key(ReachModel()) == side
    assert reach_table.table_key(ReachModel(pitch_deg=45.0)) != side
    assert reach_table.table_key(ReachModel(ArmKinematics(position_tolerance_m=0.02))) != side
    assert reach_table.table_key(ReachModel(step_m=0.01)) != side


def test_an_unreadable_table_is_computed_again_and_rewritten(cache):
    model = ReachModel()
    path = cache / f"reach_{reach_table.table_key(model)}.json"
    path.write_text("{not json")
    window = model.horizontal_range(HEIGHT_M)
    assert window is not None
    assert reach_table.ReachTable(path).get(round(HEIGHT_M / model.height_step_m)) == (True, window)


def test_the_table_can_be_switched_off(tmp_path, monkeypatch):
    monkeypatch.setenv(reach_table.CACHE_ENV, "off")
    assert reach_table.cache_dir() is None
    monkeypatch.chdir(tmp_path)
    assert ReachModel().horizontal_range(HEIGHT_M) is not None
    assert not list(tmp_path.rglob("reach_*.json"))
