import math

import numpy as np
import pytest

from anywherevla.navigation.exploration.frontiers import (
    FrontierCandidate,
    FrontierConfig,
    best_viewing_yaw,
    chunk_by_bearing,
    first_feasible,
    frontier_clusters,
    frontier_mask,
    nearest_by_path,
    non_maximum_suppression,
    select_frontier_goal,
    standoff_goal,
    within_radius,
)
from anywherevla.navigation.mapping.grids import FREE, OCCUPIED, UNKNOWN, GridSnapshot

RES = 0.1


def snapshot(state: np.ndarray) -> GridSnapshot:
    """A coverage grid where every cell's camera-seen flag follows its state."""
    occupancy = state.astype(np.int8)
    return GridSnapshot(occupancy, np.full(state.shape, 0.5, np.float32), state != UNKNOWN, (0.0, 0.0), RES)


def corridor(width=40):
    """Rows 0-19 free, rows 20+ unknown, an occupied stub on row 20 at cols 0-9."""
    state = np.full((40, width), UNKNOWN, dtype=np.int16)
    state[:20] = FREE
    state[20, :10] = OCCUPIED
    return state


def test_mask_is_dilated_free_and_unknown_away_from_occupied():
    mask = frontier_mask(corridor())
    expected = np.zeros((40, 40), bool)
    expected[20, 12:] = True  # the unknown row touching free space, minus 2 cells around the stub
    assert np.array_equal(mask, expected)


def test_small_clusters_are_dropped():
    state = corridor()
    state[5:7, 30:32] = UNKNOWN  # a 2x2 hole inside free space: a 4-cell frontier
    labels, sizes = frontier_clusters(frontier_mask(state), min_cells=20)
    assert sizes.tolist() == [28]
    assert np.all(labels[5:7, 30:32] == 0)
    _, all_sizes = frontier_clusters(frontier_mask(state), min_cells=1)
    assert sorted(all_sizes.tolist()) == [4, 28]


def test_chunks_by_bearing_of_at_most_eta_k_cells():
    state = corridor(width=120)
    grid = snapshot(state)
    labels, sizes = frontier_clusters(frontier_mask(state), 20)
    assert sizes.tolist() == [108]  # cols 12..119
    chunks = chunk_by_bearing(labels, sizes, grid, robot_xy=(6.6, 0.5), chunk_cells=50)
    assert [len(c.cells) for c in chunks] == [36, 36, 36]
    xs = sorted(c.centroid_xy[0] for c in chunks)
    assert xs == pytest.approx([3.0, 6.6, 10.2], abs=1e-6)  # cols 12-47, 48-83, 84-119
    assert all(c.centroid_xy[1] == pytest.approx(2.05) for c in chunks)


def test_standoff_pulls_the_goal_back_toward_the_robot():
    state = corridor()
    grid = snapshot(state)
    labels, sizes = frontier_clusters(frontier_mask(state), 20)
    (chunk,) = chunk_by_bearing(labels, sizes, grid, robot_xy=(2.6, 0.5), chunk_cells=50)
    goal = standoff_goal(chunk, grid, robot_xy=(chunk.centroid_xy[0], 0.5), standoff_m=0.5)
    assert goal.xy == pytest.approx([chunk.centroid_xy[0], 2.05 - 0.5])
    assert goal.distance_m == pytest.approx(2.05 - 0.5 - 0.5)


def _candidate(x, y, gain=100, distance=1.0):
    return FrontierCandidate(np.array([x, y]), 0.0, gain, np.array([x, y]), 30, distance)


def test_radius_filter_from_the_exploration_centre():
    kept = within_radius([_candidate(1, 0), _candidate(6, 0), _candidate(0, 4.9)], center_xy=(0, 0), radius_m=5.0)
    assert [tuple(c.xy) for c in kept] == [(1, 0), (0, 4.9)]


def test_yaw_gain_counts_unknown_cells_in_the_wedge():
    state = corridor()
    grid = snapshot(state)
    config = FrontierConfig()
    (best,) = best_viewing_yaw([_candidate(2.05, 1.55)], state, grid, config)
    # the unknown half-plane is at +y: the best of 15 yaws (24 deg apart) is 96 deg or 72 deg
    assert math.degrees(best.yaw) in (pytest.approx(72.0), pytest.approx(96.0))
    # brute force: unknown cells within R_g whose bearing is within alpha of that yaw
    rows, cols = np.indices(state.shape)
    center_rc = grid.world_to_cell([2.05, 1.55])
    cx = (cols - center_rc[1]) * RES
    cy = (rows - center_rc[0]) * RES
    r = np.hypot(cx, cy)
    bearing = np.arctan2(cy, cx)
    diff = np.abs((bearing - best.yaw + np.pi) % (2 * np.pi) - np.pi)
    expected = np.sum((state == UNKNOWN) & (r <= 1.5) & (r > 0) & (diff <= np.radians(35)))
    assert best.gain == expected


def test_nms_keeps_the_best_within_d_min():
    kept = non_maximum_suppression([_candidate(0, 0, 80), _candidate(0.5, 0, 120), _candidate(2.0, 0, 60)], 1.0)
    assert [(tuple(c.xy), c.gain) for c in kept] == [((0.5, 0), 120), ((2.0, 0), 60)]


def test_first_candidate_with_a_feasible_path_wins():
    cands = [_candidate(1, 0, distance=1), _candidate(2, 0, distance=2), _candidate(3, 0, distance=3)]
    goal, unreachable = first_feasible(cands, lambda xy: xy[:, 0] > 1.5)
    assert tuple(goal.xy) == (2, 0) and [tuple(c.xy) for c in unreachable] == [(1, 0)]
    goal, unreachable = first_feasible(cands, lambda xy: np.zeros(len(xy), bool))
    assert goal is None and len(unreachable) == 3


def test_nearest_by_path_when_paths_are_planned():
    """With planned paths, the goal is the candidate with the shortest path; those without a path that are
    nearer in a straight line than the goal are the unreachable ones; the list comes shortest path first."""
    cands = [_candidate(1, 0, distance=1), _candidate(2, 0, distance=2), _candidate(3, 0, distance=3)]
    lengths = {1: 9.0, 2: 2.5, 3: np.inf}
    goal, unreachable, ordered = nearest_by_path(cands, lambda xy: np.array([lengths[int(x)] for x in xy[:, 0]]))
    assert tuple(goal.xy) == (2, 0) and goal.path_length_m == 2.5 and unreachable == []
    assert [tuple(c.xy) for c in ordered] == [(2, 0), (1, 0), (3, 0)]
    lengths = {1: np.inf, 2: np.inf, 3: 4.0}
    goal, unreachable, _ = nearest_by_path(cands, lambda xy: np.array([lengths[int(x)] for x in xy[:, 0]]))
    assert tuple(goal.xy) == (3, 0) and [tuple(c.xy) for c in unreachable] == [(1, 0), (2, 0)]
    goal, unreachable, _ = nearest_by_path(cands, lambda xy: np.full(len(xy), np.inf))
    assert goal is None and len(unreachable) == 3
    with pytest.raises(ValueError, match="2 lengths for 3 goals"):
        nearest_by_path(cands, lambda xy: np.ones(2))


def test_select_frontier_goal_end_to_end():
    state = corridor(width=120)
    grid = snapshot(state)
    selection = select_frontier_goal(
        grid, robot_xy=(1.0, 1.0), center_xy=(1.0, 1.0), config=FrontierConfig(exploration_radius_m=8.0)
    )
    assert selection.clusters == 1 and selection.frontier_cells == 108
    assert selection.goal is not None
    distances = [c.distance_m for c in selection.candidates]
    assert distances == sorted(distances)  # nearest first
    assert selection.goal is selection.candidates[0]
    assert all(np.linalg.norm(c.xy - (1.0, 1.0)) <= 8.0 for c in selection.candidates)
    assert len(selection.candidates) == 2  # the third chunk is beyond R_e
    assert all(c.gain >= 50 for c in selection.candidates)
    # blacklisting the nearest goal moves on to the next
    first = selection.goal.xy
    again = select_frontier_goal(
        grid,
        (1.0, 1.0),
        (1.0, 1.0),
        FrontierConfig(exploration_radius_m=8.0),
        blacklisted=lambda xy: np.linalg.norm(xy - first, axis=1) < 0.5,
    )
    assert np.linalg.norm(again.goal.xy - first) >= 0.5
    # by path: the straight-line nearest goal has the longer path, so the other wins
    by_path = select_frontier_goal(
        grid,
        (1.0, 1.0),
        (1.0, 1.0),
        FrontierConfig(exploration_radius_m=8.0),
        path_lengths=lambda xy: np.where(np.linalg.norm(xy - first, axis=1) < 1e-9, 20.0, 5.0),
    )
    assert np.linalg.norm(by_path.goal.xy - first) > 0.5 and by_path.goal.path_length_m == 5.0
    assert [c.path_length_m for c in by_path.candidates] == [5.0, 20.0]
    # everything known: no frontier, no goal
    done = select_frontier_goal(snapshot(np.full((40, 40), FREE, np.int16)), (1, 1), (1, 1))
    assert done.goal is None and done.frontier_cells == 0
