"""Instruction -> task graph, by a small deterministic grammar (no language model, standard library only).

The paper's template is "Pick up the bottle and place it in the blue box. And bring the bottle to me."; this
parser reads it and its everyday variants in six steps:

1-4. tokens, clauses, each clause's grammar and its noun phrases (:mod:`anywherevla.task.clause_reader`, with
     the word tables of :mod:`anywherevla.task.lexicon`);
5-6. the clauses merged into one task and its graph (:mod:`anywherevla.task.graph_builder`).

Anything not understood raises :class:`TaskParseError` (:mod:`anywherevla.task.parse_errors`) naming the words
and giving an instruction that works. The object classes the parser knows are an argument: the vocabulary's
built-in ones by default, or those an open-vocabulary detector is asked for.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol

from anywherevla.task.clause_reader import ClauseReader
from anywherevla.task.graph import TaskGraph
from anywherevla.task.graph_builder import GraphBuilder
from anywherevla.task.parse_errors import TaskParseError
from anywherevla.vocabulary import ROOM_NAMES, known_object_classes, normalize_text

__all__ = ["InstructionParser", "ParserConfig", "RuleBasedParser", "TaskParseError", "parse_instruction"]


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


class RuleBasedParser:
    """The built-in :class:`InstructionParser`: deterministic, well under a millisecond a sentence.

    object_classes: the object classes an instruction may name (normalised, singular: "water bottle"); None
    gives the vocabulary's built-in classes. The robot's place box (``config.default_place_class``) must be
    one of them.
    """

    def __init__(self, config: ParserConfig | None = None, object_classes: Iterable[str] | None = None):
        self.config = config or ParserConfig()
        self.object_classes = known_object_classes(object_classes)
        if self.config.default_place_class not in self.object_classes:
            raise ValueError(
                f"ParserConfig.default_place_class must be an object class ({', '.join(self.object_classes)}), "
                f"got {self.config.default_place_class!r}"
            )
        self._builder = GraphBuilder(self.config, self.object_classes)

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
        reader = ClauseReader(text, rooms, self.object_classes)
        clauses = [reader.clause(words) for words in reader.clauses()]
        if not clauses:
            raise TaskParseError(
                f"did not understand {text.strip()!r}: it asks for nothing to be done "
                "(say what to pick up, bring or find)",
                text,
            )
        return self._builder.build(clauses, text)


_DEFAULT_PARSER = RuleBasedParser()


def parse_instruction(
    text: str,
    room_names: Iterable[str] = (),
    config: ParserConfig | None = None,
    object_classes: Iterable[str] | None = None,
) -> TaskGraph:
    """Instruction -> TaskGraph with the built-in parser; raises :class:`TaskParseError` when it is not a task.

    ``room_names``: a world's own room names ("office_a", "corridor_north"), understood in addition to the
    usual ones (kitchen, living room, bedroom, ...). ``object_classes``: the object classes the instruction may
    name, e.g. those an open-vocabulary detector is asked for; None: the vocabulary's built-in classes.
    """
    if config is None and object_classes is None:
        parser = _DEFAULT_PARSER
    else:
        parser = RuleBasedParser(config, object_classes)
    return parser.parse(text, room_names)
