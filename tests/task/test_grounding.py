"""Grounding: the object the instruction means, from the semantic map's objects, the grid and the room layout.

The scene, in the map frame (metres): a living room (x 0..5) and a kitchen (x 5..10), 6 m deep, walled.
A dining table (1.2 x 0.8 m, top 0.75 m) stands free in the living room, a sofa (2.0 x 0.9 m) against
nothing, a counter (2.8 x 0.6 m, top 0.90 m) in the kitchen's corner, touching two walls. Bottles: on the table, on
the counter, on the floor, and one in the open kitchen at table height with nothing under it.
"""

import numpy as np
import pytest

from anywherevla.navigation.mapping.grids import FREE, OCCUPIED, GridSnapshot
from anywherevla.navigation.mapping.semantic_map import SemanticObject
from anywherevla.sim.world_model import Room
from anywherevla.task import parse_instruction
from anywherevla.task.grounding import (
    Grounder,
    GroundingConfig,
    NamedRoom,
    SupportPrior,
    footprint_sides,
)

RES = 0.08
ROOMS = (NamedRoom("living_room", (0.0, 0.0), (5.0, 6.0)), NamedRoom("kitchen", (5.0, 0.0), (10.0, 6.0)))
TABLE = ((1.9, 2.6), (3.1, 3.4))  # (min xy, max xy)
SOFA = ((1.5, 4.8), (3.5, 5.7))
COUNTER = ((7.2, 0.0), (10.0, 0.6))  # in the kitchen's south-east corner
BOTTLE = (0.066, 0.066, 0.20)  # extent of a mapped bottle (its points' box)


def make_grid(*boxes) -> GridSnapshot:
    """A 10 x 6 m grid: free inside, walls one cell thick on the border, occupied ``boxes`` (min xy, max xy)."""
    shape = (int(round(6.0 / RES)), int(round(10.0 / RES)))
    occupancy = np.full(shape, FREE, dtype=np.int8)
    occupancy[[0, -1], :] = OCCUPIED
    occupancy[:, [0, -1]] = OCCUPIED
    occupancy[:, shape[1] // 2] = OCCUPIED  # the wall between the rooms (its door does not matter here)
    grid = GridSnapshot(occupancy, np.zeros(shape, np.float32), np.ones(shape, bool), (0.0, 0.0), RES)
    rows, cols = np.indices(shape)
    centres = grid.cell_to_world(np.stack([rows, cols], axis=-1))
    for (x0, y0), (x1, y1) in boxes:
        inside = (centres[..., 0] >= x0) & (centres[..., 0] <= x1) & (centres[..., 1] >= y0) & (centres[..., 1] <= y1)
        occupancy[inside] = OCCUPIED
    return grid


def obj(id_, name, xyz, extent=BOTTLE, confidence=0.8) -> SemanticObject:
    return SemanticObject(
        id=id_,
        class_name=name,
        centroid=np.asarray(xyz, dtype=float),
        covariance=np.eye(3) * 1e-4,
        extent=np.asarray(extent, dtype=float),
        confidence=confidence,
        num_views=10,
        num_points=400,
        density_points_per_m3=1e6,
        coverage=0.5,
        mean_score=0.6,
        first_seen_s=0.0,
        last_seen_s=1.0,
    )


def on_top(xy, top_z, extent=BOTTLE):
    """Centroid of an object standing on a surface at ``top_z`` (its mapped box's bottom 1 cm above it)."""
    return (xy[0], xy[1], top_z + 0.01 + extent[2] / 2)


@pytest.fixture
def scene():
    grid = make_grid(TABLE, SOFA, COUNTER)
    objects = [
        obj(1, "bottle", on_top((2.4, 3.2), 0.75), confidence=0.60),  # on the table
        obj(2, "bottle", on_top((9.3, 0.35), 0.90), confidence=0.95),  # on the counter, seen best
        obj(3, "bottle", (4.0, 5.2, 0.11), confidence=0.90),  # on the living room floor, by the sofa
        obj(4, "bottle", on_top((8.0, 4.0), 0.75), confidence=0.85),  # at table height over empty floor
        obj(5, "red cup", on_top((2.6, 3.0), 0.75, (0.08, 0.08, 0.10))),
        obj(6, "white cup", on_top((8.6, 0.35), 0.90, (0.08, 0.08, 0.10))),
    ]
    return Grounder(lambda: grid, ROOMS), grid, objects


def target(text):
    return parse_instruction(text).target


def test_the_bottle_from_the_table_is_the_one_on_the_table_not_the_best_seen(scene):
    grounder, _, objects = scene
    unconstrained = grounder.choose(target("pick up the bottle"), objects)
    assert unconstrained.object.id == 2  # the paper's behaviour: the most confident bottle
    result = grounder.choose(target("pick up the bottle from the table"), objects)
    assert result.found and result.object.id == 1
    assert "on a table" in result.reason and "fits table" in result.reason
    by_id = {c.object_id: c for c in result.candidates}
    assert set(by_id) == {1, 2, 3, 4}  # the cups are not candidates for a bottle
    assert [by_id[i].satisfied for i in (1, 2, 3, 4)] == [True, False, False, False]
    assert "bottom at 0.76 m" in by_id[1].reasons[1]
    assert "fits counter" in by_id[2].reasons[1] and by_id[2].reasons[1].startswith("not on a table")
    assert "on the floor" in by_id[3].reasons[1]
    assert "no support surface in the grid" in by_id[4].reasons[1]


def test_exploration_goes_past_the_wrong_bottle(scene):
    grounder, _, objects = scene
    accept = grounder.acceptor(target("pick up the bottle from the table"))
    assert [accept(o) for o in objects[:4]] == [True, False, False, False]
    assert grounder.satisfies(target("get the bottle on the counter"), objects[1])


@pytest.mark.parametrize(
    "text, chosen",
    [
        ("pick up the bottle on the counter", 2),
        ("pick up the bottle off the floor", 3),
        ("pick up the bottle in the kitchen", 2),
        ("pick up the bottle in the living room", 3),
        ("pick up the bottle from the living room table", 1),
        ("pick up the bottle next to the red cup", 1),
        ("pick up the bottle next to the cup", 2),  # both bottles stand by a cup: the better seen is taken
        ("pick up the bottle near the white cup", 2),
        ("pick up the bottle next to the sofa", 3),
        ("pick up the bottle from the kitchen table", None),  # the only table is in the living room
        ("pick up the bottle on the shelf", None),
        ("pick up the bottle on the bed", None),
        ("pick up the bottle near the green cup", None),
    ],
)
def test_relations_choose_the_instance(scene, text, chosen):
    grounder, _, objects = scene
    result = grounder.choose(target(text), objects)
    assert (None if result.object is None else result.object.id) == chosen, result.to_dict()
    if chosen is None:
        assert "none is" in result.reason


def test_near_furniture_is_within_the_configured_distance(scene):
    _, grid, objects = scene
    t = target("pick up the bottle next to the sofa")
    assert Grounder(lambda: grid, ROOMS).satisfies(t, objects[2])  # 0.5 m from the sofa's end
    assert not Grounder(lambda: grid, ROOMS, GroundingConfig(near_distance_m=0.3)).satisfies(t, objects[2])
    assert not Grounder(lambda: grid, ROOMS).satisfies(t, objects[3])  # in the open kitchen
    # the bottle on the table is on it, not next to it; the table's footprint would pass for a sofa's
    assert not Grounder(lambda: grid, ROOMS).satisfies(t, objects[0])
    by_the_cup = target("pick up the bottle next to the red cup")
    assert Grounder(lambda: grid, ROOMS, objects_fn=lambda: objects).satisfies(by_the_cup, objects[0])


def test_colour_comes_from_the_map_objects_name(scene):
    grounder, _, _ = scene
    cans = [obj(10, "green can", (2.2, 3.1, 0.83)), obj(11, "red can", (2.8, 3.1, 0.83), confidence=0.5)]
    assert grounder.choose(target("grab the red can"), cans).object.id == 11
    assert grounder.choose(target("grab the can"), cans).object.id == 10
    plain = [obj(12, "can", (2.2, 3.1, 0.83))]
    result = grounder.choose(target("grab the red can"), plain)
    assert not result.found and "ask the detector for 'red can'" in result.candidates[0].reasons[0]
    lenient = Grounder(lambda: None, ROOMS, GroundingConfig(unknown_color_satisfies=True))
    assert lenient.choose(target("grab the red can"), plain).found


def test_synonym_names_in_the_map_are_the_same_class(scene):
    grounder, _, _ = scene
    mugs = [obj(20, "mug", on_top((2.4, 3.2), 0.75, (0.08, 0.08, 0.10)))]
    assert grounder.choose(target("pick up the cup from the table"), mugs).object.id == 20


def test_rooms_must_be_in_the_layout(scene):
    grounder, grid, objects = scene
    t = target("bring me the bottle from the garage")
    assert grounder.unresolvable(t) == ["no room named 'garage' in the layout (rooms: living_room, kitchen)"]
    result = grounder.choose(t, objects)
    assert not result.found and "the layout has no such room" in result.candidates[0].reasons[1]
    assert grounder.unresolvable(target("bring me the bottle from the kitchen")) == []
    # a reference that names several rooms ("office" -> office_a, office_b) is met by any of them
    offices = Grounder(lambda: grid, [NamedRoom("office_a", (0, 0), (5, 6)), NamedRoom("office_b", (5, 0), (10, 6))])
    assert offices.choose(target("get the bottle in the office"), objects[:1]).found
    # without any layout, a room can never be decided
    assert Grounder(lambda: grid).unresolvable(t)[0].endswith("(rooms: none given)")


def test_near_an_object_uses_the_maps_objects_when_given():
    grid = make_grid(TABLE)
    bottle = obj(1, "bottle", on_top((2.4, 3.2), 0.75))
    cup = obj(2, "cup", on_top((2.6, 3.0), 0.75, (0.08, 0.08, 0.10)))
    t = target("pick up the bottle next to the cup")
    assert not Grounder(lambda: grid, objects_fn=lambda: []).satisfies(t, bottle)
    assert Grounder(lambda: grid, objects_fn=lambda: [bottle, cup]).satisfies(t, bottle)
    assert Grounder(lambda: grid).unresolvable(t) == [
        "'next to the cup' needs the map's objects, and the grounder was given none"
    ]
    low = GroundingConfig(reference_min_confidence=0.9)
    assert not Grounder(lambda: grid, config=low, objects_fn=lambda: [bottle, cup]).satisfies(t, bottle)


def test_support_estimate_measures_the_surface_footprint(scene):
    grounder, grid, objects = scene
    table = grounder.support(objects[0])
    assert table.surface_found and not table.on_floor
    assert table.footprint_short_side_m == pytest.approx(0.8, abs=RES)
    assert table.footprint_long_side_m == pytest.approx(1.2, abs=RES)
    assert "table" in table.furniture_types and "counter" not in table.furniture_types
    counter = grounder.support(objects[1], grid)
    assert "counter" in counter.furniture_types and "table" not in counter.furniture_types
    # the walls it touches are opened away: the counter's depth plus one wall cell, not the corner's L
    assert counter.footprint_short_side_m == pytest.approx(0.6 + RES, abs=RES)
    walls_kept = Grounder(lambda: grid, config=GroundingConfig(wall_max_thickness_m=0.0)).support(objects[1])
    assert walls_kept.footprint_short_side_m > 1.2 and "counter" not in walls_kept.furniture_types
    assert grounder.support(objects[2]).on_floor
    assert grounder.support(objects[3]).to_dict()["surface_found"] is False


def test_without_the_surface_requirement_height_alone_decides(scene):
    _, grid, objects = scene
    t = target("pick up the bottle from the table")
    assert not Grounder(lambda: grid).satisfies(t, objects[3])
    assert Grounder(lambda: grid, config=GroundingConfig(require_support_surface=False)).satisfies(t, objects[3])
    # before there is any grid, nothing can be on a table
    assert not Grounder(lambda: None).satisfies(t, objects[0])


def test_custom_priors_and_bad_config():
    grid = make_grid(TABLE)
    bottle = obj(1, "bottle", on_top((2.4, 3.2), 0.75))
    t = target("pick up the bottle from the table")
    high = dict(GroundingConfig().supports, table=SupportPrior((0.95, 1.10), (0.5, 1.6), (0.5, 3.0)))
    assert not Grounder(lambda: grid, config=GroundingConfig(supports=high)).satisfies(t, bottle)
    with pytest.raises(ValueError, match="unknown furniture types"):
        GroundingConfig(supports={"throne": SupportPrior((0.4, 0.5), (0.5, 1.0), (0.5, 1.0))})
    with pytest.raises(ValueError, match="near_distance_m"):
        GroundingConfig(near_distance_m=0.0)
    with pytest.raises(ValueError, match="low <= high"):
        SupportPrior((0.8, 0.4), (0.5, 1.0), (0.5, 1.0))


def test_no_candidate_and_result_json(scene):
    grounder, _, objects = scene
    result = grounder.choose(target("find the apple"), objects)
    assert not result.found and result.reason == "no apple in the map" and result.candidates == ()
    d = grounder.choose(target("pick up the bottle from the table"), objects).to_dict()
    assert d["object_id"] == 1 and len(d["candidates"]) == 4 and d["candidates"][0]["reasons"][0] == "a bottle"


def test_rooms_from_a_world_file_and_footprint_sides():
    room = NamedRoom.from_room(Room("kitchen", (6.0, 0.0), (10.0, 5.0)), offset_xy=(-1.0, 0.5))
    assert room == NamedRoom("kitchen", (5.0, 0.5), (9.0, 5.5))
    assert room.contains((5.1, 1.0)) and not room.contains((5.1, 1.0), margin_m=0.2)
    with pytest.raises(ValueError, match="must lie below"):
        NamedRoom("flat", (0.0, 0.0), (0.0, 3.0))
    # a 10 x 5 cell rectangle turned 30 degrees: its sides, not its axis-aligned box
    u, v = np.meshgrid(np.arange(10) * RES, np.arange(5) * RES)
    angle = np.radians(30)
    cells = np.stack([u.ravel(), v.ravel()], axis=1) @ np.array(
        [[np.cos(angle), np.sin(angle)], [-np.sin(angle), np.cos(angle)]]
    )
    short, long = footprint_sides(cells, RES)
    assert short == pytest.approx(5 * RES, abs=1e-6) and long == pytest.approx(10 * RES, abs=1e-6)


def test_the_grounder_reads_map_names_as_the_object_classes_it_is_given(scene):
    _, grid, objects = scene
    laptop = obj(7, "black laptop", on_top((2.2, 2.9), 0.75, (0.30, 0.22, 0.03)))
    wanted = parse_instruction("pick up the laptop on the table", object_classes=["laptop", "box"]).target
    grounder = Grounder(lambda: grid, ROOMS, object_classes=["laptop", "cup", "box"])
    result = grounder.choose(wanted, [*objects, laptop])
    assert result.found and result.object.id == 7
    assert [c.object_id for c in result.candidates] == [7]
    # a colour in the map's name is read against the given classes as against the built-in ones
    black = parse_instruction("pick up the white laptop", object_classes=["laptop", "box"]).target
    assert not grounder.choose(black, [laptop]).found


def test_an_open_vocabulary_target_is_grounded_by_the_detectors_query(scene):
    _, grid, objects = scene
    stapler = obj(8, "red stapler", on_top((2.2, 2.9), 0.75, (0.15, 0.04, 0.05)))
    grey = obj(9, "gray stapler", on_top((2.4, 2.9), 0.75, (0.15, 0.04, 0.05)))
    wanted = parse_instruction("pick up the red stapler on the table", open_vocabulary=True).target
    result = Grounder(lambda: grid, ROOMS).choose(wanted, [*objects, grey, stapler])
    assert result.found and result.object.id == 8
    assert sorted(c.object_id for c in result.candidates) == [8, 9]  # both are staplers, one is red
    # a class of known words said its own way is the detector's query, not the known class
    shiny = obj(10, "shiny bottle", on_top((2.2, 2.9), 0.75))
    wanted = parse_instruction("pick up the shiny bottle", open_vocabulary=True).target
    result = Grounder(lambda: grid, ROOMS).choose(wanted, [*objects, shiny])
    assert result.found and [c.object_id for c in result.candidates] == [10]
