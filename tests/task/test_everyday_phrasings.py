"""Sentences people say: requests, 'go find', descriptions, a second sentence saying where, world furniture
names, unknown verbs, and the open vocabulary of the robot's detector."""

import pytest

from anywherevla.task import (
    ParserConfig,
    Relation,
    TaskParseError,
    parse_instruction,
    require_object_classes,
)
from anywherevla.task.corpus import read_world_names

LAB = read_world_names("lab")
LAB_NAMES = {"room_names": LAB.rooms, "furniture_names": LAB.furniture}


def relations(graph) -> set:
    return {(r.relation, r.reference, r.names) for r in graph.target.relations}


def test_go_find_then_where_it_should_be():
    g = parse_instruction("Go find my book. It should be on the desk in office b.", **LAB_NAMES)
    assert g.node_types == ["find"]
    assert g.target.class_name == "book"
    assert relations(g) == {("on", "desk", ()), ("in_room", "office_b", ())}


def test_a_polite_question_with_a_description_and_a_named_table():
    g = parse_instruction("Hey robot, could you bring me the cup sitting on the meeting table?", **LAB_NAMES)
    assert g.node_types == ["find", "approach", "manipulate", "navigate"]
    assert g.target.class_name == "cup" and g.final_location.kind == "user"
    assert relations(g) == {("on", "table", ("meeting_table",))}
    assert g.to_dict()["target"]["relations"][0]["names"] == ["meeting_table"]


def test_a_wish_is_a_request_to_bring():
    g = parse_instruction("I'd like the red mug from the kitchen, please.")
    assert (g.target.class_name, g.target.color, g.final_location.kind) == ("cup", "red", "user")
    assert relations(g) == {("in_room", "kitchen", ())}


def test_would_you_mind_and_the_ing_form():
    g = parse_instruction("Would you mind getting me the bottle that is on the kitchen counter?")
    assert g.node_types == ["find", "approach", "manipulate", "navigate"]
    assert relations(g) == {("on", "counter", ()), ("in_room", "kitchen", ())}


def test_throw_is_not_an_action_and_the_known_verbs_are_listed():
    with pytest.raises(TaskParseError) as err:
        parse_instruction("throw the bottle")
    message = str(err.value)
    assert "'throw' is not an action the robot knows" in message
    assert "pick up, grab, take, get, put, place, drop, bring, fetch, give, carry, find" in message


def test_words_before_a_furniture_name_no_world_names_are_noted():
    g = parse_instruction("bring me the bowl from the meeting table")
    assert relations(g) == {("on", "table", ())}
    assert any("'meeting'" in note and "not checked" in note for note in g.notes)
    assert "names" not in g.to_dict()["target"]["relations"][0]
    # a world's own name is kept, every furniture it may be when several share the words
    g = parse_instruction("bring me the bottle on the workbench", **LAB_NAMES)
    assert relations(g) == {("on", "table", ("workbench_1", "workbench_2", "workbench_3"))}
    assert Relation("on", "table", "furniture").names == ()


def test_a_statement_alone_asks_for_nothing():
    with pytest.raises(TaskParseError, match="names 'my book' but not what to do"):
        parse_instruction("My book is on the desk.")
    with pytest.raises(TaskParseError, match="refers to no object"):
        parse_instruction("It's on the desk. Bring it to me.")


def test_the_open_vocabulary_takes_the_class_from_the_sentence():
    g = parse_instruction("pick up the stapler", open_vocabulary=True)
    assert g.target.class_name == "stapler"
    assert g.detector_queries == ["stapler"]
    assert g.vla_prompt == "Pick up the stapler and place it in the blue box"
    g = parse_instruction("bring me the small red stapler next to the laptop", open_vocabulary=True)
    assert (g.target.class_name, g.target.color) == ("stapler", "red")
    assert g.detector_queries == ["red stapler", "laptop"]
    assert g.vla_prompt == "Pick up the red stapler and place it in the blue box"
    # known classes keep their synonyms; furniture, rooms and vague words are no objects
    assert parse_instruction("fetch the mug", open_vocabulary=True).target.class_name == "cup"
    with pytest.raises(TaskParseError, match="only a small object"):
        parse_instruction("bring me the table", open_vocabulary=True)
    with pytest.raises(TaskParseError, match="does not name an object"):
        parse_instruction("bring me something", open_vocabulary=True)
    # without it the built-in classes are the vocabulary
    with pytest.raises(TaskParseError, match="'stapler'.*objects: bottle, cup"):
        parse_instruction("pick up the stapler")


def test_an_open_vocabulary_needs_no_place_class_among_known_classes():
    config = ParserConfig(default_place_class="crate", default_place_color="gray")
    g = parse_instruction("pick up the stapler", config=config, open_vocabulary=True)
    assert g.place.description == "gray crate" and g.place.on_robot


def test_a_closed_detector_refuses_what_its_world_does_not_hold():
    world = ["bottle", "cup", "can"]
    graph = parse_instruction("pick up the stapler", open_vocabulary=True)
    with pytest.raises(TaskParseError, match="the simulated world has no stapler; it has: bottle, cup, can"):
        require_object_classes(graph, world)
    # the robot's own box is on its deck: not needed in the world; a reference object or a container is
    require_object_classes(parse_instruction("put the cup in the blue box"), world)
    with pytest.raises(TaskParseError, match="has no bowl"):
        require_object_classes(parse_instruction("put the cup in the red bowl"), world)
    with pytest.raises(TaskParseError, match="has no apple"):
        require_object_classes(parse_instruction("grab the can next to the apple"), world)


@pytest.mark.parametrize(
    "text",
    ["throw the bottle", "pick up the laptop and the bottle", "", "put the cup on the table", "hello"],
)
def test_open_vocabulary_refusals_stay_refusals(text):
    with pytest.raises(TaskParseError):
        parse_instruction(text, open_vocabulary=True)


def test_a_wish_with_the_verb_after_the_object():
    text = "I'd like the can from the counter put in your box, please, and then come back to me"
    lab_classes = read_world_names("lab").object_classes
    for open_vocabulary in (False, True):  # the built-in classes, and the simulated world's detector (`--world lab`)
        g = parse_instruction(text, open_vocabulary=open_vocabulary, **LAB_NAMES)
        require_object_classes(g, lab_classes)
        assert g.node_types == ["find", "approach", "manipulate", "navigate"]
        assert g.target.class_name == "can" and g.target.color is None
        assert relations(g) == {("on", "counter", ())}
        assert g.place.description == "blue box" and g.place.on_robot and g.place.text == "in your box"
        assert g.final_location.kind == "user"
        assert g.vla_prompt == "Pick up the can and place it in the blue box"
    # "have ... brought": the participle is the action, and its destination holds
    g = parse_instruction("have the cup brought to the kitchen")
    assert (g.target.class_name, g.final_location.name) == ("cup", "kitchen")
    # a participle that describes where the object is stays a description
    g = parse_instruction("I'd like the cup left on the table")
    assert relations(g) == {("on", "table", ())} and g.final_location.kind == "user"


def test_a_verb_never_joins_an_open_vocabulary_noun_phrase():
    with pytest.raises(TaskParseError, match="'put' in 'pick up the stapler put in the box': a verb after the object"):
        parse_instruction("pick up the stapler put in the box", open_vocabulary=True)
    assert parse_instruction("pick up the tea set", open_vocabulary=True).target.class_name == "tea set"


def test_the_everyday_sentences_give_their_graphs():
    apartment = read_world_names("apartment")
    g = parse_instruction(
        "hey robot, could you fetch me that white cup sitting on the coffee table?",
        room_names=apartment.rooms,
        furniture_names=apartment.furniture,
    )
    assert (g.target.class_name, g.target.color, g.final_location.kind) == ("cup", "white", "user")
    assert relations(g) == {("on", "table", ("coffee_table",))}
    g = parse_instruction("Take the can from the meeting table, put it in your box and come back to me.", **LAB_NAMES)
    assert g.node_types == ["find", "approach", "manipulate", "navigate"]
    assert relations(g) == {("on", "table", ("meeting_table",))}
    assert g.place.on_robot and g.final_location.kind == "user"
