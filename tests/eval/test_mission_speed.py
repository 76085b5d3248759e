"""The mission's real-time factor: the loop it times is the mission's, and its figures add up."""

import pytest

from anywherevla.eval.mission_speed import mission_real_time_factor


def test_the_timed_loop_is_the_missions_at_its_rates():
    run = mission_real_time_factor("apartment", simulated_s=0.5, initial_turn=False)
    # the explorer checks its timeout between navigation steps: at least the time asked for, a second more at most
    assert 0.5 <= run.simulated_s <= 1.6
    # one control cycle and one navigation frame per 0.1 s of the robot's clock
    assert run.control_cycles >= 5 and run.camera_frames == run.control_cycles
    assert 0 < run.simulator_wall_s < run.wall_s
    assert run.real_time_factor == pytest.approx(run.simulated_s / run.wall_s)
    assert run.to_dict()["robot_side_wall_s"] == pytest.approx(run.wall_s - run.simulator_wall_s, abs=1e-3)


def test_bad_durations_are_refused():
    with pytest.raises(ValueError, match="simulated_s"):
        mission_real_time_factor("apartment", simulated_s=0)
