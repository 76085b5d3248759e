import math

import numpy as np
import pytest

from anywherevla.navigation.footprint import FootprintConfig
from anywherevla.navigation.mapping.grids import OCCUPIED, UNKNOWN
from anywherevla.navigation.motion.costmap import Costmap, CostmapConfig
from tests.navigation.motion import RES, snapshot, walled_room


def _single_obstacle(size: int = 41) -> tuple[np.ndarray, tuple[int, int]]:
    occupancy = np.zeros((size, size), dtype=np.int8)
    centre = (size // 2, size // 2)
    occupancy[centre] = OCCUPIED
    return occupancy, centre


def _centre_distance(shape, cell) -> np.ndarray:
    rows, cols = np.indices(shape)
    return np.hypot(rows - cell[0], cols - cell[1]) * RES


def test_lethal_zone_is_the_robot_radius_from_the_obstacle_cell_edge():
    occupancy, centre = _single_obstacle()
    costmap = Costmap(occupancy, (0.0, 0.0), RES)
    distance = _centre_distance(occupancy.shape, centre)
    lethal_distance = FootprintConfig().radius_m + RES / 2
    assert costmap.footprint == FootprintConfig()
    wider = Costmap(occupancy, (0.0, 0.0), RES, footprint=FootprintConfig(radius_m=0.4))
    assert wider.lethal_distance_m == pytest.approx(0.4 + RES / 2) and wider.lethal.sum() > costmap.lethal.sum()
    assert costmap.lethal_distance_m == pytest.approx(lethal_distance)
    assert np.all(costmap.lethal[distance < lethal_distance - 1e-6])
    assert not np.any(costmap.lethal[distance >= lethal_distance - 1e-6])
    assert np.all(costmap.cost[costmap.lethal] == 1.0)
    assert np.allclose(costmap.obstacle_distance_m, distance, atol=1e-5)


def test_inflation_cost_decays_with_distance_and_ends_at_the_band():
    occupancy, centre = _single_obstacle()
    config = CostmapConfig()
    costmap = Costmap(occupancy, (0.0, 0.0), RES, config)
    distance = _centre_distance(occupancy.shape, centre)
    band_end = costmap.lethal_distance_m + config.inflation_radius_m
    band = ~costmap.lethal & (distance <= band_end)
    expected = np.exp(-config.inflation_decay_per_m * (distance[band] - costmap.lethal_distance_m))
    assert np.allclose(costmap.cost[band], expected, atol=1e-5)
    assert np.all((costmap.cost[band] > 0) & (costmap.cost[band] <= 1))
    assert np.all(costmap.cost[distance > band_end + 1e-6] == 0.0)
    # monotone: farther cells never cost more
    order = np.argsort(distance[band])
    assert np.all(np.diff(costmap.cost[band][order]) <= 1e-6)


def test_unknown_cells_cost_or_lethal_as_configured():
    occupancy = np.zeros((30, 30), dtype=np.int8)
    occupancy[:, 20:] = UNKNOWN
    allowed = Costmap(occupancy, (0.0, 0.0), RES, CostmapConfig(unknown_cost=0.4))
    assert np.allclose(allowed.cost[:, 20:], 0.4)
    assert not allowed.lethal.any()
    assert np.all(allowed.cost[:, :20] == 0.0)
    lethal = Costmap(occupancy, (0.0, 0.0), RES, CostmapConfig(unknown_is_lethal=True))
    assert lethal.lethal[:, 20:].all() and not lethal.lethal[:, :20].any()
    # world queries outside the array count as unknown
    outside = np.array([[-5.0, -5.0]])
    assert allowed.cost_at(outside)[0] == pytest.approx(0.4) and not allowed.is_lethal(outside)[0]
    assert lethal.is_lethal(outside)[0]
    assert not allowed.is_known_free(np.array([[2.0, 1.0]]))[0]  # unknown is not known free
    assert allowed.is_known_free(np.array([[0.8, 1.0]]))[0]


def test_from_snapshot_crops_to_the_known_cells_and_keeps_the_lattice():
    occupancy = np.full((200, 300), UNKNOWN, dtype=np.int8)
    room = walled_room(4.0, 3.0)
    occupancy[50 : 50 + room.shape[0], 100 : 100 + room.shape[1]] = room
    snap = snapshot(occupancy, origin_xy=(-8.0, -4.0))
    config = CostmapConfig()
    costmap = Costmap.from_snapshot(snap, config)
    margin = math.ceil(config.crop_margin_m / RES)
    assert costmap.shape == (room.shape[0] + 2 * margin, room.shape[1] + 2 * margin)
    # same lattice: a world point maps to the same cell contents
    xy = snap.cell_to_world(np.array([60, 120]))
    rc = costmap.world_to_cell(xy)
    assert np.allclose(costmap.cell_to_world(rc), xy)
    assert costmap.known[tuple(rc)] and not costmap.occupied[tuple(rc)]
    wall_xy = snap.cell_to_world(np.array([50, 120]))
    assert costmap.occupied[tuple(costmap.world_to_cell(wall_xy))]
    # an included point far out widens the crop
    far = snap.cell_to_world(np.array([180, 280]))
    wider = Costmap.from_snapshot(snap, config, include_xy=far)
    assert wider.contains(far) and not costmap.contains(far)
    whole = Costmap.from_snapshot(snap, config, crop=False)
    assert whole.shape == occupancy.shape


def test_clearance_is_continuous_inside_a_cell():
    occupancy, centre = _single_obstacle()
    costmap = Costmap(occupancy, (0.0, 0.0), RES)
    obstacle_xy = costmap.cell_to_world(np.array(centre))
    points = obstacle_xy + np.array([[0.30, 0.0], [0.31, 0.0], [0.33, 0.0]])
    clearance = costmap.clearance_at(points)
    assert np.allclose(clearance, [0.30, 0.31, 0.33], atol=1e-9)
    assert np.all(costmap.obstacle_distance_at(points) >= 0.0)


def test_empty_grid_and_bad_input():
    free = Costmap(np.zeros((10, 10), dtype=np.int8), (0.0, 0.0), RES)
    assert np.isinf(free.obstacle_distance_m).all() and not free.lethal.any()
    assert np.isinf(free.clearance_at(np.array([0.2, 0.2])))
    with pytest.raises(ValueError, match="2D"):
        Costmap(np.zeros(10, dtype=np.int8), (0.0, 0.0), RES)
    with pytest.raises(ValueError, match="resolution"):
        Costmap(np.zeros((3, 3), dtype=np.int8), (0.0, 0.0), 0.0)
    with pytest.raises(ValueError, match="unknown_cost"):
        CostmapConfig(unknown_cost=1.5)
    with pytest.raises(ValueError, match="radius_m"):
        FootprintConfig(radius_m=-0.1)
    with pytest.raises(ValueError, match="empty"):
        Costmap.from_snapshot(snapshot(np.zeros((0, 0), dtype=np.int8)))
