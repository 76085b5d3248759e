"""The parser's word tables: verbs, prepositions, filler and split words, and the words of a noun phrase.

A table entry is a tuple of normalised tokens (lower case, apostrophes dropped: "don't" is ``dont``); the
reader matches the longest entry first. The words that name things (object classes, furniture, rooms,
colours) are the project's vocabulary (:mod:`anywherevla.vocabulary`), not these tables.
"""

from __future__ import annotations

import re

# The six actions a clause can ask for
PICK, PLACE, BRING, RETURN, FIND, GOTO = "pick", "place", "bring", "return", "find", "go"

VERBS: dict[tuple[str, ...], str] = {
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
PREPOSITIONS: dict[tuple[str, ...], str] = {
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
FILLERS: tuple[tuple[str, ...], ...] = tuple(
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
SPLIT_WORDS = frozenset({"and", "then", "also", "finally", "afterwards", "afterward"})
SPLIT_PHRASES = (("after", "that"), ("when", "done"), ("once", "done"))
NEGATIONS = frozenset({"not", "dont", "never", "no", "without", "nothing", "doesnt"})
PRONOUNS = frozenset({"it", "them", "this", "that", "one", "these", "those"})
DETERMINERS = frozenset({"the", "a", "an", "my", "your", "our", "some", "this", "that", "these", "those"})
QUANTITIES = frozenset({"two", "three", "four", "five", "both", "all", "every", "each", "several", "many"})
USER_WORDS = frozenset({"me", "us"})
# Size, material and state words: accepted before a noun and ignored (the map knows only class and colour)
IGNORED_MODIFIERS = frozenset(
    """big small large little tiny huge empty full plastic metal metallic wooden wood glass paper cardboard open
    closed new old clean dirty tall short round square heavy light dark bright other same single""".split()
)
# Words that end a noun phrase
PARTICLES = frozenset({"up", "down", "away", "over", "back", "here", "there", "to", "for", "of"})
BOUNDARY_STARTS = frozenset(w for p in PREPOSITIONS for w in p[:1]) | PARTICLES | USER_WORDS

TOKEN = re.compile(r"[a-z0-9]+|[.!?;,:]")
