import textwrap

import numpy as np
import pytest

from anywherevla.sim.world import (
    WorldError,
    builtin_worlds,
    load_world,
    parse_world,
)
from anywherevla.sim.world_model import ROBOT_RADIUS_M
from tests.sim.helpers import one_room_world


def test_builtin_worlds_are_listed_and_valid():
    assert {"apartment", "lab"} <= set(builtin_worlds())
    apartment = load_world("apartment")
    assert 70 <= apartment.area_m2 <= 90
    assert len(apartment.rooms) >= 4 and len(apartment.doors) >= 3
    lab = load_world("lab")
    lo, hi = lab.bounds()
    assert (hi - lo)[0] >= 20 and (hi - lo)[1] >= 15


@pytest.mark.parametrize("name", builtin_worlds())
def test_every_builtin_world_holds_the_papers_scene(name):
    world = load_world(name)  # valid: the start is free, furniture in rooms, objects on furniture
    assert "bottle" in [o.cls for o in world.objects]  # the paper's command's target
    assert all(door.width_m > 2 * ROBOT_RADIUS_M for door in world.doors)  # the robot passes every door
    seeded = load_world(name, seed=0, radius_m=5.0)  # the paper's trials: objects within R_e = 5 m
    assert seeded.objects != world.objects and len(seeded.objects) == len(world.objects)


@pytest.mark.parametrize("name", ["studio", "office", "house"])
def test_the_other_layouts_have_surfaces_of_several_heights_and_look_alike_objects(name):
    world = load_world(name)
    heights = {world.furniture_by_name(o.on).top_z_m for o in world.objects}
    assert len(heights) >= 3, f"{name}: objects on surfaces of {sorted(heights)} m only"
    classes = [o.cls for o in world.objects]
    assert classes.count("bottle") >= 2  # two instances: the command must pick one


def test_shared_edge_has_one_wall_and_door_cuts_it():
    world = parse_world(
        {
            "name": "two",
            "rooms": [{"name": "a", "min": [0, 0], "max": [4, 4]}, {"name": "b", "min": [4, 0], "max": [8, 4]}],
            "doors": [{"at": [4, 2], "width_m": 1.0}],
            "robot": {"start": {"xy": [2, 2]}},
        }
    )
    on_shared = [w for w in world.walls() if w.start[0] == 4 and w.end[0] == 4]
    assert len(on_shared) == 2  # one wall line, split by the door
    spans = sorted((w.box()[0][1] - w.box()[1][1], w.box()[0][1] + w.box()[1][1]) for w in on_shared)
    assert spans[0][1] == pytest.approx(1.5) and spans[1][0] == pytest.approx(2.5)  # the opening
    assert spans[0][0] == pytest.approx(-0.05) and spans[1][1] == pytest.approx(4.05)  # corners closed


def _error(data) -> WorldError:
    with pytest.raises(WorldError) as info:
        parse_world(data, source="bad.yaml")
    return info.value


def test_unknown_key_is_named():
    err = _error(
        one_room_world(
            furniture=[{"name": "t", "type": "table", "center": [4, 2], "size_m": [1, 1, 0.7], "colour": "red"}]
        )
    )
    assert err.source == "bad.yaml" and "furniture[0]" in err.entry and "colour" in err.reason


def test_person_stop_distance_must_be_metres():
    person = {"waypoints": [[1, 1], [5, 1]], "stop_distance_m": -1}
    err = _error(one_room_world(people=[person]))
    assert err.entry == "people[0].stop_distance_m" and ">= 0" in err.reason
    world = parse_world(one_room_world(people=[{"waypoints": [[1, 1], [5, 1]]}]))
    assert world.people[0].stop_distance_m == 0.3


def test_unknown_top_level_key():
    err = _error(one_room_world(lights=[]))
    assert "lights" in err.reason


def test_object_on_missing_furniture():
    err = _error(one_room_world(objects=[{"class": "bottle", "on": "kitchen_table"}]))
    assert "objects[0]" in err.entry and "kitchen_table" in err.reason and "does not exist" in err.reason


def test_overlapping_furniture():
    err = _error(
        one_room_world(
            furniture=[
                {"name": "t1", "type": "table", "center": [4, 2], "size_m": [1, 1, 0.7]},
                {"name": "t2", "type": "desk", "center": [4.5, 2.2], "size_m": [1, 1, 0.7], "yaw_deg": 30},
            ]
        )
    )
    assert "t2" in err.entry and "overlaps furniture 't1'" in err.reason


def test_door_on_no_wall():
    err = _error(one_room_world(doors=[{"at": [3, 2], "width_m": 0.9}]))
    assert "doors[0]" in err.entry and "no wall" in err.reason


def test_robot_start_inside_obstacle():
    err = _error(
        one_room_world(furniture=[{"name": "sofa", "type": "sofa", "center": [2.3, 2], "size_m": [1, 1, 0.8]}])
    )
    assert err.entry == "robot.start" and "sofa" in err.reason
    err = _error(one_room_world(robot={"start": {"xy": [0.1, 2.0]}}))
    assert err.entry == "robot.start" and "wall" in err.reason


def test_unknown_types_and_classes():
    assert (
        "unknown furniture type"
        in _error(
            one_room_world(furniture=[{"name": "x", "type": "piano", "center": [4, 2], "size_m": [1, 1, 1]}])
        ).reason
    )
    furniture = [{"name": "t", "type": "table", "center": [4, 2], "size_m": [1, 1, 0.7]}]
    assert (
        "unknown object class"
        in _error(one_room_world(furniture=furniture, objects=[{"class": "phone", "on": "t"}])).reason
    )


def test_errors_from_a_file_name_the_file(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text(
        textwrap.dedent(
            """
            name: broken
            rooms: [{name: r, min: [0, 0], max: [5, 5]}]
            furniture: [{name: t, type: table, center: [2, 2], size_m: [1, 1, 0.75]}]
            objects: [{class: cup, on: shelf}]
            robot: {start: {xy: [4, 4]}}
            """
        )
    )
    with pytest.raises(WorldError) as info:
        load_world(path)
    assert str(path) in str(info.value) and "shelf" in str(info.value)


def test_seed_randomises_reproducibly_within_radius():
    a = load_world("apartment", seed=7, radius_m=3.0)
    b = load_world("apartment", seed=7, radius_m=3.0)
    c = load_world("apartment", seed=8, radius_m=3.0)
    assert a.objects == b.objects
    assert a.objects != c.objects
    start = np.asarray(a.robot.xy)
    for obj in a.objects:
        support = a.furniture_by_name(obj.on)
        assert support.is_support
        corners = support.footprint()
        assert np.min(np.linalg.norm(corners - start, axis=1)) <= 3.0 + max(support.size_m[:2])
    # a randomised world is still a valid world
    positions = np.array([a.object_position(o) for o in a.objects])
    assert np.all(np.isfinite(positions))
