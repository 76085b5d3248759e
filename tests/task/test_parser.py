"""Instruction parser: the paper's template, its variants, relations, and the instructions it must refuse."""

import json
import random

import pytest

from anywherevla.task import (
    Destination,
    FindNode,
    ManipulateNode,
    ParserConfig,
    PlaceTarget,
    TargetObject,
    TaskGraph,
    TaskParseError,
    parse_instruction,
)

PAPER = "Pick up the bottle and place it in the blue box. And bring the bottle to me."
FULL = ["find", "approach", "manipulate", "navigate"]
PICK_ONLY = ["find", "approach", "manipulate"]


def summary(text: str, **kwargs) -> tuple:
    """(node types, class, colour, relations, place, final location) of an instruction's graph."""
    g = parse_instruction(text, **kwargs)
    relations = {(r.relation, r.reference) for r in g.target.relations}
    place = None if g.place is None else (g.place.class_name, g.place.color)
    final = None if g.final_location is None else (g.final_location.kind, g.final_location.name)
    return g.node_types, g.target.class_name, g.target.color, relations, place, final


def test_the_papers_template():
    g = parse_instruction(PAPER)
    assert g.node_types == FULL
    assert g.target == TargetObject("bottle", None, (), "the bottle")
    assert g.place == PlaceTarget("box", "blue", on_robot=True, text="in the blue box")
    assert g.final_location.kind == "user"
    assert g.vla_prompt == "Pick up the bottle and place it in the blue box"
    manipulate = g.nodes[2]
    assert isinstance(manipulate, ManipulateNode) and manipulate.prompt == g.vla_prompt
    assert g.notes == ()  # nothing was filled in by default


def test_the_papers_template_without_its_final_sentence_stays_with_the_object():
    assert summary("Pick up the bottle and place it in the blue box.") == (
        PICK_ONLY,
        "bottle",
        None,
        set(),
        ("box", "blue"),
        None,
    )


def test_the_paper_style_phrasings():
    assert summary("put the cup into the box and bring it back") == (
        FULL,
        "cup",
        None,
        set(),
        ("box", "blue"),
        ("user", None),
    )
    assert summary("grab the red can from the kitchen table, drop it in the blue box, then come back to me") == (
        FULL,
        "can",
        "red",
        {("on", "table"), ("in_room", "kitchen")},
        ("box", "blue"),
        ("user", None),
    )
    assert summary("bring me the apple") == (FULL, "apple", None, set(), ("box", "blue"), ("user", None))
    # "find" asks where it is: explore until it is mapped, no driving up to it, no picking
    assert summary("find the book") == (["find"], "book", None, set(), None, None)


@pytest.mark.parametrize(
    "text, expected",
    [
        # the paper's limitation: relations
        ("pick up the bottle from the table", (PICK_ONLY, "bottle", None, {("on", "table")}, ("box", "blue"), None)),
        ("take the cup on the shelf", (PICK_ONLY, "cup", None, {("on", "shelf")}, ("box", "blue"), None)),
        ("get the can in the kitchen", (PICK_ONLY, "can", None, {("in_room", "kitchen")}, ("box", "blue"), None)),
        ("grab the book next to the sofa", (PICK_ONLY, "book", None, {("near", "sofa")}, ("box", "blue"), None)),
        # capitals, punctuation, politeness, plurals, synonyms
        ("PICK UP THE BOTTLE!!!", (PICK_ONLY, "bottle", None, set(), ("box", "blue"), None)),
        (
            "Could you please grab the bottles from the table?",
            (PICK_ONLY, "bottle", None, {("on", "table")}, ("box", "blue"), None),
        ),
        ("Can you grab the can?", (PICK_ONLY, "can", None, set(), ("box", "blue"), None)),
        ("Fetch the water bottle.", (FULL, "bottle", None, set(), ("box", "blue"), ("user", None))),
        ("Give me the red mug", (FULL, "cup", "red", set(), ("box", "blue"), ("user", None))),
        (
            "hand me the book from the desk in the bedroom",
            (FULL, "book", None, {("on", "desk"), ("in_room", "bedroom")}, ("box", "blue"), ("user", None)),
        ),
        (
            "pick the bottle up off the floor and come back",
            (FULL, "bottle", None, {("on", "floor")}, ("box", "blue"), ("user", None)),
        ),
        (
            "take the coffee mug to the living room",
            (FULL, "cup", None, set(), ("box", "blue"), ("room", "living_room")),
        ),
        ("bring the apple into the kitchen", (FULL, "apple", None, set(), ("box", "blue"), ("room", "kitchen"))),
        (
            "Grab the small green bottle near the red cup, then return",
            (FULL, "bottle", "green", {("near", "cup")}, ("box", "blue"), ("user", None)),
        ),
        (
            "put the grey tin in the blue container; then head back to me",
            (FULL, "can", "gray", set(), ("box", "blue"), ("user", None)),
        ),
        (
            "drop the apple from the counter into the red bowl and come back",
            (FULL, "apple", None, {("on", "counter")}, ("bowl", "red"), ("user", None)),
        ),
        (
            "place the book lying on the floor in the blue box",
            (PICK_ONLY, "book", None, {("on", "floor")}, ("box", "blue"), None),
        ),
        (
            "go to the kitchen and get the cup",
            (PICK_ONLY, "cup", None, {("in_room", "kitchen")}, ("box", "blue"), None),
        ),
        ("go to the bottle on the counter", (["find", "approach"], "bottle", None, {("on", "counter")}, None, None)),
        ("where is the red apple?", (["find"], "apple", "red", set(), None, None)),
        (
            "look for the notebook in the hallway and come back",
            (["find", "navigate"], "book", None, {("in_room", "hall")}, None, ("user", None)),
        ),
        (
            "Please retrieve the bowl on top of the cabinet for me",
            (FULL, "bowl", None, {("on", "cabinet")}, ("box", "blue"), ("user", None)),
        ),
        (
            "collect the apple beside the bowl and bring it here",
            (FULL, "apple", None, {("near", "bowl")}, ("box", "blue"), ("user", None)),
        ),
        (
            "pick up a bottle of water from the kitchen counter and put it in the box",
            (PICK_ONLY, "bottle", None, {("on", "counter"), ("in_room", "kitchen")}, ("box", "blue"), None),
        ),
        (
            "Take the cup from the bookshelf. Put it in the blue box. Come back.",
            (FULL, "cup", None, {("on", "shelf")}, ("box", "blue"), ("user", None)),
        ),
        ("grab the bottle, and then go back", (FULL, "bottle", None, set(), ("box", "blue"), ("user", None))),
        ("return the book to me", (FULL, "book", None, set(), ("box", "blue"), ("user", None))),
        ("put the brown box in the blue box", (PICK_ONLY, "box", "brown", set(), ("box", "blue"), None)),
        ("carry the can to the bedroom", (FULL, "can", None, set(), ("box", "blue"), ("room", "bedroom"))),
    ],
)
def test_variants(text, expected):
    assert summary(text) == expected


def test_the_prompt_names_the_colour_and_the_canonical_class():
    g = parse_instruction("grab the yellow mug and drop it in the red bowl")
    assert g.vla_prompt == "Pick up the yellow cup and place it in the red bowl"
    assert g.place.on_robot is False
    assert g.detector_queries == ["yellow cup"]


def test_relations_keep_their_words_and_reference_colour():
    g = parse_instruction("pick up the can next to the red cup in the kitchen")
    near, room = g.target.relations
    assert (near.relation, near.reference, near.reference_kind, near.reference_color) == (
        "near",
        "cup",
        "object",
        "red",
    )
    assert near.text == "next to the red cup"
    assert (room.relation, room.reference_kind) == ("in_room", "room")
    # the map must hold red cups too, or "next to" can never be decided
    assert g.detector_queries == ["can", "red cup"]


def test_defaults_filled_in_are_written_down():
    g = parse_instruction("bring me the apple")
    assert any("blue box" in n for n in g.notes)
    g = parse_instruction("fetch the apple")
    assert g.final_location == Destination("user", text="fetch")
    assert any("'fetch' names no destination" in n for n in g.notes)


def test_world_room_names_are_understood_when_given():
    with pytest.raises(TaskParseError, match="'b'"):
        parse_instruction("get the cup from office b")
    g = parse_instruction("get the cup from office b", room_names=["office_a", "office_b"])
    assert [(r.relation, r.reference) for r in g.target.relations] == [("in_room", "office_b")]
    g = parse_instruction("bring the cup to the corridor north", room_names=["corridor_north"])
    assert g.final_location == Destination("room", "corridor_north", text="to the corridor north")


@pytest.mark.parametrize(
    "text, words",
    [
        ("", "asks for nothing"),
        ("   ", "asks for nothing"),
        ("hello", "'hello'"),
        ("Hello robot!", "asks for nothing"),
        ("dance", "'dance' is not an action the robot knows"),
        ("put it in the blue box", "'it' in 'put it in the blue box': it refers to no object"),
        ("place in the blue box", "'place' needs an object"),
        ("drop it in the box and come back", "refers to no object"),
        ("come back to me", "names no object"),
        ("go to the kitchen", "says where to go (the room 'kitchen') but names no object"),
        ("pick up the giraffe", "'giraffe'"),
        ("pick up the table", "only a small object"),
        ("put the cup on the table", "cannot place an object on furniture"),
        ("put the cup in the kitchen", "bring the cup to the kitchen"),
        ("pick up the cup and the bottle", "one instruction moves one object"),
        ("pick up the cup, then bring me the bottle", "already asks for 'the cup'"),
        ("pick up two bottles", "one instruction moves one object"),
        ("don't pick up the bottle", "negations"),
        ("bring the cup to the table", "'to the table'"),
        ("take the cup to the kitchen and bring it to me", "cannot also end at"),
        ("bring the cup to me and then to the kitchen", "'to the kitchen': it has no action"),
        ("put the apple in the red bowl and bring it to me", "cannot also be brought back"),
        ("pick up the shiny bottle", "'shiny'"),
        ("pick up the red blue bottle", "two colours"),
        ("put the box in the box", "could be the blue box itself"),
        ("put the blue box in the blue box", "name its colour"),
        ("the cup on the shelf", "names 'the cup' but not what to do"),
        ("find", "'find' needs an object"),
    ],
)
def test_not_a_task_is_refused_with_what_was_not_understood_and_an_example(text, words):
    with pytest.raises(TaskParseError) as err:
        parse_instruction(text)
    message = str(err.value)
    assert words in message
    assert message.endswith(f'An instruction that works: "{PAPER}"')
    # the example offered does parse
    parse_instruction(err.value.example)


def test_non_text_and_overlong_input_are_refused():
    with pytest.raises(TaskParseError, match="must be text"):
        parse_instruction(None)
    with pytest.raises(TaskParseError, match="more than 500"):
        parse_instruction("pick up the bottle " * 40)


def test_json_has_the_nodes_in_order_and_round_trips():
    g = parse_instruction("grab the red can from the kitchen table, drop it in the blue box, then come back to me")
    d = json.loads(g.to_json())
    assert d == g.to_dict()
    assert [n["type"] for n in d["nodes"]] == FULL
    assert d["target"]["class"] == "can" and d["target"]["attributes"] == {"color": "red"}
    assert d["target"]["relations"][0] == {
        "relation": "on",
        "reference": "table",
        "reference_kind": "furniture",
        "text": "from the kitchen table",
    }
    assert d["place"] == {"class": "box", "color": "blue", "on_robot": True, "text": "in the blue box"}
    assert d["final_location"]["kind"] == "user"
    assert d["nodes"][2]["prompt"] == d["vla_prompt"] == "Pick up the red can and place it in the blue box"
    assert d["instruction"].startswith("grab the red can")


def test_graph_invariants_are_checked():
    target = TargetObject("cup")
    with pytest.raises(ValueError, match="subsequence"):
        TaskGraph("x", target, ())
    with pytest.raises(ValueError, match="subsequence"):
        TaskGraph("x", target, (FindNode(target), FindNode(target)))
    with pytest.raises(ValueError, match="manipulate"):
        TaskGraph("x", target, (FindNode(target),), place=PlaceTarget("box", "blue"))
    with pytest.raises(ValueError, match="final_location"):
        TaskGraph("x", target, (FindNode(target),), final_location=Destination("user"))
    with pytest.raises(ValueError, match="needs a name"):
        Destination("room")


def test_a_different_robot_box_is_configurable():
    g = parse_instruction(
        "pick up the apple", config=ParserConfig(default_place_class="bowl", default_place_color="red")
    )
    assert g.place == PlaceTarget("bowl", "red", on_robot=True)
    assert g.vla_prompt == "Pick up the apple and place it in the red bowl"
    with pytest.raises(ValueError, match="default_place_class"):
        parse_instruction("pick up the apple", config=ParserConfig(default_place_class="crate"))


def test_deterministic():
    sentences = [PAPER, "grab the red can from the kitchen table, drop it in the blue box, then come back to me"]
    sentences += ["bring me the apple", "put the cup into the box and bring it back", "find the book"]
    # the parser's speed is a row of `anywherevla bench` ("instruction parser"), not a test
    assert [parse_instruction(s) for s in sentences] == [parse_instruction(s) for s in sentences]


@pytest.mark.parametrize("open_vocabulary", [False, True])
def test_any_word_salad_is_a_graph_or_a_task_parse_error(open_vocabulary):
    words = (
        "pick up grab take get put place drop bring fetch give me it the a red blue box bottle cup can table shelf "
        "kitchen living room floor from on in into onto next to near back here return come find go approach and "
        "then , . ? ! of water for us over down up this that them two cabinet sofa counter top inside out off by "
        "would you mind id like i where is should be sitting which left my stapler meeting its they look bringing"
    ).split()
    rng = random.Random(0)
    parsed = 0
    for _ in range(3000):
        text = " ".join(rng.choice(words) for _ in range(rng.randint(0, 12)))
        try:
            graph = parse_instruction(text, open_vocabulary=open_vocabulary)
        except TaskParseError as err:
            assert "did not understand" in str(err) or "must be text" in str(err)
            continue
        parsed += 1
        assert json.loads(graph.to_json()) == graph.to_dict()
        assert graph.node_types[0] == "find"
    assert parsed > 0


def test_the_object_classes_are_an_argument():
    # an open-vocabulary detector's names: the parser understands them, and only them
    classes = ["laptop", "remote control", "cup", "box"]
    g = parse_instruction("bring me the black laptop from the desk", object_classes=classes)
    assert (g.target.class_name, g.target.color) == ("laptop", "black")
    assert parse_instruction("grab the remote controls", object_classes=classes).target.class_name == "remote control"
    assert parse_instruction("fetch the mug", object_classes=classes).target.class_name == "cup"  # a synonym of cup
    with pytest.raises(TaskParseError, match=r"'bottle'.*objects: laptop, remote control, cup, box"):
        parse_instruction("pick up the bottle", object_classes=classes)
    with pytest.raises(TaskParseError, match="'laptop'"):
        parse_instruction("pick up the laptop")  # the built-in classes by default
    assert parse_instruction(PAPER, object_classes=["bottle", "box"]) == parse_instruction(PAPER)


@pytest.mark.parametrize(
    "classes, message",
    [
        (["Laptop"], "'laptop'"),
        (["laptops"], "'laptop'"),
        ([], "at least one class"),
        ("laptop", "not the string"),
        (["laptop"], "default_place_class must be an object class"),  # the robot's box is not among them
    ],
)
def test_object_classes_that_cannot_be_matched_are_refused(classes, message):
    with pytest.raises(ValueError, match=message):
        parse_instruction("pick up the laptop", object_classes=classes)
