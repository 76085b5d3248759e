"""Steps 1-4 of the parser: an instruction's tokens, its clauses and each clause's grammar.

1. normalise: lower case, apostrophes dropped, words and punctuation as tokens; politeness and filler words
   ("please", "could you", "go and") removed; negations refused;
2. split into clauses at punctuation and at "and", "then", "also", "finally", "after that";
3. read each clause as ``VERB [me] [OBJECT] [particle] [PREPOSITIONAL PHRASE]* [DESTINATION]``, with the
   verb one of pick (pick up, grab, take, get, ...), place (put, drop, place, ...), bring (bring, fetch, give,
   ...), return (come back, return, ...), find (find, look for, ...) or go (go to, approach, ...);
4. an object is a noun phrase: determiner, colour, ignorable size/material words, a room word ("kitchen
   table"), and a head noun naming an object class, a furniture type, a room or the floor (vocabulary in
   :mod:`anywherevla.vocabulary`); "it"/"them" are pronouns, resolved when the clauses are merged.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from anywherevla.task.graph import Destination
from anywherevla.task.lexicon import (
    BOUNDARY_STARTS,
    BRING,
    DETERMINERS,
    FILLERS,
    FIND,
    GOTO,
    IGNORED_MODIFIERS,
    INTO,
    NEGATIONS,
    PICK,
    PLACE,
    PREPOSITIONS,
    PRONOUNS,
    QUANTITIES,
    RETURN,
    SPLIT_PHRASES,
    SPLIT_WORDS,
    TOKEN,
    USER_WORDS,
    VERBS,
)
from anywherevla.task.parse_errors import TaskParseError, describe_destination, kind_words, target_word
from anywherevla.vocabulary import FLOOR_WORDS, color_name, furniture_type, object_class, singular


@dataclass(frozen=True)
class NounPhrase:
    kind: str  # "object" | "furniture" | "room" | "floor" | "pronoun" | "user"
    value: str = ""  # object class, furniture type, room name
    color: str | None = None
    room: str | None = None  # a room word before the head: "kitchen table"
    text: str = ""


@dataclass
class Clause:
    verb: str
    verb_text: str
    obj: NounPhrase | None = None
    phrases: list[tuple[str, NounPhrase, str]] = field(default_factory=list)  # (preposition, noun phrase, text)
    destination: Destination | None = None
    recipient: bool = False  # "bring me ..."
    text: str = ""


class ClauseReader:
    """Tokens, clauses and the grammar of one clause, for one instruction.

    rooms: normalised room words -> room names (the usual ones and a world's own); object_classes: the
    classes a noun phrase's head may name.
    """

    def __init__(self, text: str, rooms: dict[str, str], object_classes: Sequence[str]):
        self.text = text
        self.rooms = rooms
        self.object_classes = object_classes
        self.tokens = self._tokens(text)

    # ----- steps 1 and 2 ------------------------------------------------------------------------------------
    def _tokens(self, text: str) -> list[str]:
        tokens = TOKEN.findall(text.lower().replace("'", "").replace("\u2019", ""))
        kept: list[str] = []
        i = 0
        while i < len(tokens):
            filler = next((f for f in FILLERS if tuple(tokens[i : i + len(f)]) == f), None)
            if filler is not None:
                i += len(filler)
                continue
            if tokens[i] in NEGATIONS:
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
            phrase = next((p for p in SPLIT_PHRASES if tuple(self.tokens[i : i + len(p)]) == p), None)
            if phrase is not None:
                out.append([])
                i += len(phrase)
                continue
            if token in SPLIT_WORDS or not token[0].isalnum():
                out.append([])
            else:
                out[-1].append(token)
            i += 1
        return [c for c in out if c]

    # ----- step 3: one clause ---------------------------------------------------------------------------------
    def clause(self, words: list[str]) -> Clause:
        text = " ".join(words)
        verb_words, verb = longest(words, 0, VERBS)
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
        clause = Clause(verb, " ".join(verb_words), text=text)
        i = len(verb_words)
        if i < len(words) and words[i] in USER_WORDS and verb in (PICK, BRING, FIND):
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

    def _goto_destination(self, words: list[str], i: int, clause: Clause) -> int:
        if i < len(words) and words[i] in USER_WORDS:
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
                f"object; {np.text!r} is {kind_words(np)}",
                self.text,
            )
        return end

    def _complement(self, words: list[str], i: int, clause: Clause) -> int:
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
        if word == "for" and nxt in USER_WORDS:
            self._set_destination(clause, Destination("user", text=f"for {nxt}"))
            return i + 2
        prep_words, prep = longest(words, i, PREPOSITIONS)
        if prep is None:
            raise TaskParseError(
                f"did not understand {word!r} in {clause.text!r}"
                + (f"; known objects: {', '.join(self.object_classes)}" if i == len(words) - 1 else ""),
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

    def _to_destination(self, words: list[str], i: int, clause: Clause, prefix: str = "") -> int:
        """``words[i] == "to"``: "to me", "to the kitchen"."""
        if i + 1 < len(words) and words[i + 1] in USER_WORDS:
            self._set_destination(clause, Destination("user", text=f"{prefix}to {words[i + 1]}"))
            return i + 2
        np, end = self.noun_phrase(words, i + 1)
        if np is not None and np.kind == "room":
            self._set_destination(clause, Destination("room", np.value, text=prefix + " ".join(words[i:end])))
            return end
        what = " ".join(words[i:end]) if np is not None else "to"
        if np is not None and np.kind == "object" and clause.verb in (PLACE, BRING):
            hint = f"to put it into a container, say 'put the {target_word(clause)} in the {np.text.split()[-1]}'"
        else:
            hint = "the robot can be sent to you ('to me') or to a room ('to the kitchen')"
        raise TaskParseError(f"did not understand {what!r} in {clause.text!r}: {hint}", self.text)

    def _set_destination(self, clause: Clause, destination: Destination) -> None:
        if clause.destination is not None and clause.destination != destination:
            raise TaskParseError(
                f"did not understand {clause.text!r}: it names two destinations "
                f"({describe_destination(clause.destination)}, {describe_destination(destination)})",
                self.text,
            )
        clause.destination = destination

    # ----- step 4: noun phrases -----------------------------------------------------------------------------------
    def noun_phrase(self, words: list[str], i: int) -> tuple[NounPhrase | None, int]:
        """The noun phrase starting at ``words[i]`` (None if there is none) and the index after it."""
        end = i
        while end < len(words) and (words[end] not in BOUNDARY_STARTS or is_of_phrase(words, end)):
            end += 1
        raw = words[i:end]
        if not raw:
            return None, i
        text = " ".join(raw)
        body = raw[1:] if raw[0] in DETERMINERS and len(raw) > 1 else raw
        if len(body) == 1 and body[0] in PRONOUNS:
            return NounPhrase("pronoun", text=text), end
        if body[0] in QUANTITIES:
            raise TaskParseError(
                f"did not understand {text!r}: one instruction moves one object (say 'the {body[-1]}')",
                self.text,
            )
        return self._head(body, text), end

    def _head(self, body: list[str], text: str) -> NounPhrase:
        # "chest of drawers" is one name; otherwise "bottle of water" is a bottle
        nouns = [singular(w) for w in body]
        if "of" in nouns and furniture_type(" ".join(nouns)) is None:
            body, nouns = body[: nouns.index("of")], nouns[: nouns.index("of")]
        for start in range(len(nouns)):
            kind, value = self._category(" ".join(nouns[start:]), " ".join(body[start:]))
            if kind is not None:
                color, room = self._modifiers(nouns[:start], text)
                return NounPhrase(kind, value, color, room, text)
        unknown = nouns[-1] if nouns else text
        raise TaskParseError(
            f"did not understand {unknown!r} in {text!r}: not an object, furniture or room the robot knows "
            f"(objects: {', '.join(self.object_classes)})",
            self.text,
        )

    def _category(self, phrase: str, raw: str) -> tuple[str | None, str]:
        """(kind, value) of a singular noun phrase (``raw``: the same words as said), or (None, "")."""
        for room in (raw, phrase):
            if room in self.rooms:
                return "room", self.rooms[room]
        cls = object_class(phrase, self.object_classes)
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
            elif word not in IGNORED_MODIFIERS:
                raise TaskParseError(
                    f"did not understand {word!r} in {text!r}: only colours "
                    "(red, blue, ...) and room names (kitchen, ...) are understood before a name",
                    self.text,
                )
            k += 1
        return color, room


def longest(words: list[str], i: int, table: dict[tuple[str, ...], str]) -> tuple[tuple[str, ...], str | None]:
    for n in (4, 3, 2, 1):
        key = tuple(words[i : i + n])
        if len(key) == n and key in table:
            return key, table[key]
    return (), None


def is_of_phrase(words: list[str], k: int) -> bool:
    """``words[k] == "of"`` inside a noun phrase ("bottle of water"), not the start of "out of" / "off of"."""
    return words[k] == "of" and k > 0 and words[k - 1] not in ("out", "off", "inside", "top")
