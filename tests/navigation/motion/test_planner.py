import numpy as np
import pytest

from anywherevla.navigation.mapping.grids import OCCUPIED, UNKNOWN
from anywherevla.navigation.motion.costmap import Costmap
from anywherevla.navigation.motion.planner import (
    GOAL_IN_COLLISION,
    GOAL_IN_UNKNOWN,
    GOAL_OUTSIDE_MAP,
    NO_PATH,
    START_IN_COLLISION,
    START_OUTSIDE_MAP,
    GlobalPlanner,
    PlannerConfig,
    grid_graph,
    grid_node,
)
from tests.navigation.motion import RES, snapshot, wall_x, walled_room


def _two_rooms(door=(2.0, 2.9)) -> Costmap:
    """8 m x 5 m, split by a wall at x = 4 m with a 0.9 m door (y 2.0..2.9)."""
    return Costmap.from_snapshot(snapshot(wall_x(walled_room(8.0, 5.0), 4.0, door)))


def _check_path(costmap, plan, start, goal):
    assert plan.ok, plan.reason
    path = plan.path
    assert path.ndim == 2 and path.shape[1] == 2
    assert np.allclose(path[0], start) and np.allclose(path[-1], goal)
    assert not costmap.is_lethal(path[1:]).any()
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    assert plan.length_m == pytest.approx(steps.sum())
    assert steps.max() <= 0.2  # dense enough for the follower
    return path


def test_path_goes_through_the_door_and_keeps_out_of_the_lethal_zone():
    costmap = _two_rooms()
    start, goal = np.array([1.0, 1.0]), np.array([7.0, 4.0])
    plan = GlobalPlanner().plan(costmap, start, goal)
    path = _check_path(costmap, plan, start, goal)
    crossing = path[np.argmin(np.abs(path[:, 0] - 4.04))]
    assert 2.0 < crossing[1] < 2.9  # through the door
    assert costmap.obstacle_distance_at(path[1:-1]).min() >= costmap.lethal_distance_m - 1e-6
    assert plan.length_m < 1.15 * (np.linalg.norm([3.0, 1.45]) + np.linalg.norm([3.0, 1.55]))


def test_inflation_keeps_the_path_off_the_walls_where_there_is_room():
    costmap = Costmap.from_snapshot(snapshot(walled_room(8.0, 2.0)))  # a 2 m corridor
    start, goal = np.array([0.8, 1.0]), np.array([7.2, 1.0])
    plan = GlobalPlanner().plan(costmap, start, goal)
    path = _check_path(costmap, plan, start, goal)
    # the whole path runs where the inflation cost is zero: > lethal + inflation band from the walls
    assert np.all(costmap.cost_at(path) == 0.0)
    # without costs the planner may hug the lethal edge; with them it never has to
    hugging = GlobalPlanner(PlannerConfig(cost_weight=0.0)).plan(costmap, [0.8, 0.45], [7.2, 0.45])
    weighted = GlobalPlanner().plan(costmap, [0.8, 0.45], [7.2, 0.45])
    assert np.mean(costmap.cost_at(weighted.path)) < np.mean(costmap.cost_at(hugging.path))


def test_failures_have_reasons():
    closed = _two_rooms(door=None)
    planner = GlobalPlanner()
    assert planner.plan(closed, [1.0, 1.0], [7.0, 4.0]).reason == NO_PATH
    failed = planner.plan(closed, [1.0, 1.0], [7.0, 4.0])
    assert failed.path is None and not failed and failed.length_m == np.inf
    assert planner.plan(closed, [1.0, 1.0], [4.04, 2.5]).reason == GOAL_IN_COLLISION  # in the wall
    assert planner.plan(closed, [1.0, 1.0], [40.0, 2.5]).reason == GOAL_OUTSIDE_MAP
    assert planner.plan(closed, [-40.0, 1.0], [1.0, 2.5]).reason == START_OUTSIDE_MAP
    occupancy = walled_room(6.0, 4.0)
    occupancy[10:40, 50:70] = UNKNOWN
    partly_unknown = Costmap.from_snapshot(snapshot(occupancy))
    goal = [4.8, 2.0]
    assert planner.plan(partly_unknown, [1.0, 1.0], goal).ok  # unknown allowed by default
    strict = GlobalPlanner(PlannerConfig(allow_unknown_goal=False))
    assert strict.plan(partly_unknown, [1.0, 1.0], goal).reason == GOAL_IN_UNKNOWN


def test_start_in_the_lethal_zone_plans_out():
    costmap = _two_rooms()
    start = np.array([0.25, 1.0])  # 0.17 m from the wall's cell: pushed against the wall
    assert costmap.is_lethal(start)
    plan = GlobalPlanner().plan(costmap, start, [7.0, 4.0])
    path = _check_path(costmap, plan, start, [7.0, 4.0])
    assert path[1, 0] > start[0]  # escapes into the room, not through the wall
    assert np.linalg.norm(path[1] - start) <= 0.6
    # buried deep in an obstacle: no free cell within the escape radius
    occupancy = walled_room(6.0, 4.0)
    occupancy[10:40, 10:40] = OCCUPIED
    buried = Costmap.from_snapshot(snapshot(occupancy))
    assert GlobalPlanner().plan(buried, [2.0, 2.0], [5.0, 2.0]).reason == START_IN_COLLISION


def test_distance_field_answers_many_goals_like_single_plans():
    costmap = _two_rooms()
    planner = GlobalPlanner()
    start = np.array([1.0, 1.0])
    goals = np.array([[7.0, 4.0], [2.0, 4.0], [6.0, 1.0], [3.5, 2.5], [4.04, 1.0], [30.0, 1.0]])
    field = planner.distance_field(costmap, start)
    lengths = field.path_lengths_m(goals)
    costs = field.costs_to(goals)
    reachable = field.reachable(goals)
    for k, goal in enumerate(goals):
        plan = planner.plan(costmap, start, goal)
        assert plan.ok == reachable[k], goal
        if plan.ok:
            assert costs[k] == pytest.approx(plan.cost)
            # grid-path length vs the smoothed path's: within a few percent
            assert lengths[k] == pytest.approx(plan.length_m, rel=0.05)
            assert field.path_to(goal).length_m == pytest.approx(plan.length_m)
        else:
            assert np.isinf(lengths[k]) and np.isinf(costs[k])
    assert list(reachable) == [True, True, True, True, False, False]
    assert np.array_equal(planner.reachable(costmap, start, goals), lengths)
    assert planner.is_reachable(costmap, start, goals[0]) and not planner.is_reachable(costmap, start, goals[4])


def test_path_cost_matches_the_plan_and_is_infinite_through_obstacles():
    costmap = _two_rooms()
    planner = GlobalPlanner()
    plan = planner.plan(costmap, [1.0, 1.0], [7.0, 4.0])
    assert planner.path_cost(costmap, plan.path) == pytest.approx(plan.cost, rel=0.1)
    through_wall = np.stack([np.linspace(1.0, 7.0, 80), np.full(80, 1.0)], axis=1)
    assert planner.path_cost(costmap, through_wall) == np.inf


def test_grid_graph_is_8_connected_with_metric_weights():
    blocked = np.zeros((3, 3), dtype=bool)
    graph = grid_graph(blocked, np.zeros((3, 3)), 0.1, cost_weight=4.0)
    centre, right, diagonal = (int(grid_node(rc, 3)) for rc in ([1, 1], [1, 2], [2, 2]))
    assert graph.nnz == 4 * 3 + 4 * 5 + 8  # corners, edges, centre
    assert graph[centre, right] == pytest.approx(0.1) and graph[centre, diagonal] == pytest.approx(0.1 * np.sqrt(2))
    blocked[1, 1] = True
    graph = grid_graph(blocked, np.full((3, 3), 0.5), 0.1, cost_weight=4.0)
    left = int(grid_node([1, 0], 3))
    assert graph[centre].nnz == 0 and graph[left, centre] == 0
    corner, edge = int(grid_node([0, 0], 3)), int(grid_node([0, 1], 3))
    assert graph[corner, edge] == pytest.approx(0.1 * 3.0)  # 1 + 4 * 0.5


def test_bad_points_and_config_are_rejected():
    costmap = _two_rooms()
    with pytest.raises(ValueError, match="goal_xy"):
        GlobalPlanner().plan(costmap, [1.0, 1.0], [np.nan, 1.0])
    with pytest.raises(ValueError, match="smoothing_window_cells"):
        PlannerConfig(smoothing_window_cells=4)
    with pytest.raises(ValueError, match="cost_weight"):
        PlannerConfig(cost_weight=-1.0)
    assert RES == costmap.resolution_m
