"""Instruction -> task graph, by a small deterministic grammar (no language model, standard library only).

The paper's template is "Pick up the bottle and place it in the blue box. And bring the bottle to me."; this
parser reads it and its everyday variants:

1. normalise: lower case, apostrophes dropped, words and punctuation as tokens; politeness and filler words
   ("please", "could you", "go and") removed; negations refused;
2. split into clauses at punctuation and at "and", "then", "also", "finally", "after that";
3. read each clause as ``VERB [me] [OBJECT] [particle] [PREPOSITIONAL PHRASE]* [DESTINATION]``, with the
   verb one of pick (pick up, grab, take, get, ...), place (put, drop, place, ...), bring (bring, fetch, give,
   ...), return (come back, return, ...), find (find, look for, ...) or go (go to, approach, ...);
4. an object is a noun phrase: determiner, colour, ignorable size/material words, a room word ("kitchen
   table"), and a head noun naming an object class, a furniture type, a room or the floor (vocabulary in
   :mod:`anywherevla.task.vocabulary`); "it"/"them" refer back to the object already named;
5. prepositional phrases become the target's relations ("from the table" -> on table, "in the kitchen" ->
   in_room kitchen, "next to the sofa" -> near sofa) or, after a place verb, the place container;
6. the clauses are merged into one task: one object, one place, one destination, and the graph's nodes.

Anything not understood raises :class:`TaskParseError` naming the words and giving an instruction that works.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Protocol

from anywherevla.sim.world import OBJECT_CLASSES
from anywherevla.task.graph import (
    ApproachNode,
    Destination,
    FindNode,
    ManipulateNode,
    NavigateNode,
    PlaceTarget,
    Relation,
    TargetObject,
    TaskGraph,
)
from anywherevla.task.vocabulary import (
    FLOOR_WORDS,
    ROOM_NAMES,
    color_name,
    furniture_type,
    normalize_text,
    object_class,
    singular,
)

EXAMPLE = "Pick up the bottle and place it in the blue box. And bring the bottle to me."


class TaskParseError(ValueError):
    """An instruction that is not a task the robot can do: says what was not understood and gives an example."""

    def __init__(self, reason: str, instruction: str = "", example: str = EXAMPLE):
        self.reason = reason
        self.instruction = instruction
        self.example = example
        super().__init__(f'{reason}. An instruction that works: "{example}"')


@dataclass(frozen=True)
class ParserConfig:
    """Defaults the parser fills in where the instruction is silent."""

    # The robot carries what it picks in its own place box on the deck: class and colour of that box
    default_place_class: str = "box"
    default_place_color: str = "blue"
    # Longer texts are refused (a command, not a document)
    max_instruction_chars: int = 500


class InstructionParser(Protocol):
    """What turns an instruction into a task graph. :class:`RuleBasedParser` is the built-in one; another
    (an LLM-backed one, say) only needs this method, and must raise :class:`TaskParseError` on a non-task."""

    def parse(self, text: str, room_names: Iterable[str] = ()) -> TaskGraph: ...


# ----- lexicon ------------------------------------------------------------------------------------------------
PICK, PLACE, BRING, RETURN, FIND, GOTO = "pick", "place", "bring", "return", "find", "go"

_VERBS: dict[tuple[str, ...], str] = {
    **dict.fromkeys(
        [("pick", "up"), ("pick",), ("grab",), ("take",), ("get",), ("collect",), ("grasp",), ("lift",)], PICK
    ),
    **dict.fromkeys([("lift", "up"), ("snatch",), ("seize",), ("take", "out")], PICK),
    **dict.fromkeys(
        [("place",), ("put",), ("drop",), ("drop", "off"), ("set",), ("stash",), ("deposit",), ("leave",)], PLACE
    ),
    **dict.fromkeys([("store",), ("stow",), ("throw",), ("toss",), ("load",), ("pack",), ("move",)], PLACE),
    **dict.fromkeys(
        [("bring",), ("fetch",), ("deliver",), ("carry",), ("retrieve",), ("give",), ("hand",), ("pass",)], BRING
    ),
    ("hand", "over"): BRING,
    **dict.fromkeys(
        [("come", "back"), ("come", "here"), ("come",), ("return",), ("go", "back"), ("head", "back")], RETURN
    ),
    **dict.fromkeys([("get", "back"), ("drive", "back"), ("move", "back"), ("turn", "back")], RETURN),
    **dict.fromkeys(
        [("find",), ("locate",), ("look", "for"), ("search", "for"), ("seek",), ("spot",), ("detect",)], FIND
    ),
    **dict.fromkeys([("where", "is"), ("where", "are"), ("look", "around", "for")], FIND),
    **dict.fromkeys(
        [("go", "to"), ("navigate", "to"), ("drive", "to"), ("move", "to"), ("head", "to"), ("walk", "to")], GOTO
    ),
    **dict.fromkeys([("go", "over", "to"), ("approach",), ("go", "near"), ("drive", "up", "to")], GOTO),
}

# Prepositions -> what they say about the noun phrase after them
SOURCE, ON, ONTO, IN, INTO, AT, NEAR = "source", "on", "onto", "in", "into", "at", "near"
_PREPOSITIONS: dict[tuple[str, ...], str] = {
    ("from",): SOURCE,
    ("off",): SOURCE,
    ("off", "of"): SOURCE,
    ("out", "of"): SOURCE,
    ("on", "top", "of"): ON,
    ("on",): ON,
    ("upon",): ON,
    ("onto",): ONTO,
    ("on", "to"): ONTO,
    ("in",): IN,
    ("inside",): IN,
    ("inside", "of"): IN,
    ("within",): IN,
    ("into",): INTO,
    ("in", "to"): INTO,
    ("at",): AT,
    ("near",): NEAR,
    ("near", "to"): NEAR,
    ("next", "to"): NEAR,
    ("beside",): NEAR,
    ("besides",): NEAR,
    ("by",): NEAR,
    ("close", "to"): NEAR,
    ("around",): NEAR,
}

# Removed wherever they stand (longest first): politeness, address, filler
_FILLERS: tuple[tuple[str, ...], ...] = tuple(
    sorted(
        [
            ("please",),
            ("kindly",),
            ("could", "you"),
            ("can", "you"),
            ("would", "you"),
            ("will", "you"),
            ("i", "want", "you", "to"),
            ("i", "need", "you", "to"),
            ("i", "would", "like", "you", "to"),
            ("id", "like", "you", "to"),
            ("go", "and"),
            ("try", "to"),
            ("hey",),
            ("hi",),
            ("hello",),
            ("robot",),
            ("hermesbot",),
            ("ok",),
            ("okay",),
            ("now",),
            ("just",),
            ("first",),
            ("quickly",),
            ("carefully",),
            ("gently",),
            ("thanks",),
            ("thank", "you"),
            ("lets",),
            ("let", "us"),
        ],
        key=len,
        reverse=True,
    )
)
_SPLIT_WORDS = frozenset({"and", "then", "also", "finally", "afterwards", "afterward"})
_SPLIT_PHRASES = (("after", "that"), ("when", "done"), ("once", "done"))
_NEGATIONS = frozenset({"not", "dont", "never", "no", "without", "nothing", "doesnt"})
_PRONOUNS = frozenset({"it", "them", "this", "that", "one", "these", "those"})
_DETERMINERS = frozenset({"the", "a", "an", "my", "your", "our", "some", "this", "that", "these", "those"})
_QUANTITIES = frozenset({"two", "three", "four", "five", "both", "all", "every", "each", "several", "many"})
_USER_WORDS = frozenset({"me", "us"})
# Size, material and state words: accepted before a noun and ignored (the map knows only class and colour)
_IGNORED_MODIFIERS = frozenset(
    """big small large little tiny huge empty full plastic metal metallic wooden wood glass paper cardboard open
    closed new old clean dirty tall short round square heavy light dark bright other same single""".split()
)
# Words that end a noun phrase
_PARTICLES = frozenset({"up", "down", "away", "over", "back", "here", "there", "to", "for", "of"})
_BOUNDARY_STARTS = frozenset(w for p in _PREPOSITIONS for w in p[:1]) | _PARTICLES | _USER_WORDS

_TOKEN = re.compile(r"[a-z0-9]+|[.!?;,:]")


# ----- noun phrases ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _NounPhrase:
    kind: str  # "object" | "furniture" | "room" | "floor" | "pronoun" | "user"
    value: str = ""  # object class, furniture type, room name
    color: str | None = None
    room: str | None = None  # a room word before the head: "kitchen table"
    text: str = ""


@dataclass
class _Clause:
    verb: str
    verb_text: str
    obj: _NounPhrase | None = None
    phrases: list[tuple[str, _NounPhrase, str]] = field(default_factory=list)  # (preposition, noun phrase, text)
    destination: Destination | None = None
    recipient: bool = False  # "bring me ..."
    text: str = ""


@dataclass
class _Task:
    """The clauses' meaning, merged."""

    target: _NounPhrase | None = None
    target_text: str = ""
    relations: list[Relation] = field(default_factory=list)
    pick: bool = False
    approach: bool = False
    deliver_object: bool = False  # the object itself is to be brought (not just the robot coming back)
    bring_verb: str | None = None  # "bring", "fetch": with no destination said, to the user
    search_room: Destination | None = None  # "go to the kitchen and get the cup": where to look
    place: PlaceTarget | None = None
    destination: Destination | None = None
    notes: list[str] = field(default_factory=list)


class RuleBasedParser:
    """The built-in :class:`InstructionParser`: deterministic, well under a millisecond a sentence."""

    def __init__(self, config: ParserConfig | None = None):
        self.config = config or ParserConfig()
        if self.config.default_place_class not in OBJECT_CLASSES:
            raise ValueError(
                f"ParserConfig.default_place_class must be an object class ({', '.join(OBJECT_CLASSES)}), "
                f"got {self.config.default_place_class!r}"
            )

    def parse(self, text: str, room_names: Iterable[str] = ()) -> TaskGraph:
        """Instruction -> TaskGraph; ``room_names`` adds a world's own room names ("office_a") to the vocabulary."""
        if not isinstance(text, str):
            raise TaskParseError(f"the instruction must be text, got {type(text).__name__}")
        if len(text) > self.config.max_instruction_chars:
            raise TaskParseError(
                f"the instruction is {len(text)} characters long, more than {self.config.max_instruction_chars}; "
                "give one short command",
                text,
            )
        rooms = dict(ROOM_NAMES)
        for name in room_names:
            rooms.setdefault(normalize_text(name), name)
        reader = _Reader(text, rooms)
        clauses = [reader.clause(words) for words in reader.clauses()]
        if not clauses:
            raise TaskParseError(
                f"did not understand {text.strip()!r}: it asks for nothing to be done "
                "(say what to pick up, bring or find)",
                text,
            )
        task = _Task()
        for clause in clauses:
            self._merge(task, clause, text)
        return self._graph(task, text)

    # ----- merging clauses into one task ------------------------------------------------------------------------
    def _merge(self, task: _Task, clause: _Clause, text: str) -> None:
        verb = clause.verb
        carries = verb in (PICK, PLACE, BRING) or (verb == RETURN and clause.obj is not None)
        if clause.obj is not None:
            self._set_target(task, clause.obj, clause, text)
        task.pick = task.pick or carries
        if verb == GOTO and clause.obj is not None:
            task.approach = True
        if verb == BRING:
            task.deliver_object = True
            task.bring_verb = task.bring_verb or clause.verb_text
        place_phrase = self._place_phrase(clause, text)
        for phrase in clause.phrases:
            if phrase is not place_phrase:
                new = self._relations(*phrase, clause, text)
                task.relations.extend(r for r in new if r not in task.relations)
        if place_phrase is not None:
            self._set_place(task, place_phrase[1], place_phrase[2], text)
        destination = clause.destination
        if destination is None and clause.recipient and verb != FIND:
            destination = Destination("user", text="me")
        if destination is None:
            return
        if verb == GOTO and destination.kind == "room" and task.target is None:
            # going somewhere before the object is named is where to look for it
            task.search_room = destination
            return
        if task.destination is not None and task.destination != destination:
            raise TaskParseError(
                f"did not understand {clause.text!r}: the robot was already told to end at "
                f"{_describe(task.destination)} and cannot also end at {_describe(destination)}",
                text,
            )
        task.destination = destination
        task.deliver_object = task.deliver_object or carries

    def _set_target(self, task: _Task, np: _NounPhrase, clause: _Clause, text: str) -> None:
        if np.kind == "pronoun":
            if task.target is None:
                raise TaskParseError(
                    f"did not understand {np.text!r} in {clause.text!r}: it refers to no object named before it "
                    "(name the object to pick up)",
                    text,
                )
            return
        if np.kind != "object":
            raise TaskParseError(
                f"did not understand {np.text!r} in {clause.text!r}: the robot can {clause.verb_text} only a small "
                f"object ({', '.join(OBJECT_CLASSES)}), and {np.text!r} is {_kind_words(np)}",
                text,
            )
        if task.target is None:
            task.target, task.target_text = np, np.text
            if task.search_room is not None:
                task.relations.append(Relation("in_room", task.search_room.name, "room", text=task.search_room.text))
                task.notes.append(f"'{task.search_room.text}' before the object is where to look for it")
        elif task.target.value != np.value:
            raise TaskParseError(
                f"did not understand {np.text!r} in {clause.text!r}: the instruction already asks for "
                f"{task.target_text!r}; one instruction moves one object",
                text,
            )
        elif np.color is not None:
            if task.target.color not in (None, np.color):
                raise TaskParseError(
                    f"did not understand {np.text!r}: the same {np.value} cannot be {task.target.color} and {np.color}",
                    text,
                )
            task.target = _NounPhrase("object", np.value, np.color, task.target.room, task.target.text)
        if np.room is not None:
            relation = Relation("in_room", np.room, "room", text=np.text)
            if relation not in task.relations:
                task.relations.append(relation)

    def _place_phrase(self, clause: _Clause, text: str):
        """After a place verb, the last "in/into/on/onto <container>" phrase is where the object goes."""
        if clause.verb != PLACE:
            for prep, np, words in clause.phrases:
                if prep in (INTO, ONTO) and np.kind == "object":
                    raise TaskParseError(
                        f"did not understand {words!r} in {clause.text!r}: '{clause.verb_text}' does not place "
                        f"anything; say 'put the {_target_word(clause)} {words}'",
                        text,
                    )
            return None
        candidates = [p for p in clause.phrases if p[0] in (IN, INTO, ON, ONTO) and p[1].kind == "object"]
        last = clause.phrases[-1] if clause.phrases else None
        if candidates and candidates[-1] is last:
            return last
        if last is not None and last[0] in (IN, INTO, ON, ONTO) and last[1].kind in ("furniture", "floor", "room"):
            what = _target_word(clause)
            if last[1].kind == "room":
                hint = f"to carry it there, say 'bring the {what} to the {last[1].text.split()[-1]}'"
            else:
                hint = f"say 'put the {what} in the blue box' (the arm places objects into a container)"
            raise TaskParseError(
                f"did not understand {last[2]!r} in {clause.text!r}: the robot cannot place an object "
                f"{'in a room' if last[1].kind == 'room' else 'on ' + _kind_words(last[1])}; {hint}",
                text,
            )
        return None

    def _relations(self, prep: str, np: _NounPhrase, words: str, clause: _Clause, text: str) -> list[Relation]:
        def refuse(why: str):
            raise TaskParseError(f"did not understand {words!r} in {clause.text!r}: {why}", text)

        if np.kind == "pronoun" or np.kind == "user":
            refuse(f"'{np.text}' is not a place the object can be found at")
        if prep in (INTO, ONTO):
            refuse(f"'{clause.verb_text}' does not place anything")
        relations = []
        if np.kind == "furniture":
            relations.append(Relation("near" if prep == NEAR else "on", np.value, "furniture", text=words))
        elif np.kind == "floor":
            if prep == NEAR:
                refuse("everything is near the floor; say 'on the floor'")
            relations.append(Relation("on", "floor", "floor", text=words))
        elif np.kind == "room":
            if prep in (NEAR, ON):
                refuse(f"a room is something to be in; say 'in the {np.text.split()[-1]}'")
            relations.append(Relation("in_room", np.value, "room", text=words))
        else:  # an object: "the apple in the bowl", "the can next to the red cup"
            if clause.obj is not None and clause.obj.kind == "object" and clause.obj.value == np.value:
                refuse(f"the {np.value} cannot be found by another {np.value}")
            relations.append(Relation("near", np.value, "object", np.color, text=words))
        if np.room is not None:
            relations.append(Relation("in_room", np.room, "room", text=words))
        return relations

    def _set_place(self, task: _Task, np: _NounPhrase, words: str, text: str) -> None:
        cfg = self.config
        color = np.color
        if np.value == cfg.default_place_class and color is None:
            color = cfg.default_place_color
            task.notes.append(f"'{np.text}' is taken to be the robot's {cfg.default_place_color} {np.value}")
        place = PlaceTarget(
            np.value,
            color,
            on_robot=(np.value, color) == (cfg.default_place_class, cfg.default_place_color),
            text=words,
        )
        if task.place is not None and (task.place.class_name, task.place.color) != (place.class_name, place.color):
            raise TaskParseError(
                f"did not understand {words!r}: the object is already to go in the {task.place.description}",
                text,
            )
        task.place = place

    # ----- the graph ----------------------------------------------------------------------------------------
    def _graph(self, task: _Task, text: str) -> TaskGraph:
        cfg = self.config
        if task.destination is None and task.bring_verb is not None:
            task.destination = Destination("user", text=task.bring_verb)
            task.notes.append(f"'{task.bring_verb}' names no destination: the object is brought to the user")
        if task.target is None:
            if task.search_room is not None:
                task.destination = task.search_room
            if task.place is not None:
                reason = f"the instruction says where to put something ({task.place.text!r}) but not what to pick up"
            elif task.destination is not None:
                reason = f"the instruction says where to go ({_describe(task.destination)}) but names no object"
            else:
                reason = "the instruction names no object"
            raise TaskParseError(f"did not understand {text.strip()!r}: {reason}", text)
        target = TargetObject(task.target.value, task.target.color, tuple(task.relations), task.target_text)
        if (
            task.place is not None
            and task.place.class_name == target.class_name
            and target.color in (None, task.place.color)
        ):
            raise TaskParseError(
                f"did not understand {task.place.text!r}: the {target.class_name} to pick up could be the "
                f"{task.place.description} itself; name its colour (e.g. 'put the brown {target.class_name} "
                f"{task.place.text}')",
                text,
            )
        notes = list(task.notes)
        nodes: list = [FindNode(target)]
        place = prompt = None
        if task.pick or task.approach:
            nodes.append(ApproachNode(target))
        if task.pick:
            if task.place is None:
                place = PlaceTarget(cfg.default_place_class, cfg.default_place_color, on_robot=True)
                notes.append(f"no place named: the object goes in the robot's {place.description}")
            else:
                place = task.place
            if task.deliver_object and not place.on_robot:
                raise TaskParseError(
                    f"did not understand {text.strip()!r}: the {target.class_name} is to stay in the "
                    f"{place.description}, so it cannot also be brought back; the robot carries objects only "
                    f"in its own {cfg.default_place_color} {cfg.default_place_class}",
                    text,
                )
            prompt = f"Pick up the {target.detector_query} and place it in the {place.description}"
            nodes.append(ManipulateNode(target, place, prompt))
        if task.destination is not None:
            nodes.append(NavigateNode(task.destination))
        return TaskGraph(
            instruction=text,
            target=target,
            nodes=tuple(nodes),
            place=place,
            final_location=task.destination,
            vla_prompt=prompt,
            notes=tuple(notes),
        )


class _Reader:
    """Tokens, clauses and the grammar of one clause."""

    def __init__(self, text: str, rooms: dict[str, str]):
        self.text = text
        self.rooms = rooms
        self.tokens = self._tokens(text)

    # ----- steps 1 and 2 ------------------------------------------------------------------------------------
    def _tokens(self, text: str) -> list[str]:
        tokens = _TOKEN.findall(text.lower().replace("'", "").replace("\u2019", ""))
        kept: list[str] = []
        i = 0
        while i < len(tokens):
            filler = next((f for f in _FILLERS if tuple(tokens[i : i + len(f)]) == f), None)
            if filler is not None:
                i += len(filler)
                continue
            if tokens[i] in _NEGATIONS:
                raise TaskParseError(
                    f"did not understand {tokens[i]!r} in {text.strip()!r}: negations are not understood; "
                    "say only what to do",
                    text,
                )
            kept.append(tokens[i])
            i += 1
        return kept

    def clauses(self) -> list[list[str]]:
        out: list[list[str]] = [[]]
        i = 0
        while i < len(self.tokens):
            token = self.tokens[i]
            phrase = next((p for p in _SPLIT_PHRASES if tuple(self.tokens[i : i + len(p)]) == p), None)
            if phrase is not None:
                out.append([])
                i += len(phrase)
                continue
            if token in _SPLIT_WORDS or not token[0].isalnum():
                out.append([])
            else:
                out[-1].append(token)
            i += 1
        return [c for c in out if c]

    # ----- step 3: one clause ---------------------------------------------------------------------------------
    def clause(self, words: list[str]) -> _Clause:
        text = " ".join(words)
        verb_words, verb = _longest(words, 0, _VERBS)
        if verb is None:
            try:
                np = self.noun_phrase(words, 0)[0]
            except TaskParseError:
                np = None
            actions = "pick up, put, bring, find, go to, come back, ..."
            if np is not None and np.kind == "object":
                why = f"it names {np.text!r} but no action for it ({actions}); one instruction moves one object"
            else:
                why = f"it has no action ({actions})"
            raise TaskParseError(f"did not understand {text!r}: {why}", self.text)
        clause = _Clause(verb, " ".join(verb_words), text=text)
        i = len(verb_words)
        if i < len(words) and words[i] in _USER_WORDS and verb in (PICK, BRING, FIND):
            clause.recipient = True
            i += 1
        if verb == GOTO:
            i = self._goto_destination(words, i, clause)
        else:
            clause.obj, i = self.noun_phrase(words, i)
        while i < len(words):
            i = self._complement(words, i, clause)
        if verb in (PICK, PLACE, BRING, FIND) and clause.obj is None:
            raise TaskParseError(
                f"did not understand {text!r}: '{clause.verb_text}' needs an object "
                f"(e.g. '{clause.verb_text} the bottle')",
                self.text,
            )
        if verb == RETURN and clause.destination is None:
            clause.destination = Destination("user", text=clause.verb_text)
        return clause

    def _goto_destination(self, words: list[str], i: int, clause: _Clause) -> int:
        if i < len(words) and words[i] in _USER_WORDS:
            clause.destination = Destination("user", text=words[i])
            return i + 1
        np, end = self.noun_phrase(words, i)
        if np is None:
            raise TaskParseError(
                f"did not understand {clause.text!r}: '{clause.verb_text}' needs a place or an object "
                "(e.g. 'go to the kitchen', 'go to the bottle')",
                self.text,
            )
        if np.kind == "room":
            clause.destination = Destination("room", np.value, text=np.text)
        elif np.kind in ("object", "pronoun"):
            clause.obj = np
        else:
            raise TaskParseError(
                f"did not understand {np.text!r} in {clause.text!r}: the robot can go to a room, to you, or to an "
                f"object; {np.text!r} is {_kind_words(np)}",
                self.text,
            )
        return end

    def _complement(self, words: list[str], i: int, clause: _Clause) -> int:
        """One particle, destination or prepositional phrase after the object; returns the next index."""
        word = words[i]
        nxt = words[i + 1] if i + 1 < len(words) else None
        if word in ("up", "down", "away") or (word == "over" and nxt != "here"):
            return i + 1
        if word in ("here", "over", "back"):
            j = i + 1 if word != "over" else i + 2
            if word == "back" and j < len(words) and words[j] in ("to", "here"):
                if words[j] == "here":
                    j += 1
                else:
                    return self._to_destination(words, j, clause, prefix="back ")
            self._set_destination(clause, Destination("user", text=" ".join(words[i:j])))
            return j
        if word == "to":
            return self._to_destination(words, i, clause)
        if word == "for" and nxt in _USER_WORDS:
            self._set_destination(clause, Destination("user", text=f"for {nxt}"))
            return i + 2
        prep_words, prep = _longest(words, i, _PREPOSITIONS)
        if prep is None:
            raise TaskParseError(
                f"did not understand {word!r} in {clause.text!r}"
                + (f"; known objects: {', '.join(OBJECT_CLASSES)}" if i == len(words) - 1 else ""),
                self.text,
            )
        j = i + len(prep_words)
        np, end = self.noun_phrase(words, j)
        if np is None:
            raise TaskParseError(
                f"did not understand {' '.join(prep_words)!r} in {clause.text!r}: nothing follows it",
                self.text,
            )
        if prep == INTO and np.kind == "room" and clause.verb in (BRING, PICK, RETURN):  # "bring it into the kitchen"
            self._set_destination(clause, Destination("room", np.value, text=" ".join(words[i:end])))
            return end
        clause.phrases.append((prep, np, " ".join(words[i:end])))
        return end

    def _to_destination(self, words: list[str], i: int, clause: _Clause, prefix: str = "") -> int:
        """``words[i] == "to"``: "to me", "to the kitchen"."""
        if i + 1 < len(words) and words[i + 1] in _USER_WORDS:
            self._set_destination(clause, Destination("user", text=f"{prefix}to {words[i + 1]}"))
            return i + 2
        np, end = self.noun_phrase(words, i + 1)
        if np is not None and np.kind == "room":
            self._set_destination(clause, Destination("room", np.value, text=prefix + " ".join(words[i:end])))
            return end
        what = " ".join(words[i:end]) if np is not None else "to"
        if np is not None and np.kind == "object" and clause.verb in (PLACE, BRING):
            hint = f"to put it into a container, say 'put the {_target_word(clause)} in the {np.text.split()[-1]}'"
        else:
            hint = "the robot can be sent to you ('to me') or to a room ('to the kitchen')"
        raise TaskParseError(f"did not understand {what!r} in {clause.text!r}: {hint}", self.text)

    def _set_destination(self, clause: _Clause, destination: Destination) -> None:
        if clause.destination is not None and clause.destination != destination:
            raise TaskParseError(
                f"did not understand {clause.text!r}: it names two destinations "
                f"({_describe(clause.destination)}, {_describe(destination)})",
                self.text,
            )
        clause.destination = destination

    # ----- step 4: noun phrases -----------------------------------------------------------------------------------
    def noun_phrase(self, words: list[str], i: int) -> tuple[_NounPhrase | None, int]:
        """The noun phrase starting at ``words[i]`` (None if there is none) and the index after it."""
        end = i
        while end < len(words) and (words[end] not in _BOUNDARY_STARTS or _is_of_phrase(words, end)):
            end += 1
        raw = words[i:end]
        if not raw:
            return None, i
        text = " ".join(raw)
        body = raw[1:] if raw[0] in _DETERMINERS and len(raw) > 1 else raw
        if len(body) == 1 and body[0] in _PRONOUNS:
            return _NounPhrase("pronoun", text=text), end
        if body[0] in _QUANTITIES:
            raise TaskParseError(
                f"did not understand {text!r}: one instruction moves one object (say 'the {body[-1]}')",
                self.text,
            )
        return self._head(body, text), end

    def _head(self, body: list[str], text: str) -> _NounPhrase:
        # "chest of drawers" is one name; otherwise "bottle of water" is a bottle
        nouns = [singular(w) for w in body]
        if "of" in nouns and furniture_type(" ".join(nouns)) is None:
            body, nouns = body[: nouns.index("of")], nouns[: nouns.index("of")]
        for start in range(len(nouns)):
            kind, value = self._category(" ".join(nouns[start:]), " ".join(body[start:]))
            if kind is not None:
                color, room = self._modifiers(nouns[:start], text)
                return _NounPhrase(kind, value, color, room, text)
        unknown = nouns[-1] if nouns else text
        raise TaskParseError(
            f"did not understand {unknown!r} in {text!r}: not an object, furniture or room the robot knows "
            f"(objects: {', '.join(OBJECT_CLASSES)})",
            self.text,
        )

    def _category(self, phrase: str, raw: str) -> tuple[str | None, str]:
        """(kind, value) of a singular noun phrase (``raw``: the same words as said), or (None, "")."""
        for room in (raw, phrase):
            if room in self.rooms:
                return "room", self.rooms[room]
        cls = object_class(phrase)
        if cls is not None:
            return "object", cls
        furniture = furniture_type(phrase)
        if furniture is not None:
            return "furniture", furniture
        if phrase in FLOOR_WORDS:
            return "floor", "floor"
        return None, ""

    def _modifiers(self, words: list[str], text: str) -> tuple[str | None, str | None]:
        color = room = None
        k = 0
        while k < len(words):
            span = next(
                (n for n in range(len(words) - k, 0, -1) if " ".join(words[k : k + n]) in self.rooms),
                0,
            )
            if span:
                room = self.rooms[" ".join(words[k : k + span])]
                k += span
                continue
            word = words[k]
            c = color_name(word)
            if c is not None:
                if color not in (None, c):
                    raise TaskParseError(f"did not understand {text!r}: two colours ({color}, {c})", self.text)
                color = c
            elif word not in _IGNORED_MODIFIERS:
                raise TaskParseError(
                    f"did not understand {word!r} in {text!r}: only colours "
                    "(red, blue, ...) and room names (kitchen, ...) are understood before a name",
                    self.text,
                )
            k += 1
        return color, room


def _longest(words: list[str], i: int, table: dict[tuple[str, ...], str]) -> tuple[tuple[str, ...], str | None]:
    for n in (4, 3, 2, 1):
        key = tuple(words[i : i + n])
        if len(key) == n and key in table:
            return key, table[key]
    return (), None


def _is_of_phrase(words: list[str], k: int) -> bool:
    """``words[k] == "of"`` inside a noun phrase ("bottle of water"), not the start of "out of" / "off of"."""
    return words[k] == "of" and k > 0 and words[k - 1] not in ("out", "off", "inside", "top")


def _kind_words(np: _NounPhrase) -> str:
    return {
        "furniture": f"furniture ({np.value})",
        "room": f"a room ({np.value})",
        "floor": "the floor",
        "pronoun": "a word that refers back",
        "user": "you",
    }.get(np.kind, np.kind)


def _target_word(clause: _Clause) -> str:
    return clause.obj.value if clause.obj is not None and clause.obj.kind == "object" else "bottle"


def _describe(destination: Destination) -> str:
    return "the user" if destination.kind == "user" else f"the room '{destination.name}'"


_DEFAULT_PARSER = RuleBasedParser()


def parse_instruction(text: str, room_names: Iterable[str] = (), config: ParserConfig | None = None) -> TaskGraph:
    """Instruction -> TaskGraph with the built-in parser; raises :class:`TaskParseError` when it is not a task.

    ``room_names``: a world's own room names ("office_a", "corridor_north"), understood in addition to the
    usual ones (kitchen, living room, bedroom, ...).
    """
    parser = _DEFAULT_PARSER if config is None else RuleBasedParser(config)
    return parser.parse(text, room_names)
