"""Steps 1-4 of the parser: an instruction's tokens, its clauses and each clause's grammar.

1. normalise: lower case, apostrophes dropped, words and punctuation as tokens; a possessive ("Anna's cup") read
   as an article; politeness, the ways of asking and filler words ("please", "could you", "would you mind",
   "hey robot") removed; a wish ("I'd like", "can I have") read as "bring me"; negations refused;
2. split into clauses at punctuation and at "and", "then", "also", "finally", "after that";
3. read each clause as ``[go] VERB [me] [particle] [OBJECT] [particle] [PREPOSITIONAL PHRASE]* [DESTINATION]``,
   with the verb one of pick (pick up, grab, take, get, ...), place (put, drop, place, ...), bring (bring,
   fetch, give, ...), return (come back, return, ...), find (find, look for, where is, have you seen, ...) or
   go (go to, approach, ...), in its -ing form too ("would you mind bringing"); "go"/"come" before a verb
   ("go find", "come get") only says the robot moves. A clause without a verb may be a statement of where the
   object is: ``SUBJECT BE [PREPOSITIONAL PHRASE]*`` ("it should be on the desk") or ``PERSON LEFT OBJECT
   [PREPOSITIONAL PHRASE]*`` ("I left my book in the kitchen");
4. an object is a noun phrase: determiner, colour, ignorable size/material words, a room word ("kitchen
   table"), and a head noun naming an object class, a furniture type, a room or the floor (vocabulary in
   :mod:`anywherevla.vocabulary`); with an open vocabulary, a noun phrase naming none of them is an object
   class of its own ("stapler"). Any words before a furniture name are taken ("the meeting table"), and matched
   to the world's furniture names when they are known. A description between a noun and its preposition
   ("sitting", "that is", "which I left") is dropped. "it"/"them" are pronouns, resolved when the clauses are
   merged.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from anywherevla.task.graph import Destination
from anywherevla.task.lexicon import (
    BE_WORDS,
    BOUNDARY_STARTS,
    BRING,
    CONTRACTED_S,
    CONTRACTIONS,
    DESCRIPTIONS,
    DETERMINERS,
    FILLERS,
    FIND,
    GERUNDS,
    GOTO,
    IGNORED_MODIFIERS,
    IN,
    INTO,
    KNOWN_VERBS,
    LEFT_WORDS,
    LOCATED,
    MOTION_PREFIXES,
    NEGATIONS,
    ON,
    PERSONS,
    PICK,
    PLACE,
    PREPOSITIONS,
    PRONOUNS,
    QUANTITIES,
    QUESTION_AUXILIARIES,
    QUESTION_ENDINGS,
    RETURN,
    SPELLINGS,
    SPLIT_PHRASES,
    SPLIT_WORDS,
    STATEMENT_SUBJECTS,
    TOKEN,
    USER_WORDS,
    VAGUE_NOUNS,
    VERBS,
    WISH_VERB,
    WISHES,
)
from anywherevla.task.parse_errors import TaskParseError, describe_destination, kind_words, target_word
from anywherevla.vocabulary import CLASS_SYNONYMS, FLOOR_WORDS, color_name, furniture_type, object_class, singular

_POSSESSIVE = re.compile(r"([a-z0-9]+)['\u2019]s\b")
_DASH = re.compile(r"\s[-\u2013\u2014]+\s")


@dataclass(frozen=True)
class NounPhrase:
    kind: str  # "object" | "furniture" | "room" | "floor" | "pronoun" | "user"
    value: str = ""  # object class, furniture type, room name
    color: str | None = None
    room: str | None = None  # a room word before the head: "kitchen table"
    text: str = ""
    names: tuple[str, ...] = ()  # furniture: the world's furniture these words name ("meeting_table")
    unchecked: str = ""  # furniture: words before the name that no world furniture name holds ("small")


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
    classes a noun phrase's head may name; open_vocabulary: a noun phrase that names nothing known is an object
    class of its own; furniture: normalised furniture words -> the world's furniture names they name.
    """

    def __init__(
        self,
        text: str,
        rooms: Mapping[str, str],
        object_classes: Sequence[str],
        open_vocabulary: bool = False,
        furniture: Mapping[str, tuple[str, ...]] | None = None,
    ):
        self.text = text
        self.rooms = rooms
        self.object_classes = object_classes
        self.open_vocabulary = open_vocabulary
        self.furniture = furniture or {}
        self.tokens = self._tokens(text)

    # ----- steps 1 and 2 ------------------------------------------------------------------------------------
    def _tokens(self, text: str) -> list[str]:
        lowered = _POSSESSIVE.sub(lambda m: m.group(1) + "s" if m.group(1) in CONTRACTED_S else "the", text.lower())
        lowered = _DASH.sub(", ", lowered)  # "the bottle on the table - grab it"
        said = TOKEN.findall(lowered.replace("'", "").replace("\u2019", ""))
        tokens = [word for token in said for word in SPELLINGS.get(token, (token,))]
        # fillers first ("I'd really like" is a wish), keeping a wish that a shorter filler starts ("I want to have")
        unfilled: list[str] = []
        i = 0
        while i < len(tokens):
            filler, wish = FILLERS.match(tokens, i), WISHES.match(tokens, i)
            if filler is not None and (wish is None or len(filler) >= len(wish)):
                i += len(filler)
                continue
            span = len(wish) if wish is not None else 1
            unfilled.extend(tokens[i : i + span])
            i += span
        kept: list[str] = []
        i = 0
        while i < len(unfilled):
            wish = WISHES.match(unfilled, i)
            if wish is not None:
                kept.extend(WISH_VERB)
                i += len(wish)
                continue
            token = unfilled[i]
            if token in NEGATIONS:
                raise TaskParseError(
                    f"did not understand {token!r} in {text.strip()!r}: negations are not understood; "
                    "say only what to do",
                    text,
                )
            at_clause_start = not kept or kept[-1] in SPLIT_WORDS or not kept[-1][0].isalnum()
            kept.extend(CONTRACTIONS[token] if at_clause_start and token in CONTRACTIONS else (token,))
            i += 1
        return kept

    def clauses(self) -> list[list[str]]:
        out: list[list[str]] = [[]]
        i = 0
        while i < len(self.tokens):
            token = self.tokens[i]
            phrase = SPLIT_PHRASES.match(self.tokens, i)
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
        words = _without_descriptions(words)
        text = " ".join(words)
        words, verb_words, verb = _verb(words)
        if verb is None:
            statement = self._statement(words, text) or self._topic(words, text)
            if statement is not None:
                return statement
            raise TaskParseError(f"did not understand {text!r}: {self._why_no_action(words)}", self.text)
        clause = Clause(verb, " ".join(verb_words), text=text)
        if verb == FIND and len(words) > len(verb_words) + 1 and words[-1] in QUESTION_ENDINGS:
            words = words[:-1]  # "do you know where my book is"
        i = len(verb_words)
        if verb_words == ("where",):
            while i < len(words) and words[i] in QUESTION_AUXILIARIES:
                i += 1
        if i < len(words) and words[i] in USER_WORDS and verb in (PICK, BRING, FIND):
            clause.recipient = True
            i += 1
        i = self._particle_before_object(words, i, clause)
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

    def _why_no_action(self, words: list[str]) -> str:
        try:
            np = self.noun_phrase(words, 0)[0]
        except TaskParseError:
            np = None
        actions = f"the actions are: {KNOWN_VERBS}"
        if np is not None and np.kind == "object":
            return f"it names {np.text!r} but no action for it ({actions}); one instruction moves one object"
        first = words[0]
        if first in BOUNDARY_STARTS or first in DETERMINERS or first in USER_WORDS or first in PRONOUNS:
            return f"it has no action ({actions})"
        return f"{first!r} is not an action the robot knows ({actions})"

    def _statement(self, words: list[str], text: str) -> Clause | None:
        """A clause that says where the object is, or None when ``words`` is no such statement."""
        for k in range(1, len(words)):
            be_words, be = _longest(words, k, BE_WORDS)
            left_words, left = _longest(words, k, LEFT_WORDS)
            if be is None and left is None:
                continue
            subject = words[:k]
            if left is not None and len(subject) == 1 and subject[0] in PERSONS:
                clause = Clause(LOCATED, " ".join(words[: k + len(left_words)]), text=text)
                clause.obj, i = self.noun_phrase(words, k + len(left_words))
            elif be is not None and _is_subject(subject):
                clause = Clause(LOCATED, " ".join(words[: k + len(be_words)]), text=text)
                clause.obj = self.noun_phrase(subject, 0)[0]
                i = k + len(be_words)
                if i < len(words) and words[i] in DETERMINERS and clause.obj is not None:
                    # "it's the red one on the table", "that is my cup": what the subject is
                    said, i = self.noun_phrase(words, i)
                    if said is None or said.kind not in ("object", "pronoun"):
                        return None
                    if clause.obj.kind == "pronoun":
                        clause.obj = said
            else:
                return None
            if clause.obj is None or i == len(words):
                return None
            while i < len(words):
                if words[i] in ("up", "down", "over", "there", "here"):
                    i += 1
                    continue
                i = self._complement(words, i, clause)
            if clause.destination is not None:
                raise TaskParseError(
                    f"did not understand {text!r}: it says where the object is, not where it goes", self.text
                )
            return clause
        return None

    def _topic(self, words: list[str], text: str) -> Clause | None:
        """A clause that only names the object, with where it is ("the bottle on the counter, could you bring it
        to me?"); None when ``words`` is not an object's noun phrase and prepositional phrases."""
        try:
            np, i = self.noun_phrase(words, 0)
        except TaskParseError:
            return None
        if np is None or np.kind not in ("object", "pronoun"):
            return None
        clause = Clause(LOCATED, "", obj=np, text=text)
        while i < len(words):
            if _longest(words, i, PREPOSITIONS)[1] is None:
                return None
            i = self._complement(words, i, clause)
        return clause

    def _particle_before_object(self, words: list[str], i: int, clause: Clause) -> int:
        """ "bring back the cup", "hand over the book": a particle between the verb and its object."""
        if i + 1 >= len(words) or words[i] not in ("back", "over", "away", "down", "up"):
            return i
        if words[i + 1] in BOUNDARY_STARTS and words[i + 1] not in USER_WORDS:
            return i
        if words[i] == "back" and clause.verb in (BRING, PICK):
            self._set_destination(clause, Destination("user", text="back"))
        return i + 1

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
        if word == "back" and nxt is not None and nxt not in ("to", "here") and nxt in BOUNDARY_STARTS:
            return i + 1  # "put the cup back in the box"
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
        if word == "for" and clause.verb == FIND:
            return self._searched_for(words, i, clause)
        prep_words, prep = _longest(words, i, PREPOSITIONS)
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

    def _searched_for(self, words: list[str], i: int, clause: Clause) -> int:
        """ "search the kitchen for the cup", "look on the shelf for my book": the object follows "for"."""
        np, end = self.noun_phrase(words, i + 1)
        if np is None:
            raise TaskParseError(f"did not understand 'for' in {clause.text!r}: nothing follows it", self.text)
        place = clause.obj
        if place is not None and place.kind not in ("room", "furniture", "floor"):
            raise TaskParseError(
                f"did not understand {' '.join(words[i:end])!r} in {clause.text!r}: the instruction already asks "
                f"for {place.text!r}",
                self.text,
            )
        if place is not None:
            clause.phrases.append((IN if place.kind == "room" else ON, place, place.text))
        clause.obj = np
        return end

    def _to_destination(self, words: list[str], i: int, clause: Clause, prefix: str = "") -> int:
        """``words[i] == "to"``: "to me", "to the kitchen"; "to me in the living room" is that room."""
        if i + 1 < len(words) and words[i + 1] in USER_WORDS:
            end = i + 2
            if _longest(words, end, PREPOSITIONS)[1] == IN:
                np, after = self.noun_phrase(words, end + 1)
                if np is not None and np.kind == "room":
                    text = prefix + " ".join(words[i:after])
                    self._set_destination(clause, Destination("room", np.value, text=text))
                    return after
            self._set_destination(clause, Destination("user", text=f"{prefix}to {words[i + 1]}"))
            return end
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
        if clause.destination is not None and not clause.destination.same_place(destination):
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
        body = raw
        while len(body) > 1 and body[0] in DETERMINERS:
            body = body[1:]
        if len(body) == 1 and body[0] in PRONOUNS:
            return NounPhrase("pronoun", text=text), end
        if body[-1] == "one" and len(body) > 1:  # "the red one": the object named before, in red
            color, _ = self._modifiers(body[:-1], text)
            return NounPhrase("pronoun", color=color, text=text), end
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
            if kind == "furniture":
                return self._furniture(nouns, start, value, text)
            if kind == "object" and self.open_vocabulary and not self._known_modifiers(nouns[:start]):
                return self._open_object(nouns, text)  # "the reading glasses": a class of its own
            if kind is not None:
                color, room = self._modifiers(nouns[:start], text)
                return NounPhrase(kind, value, color, room, text)
        if self.open_vocabulary:
            return self._open_object(nouns, text)
        unknown = nouns[-1] if nouns else text
        raise TaskParseError(
            f"did not understand {unknown!r} in {text!r}: not an object, furniture or room the robot knows "
            f"(objects: {', '.join(self.object_classes)})",
            self.text,
        )

    def _furniture(self, nouns: list[str], start: int, furniture: str, text: str) -> NounPhrase:
        """A furniture noun phrase: any words before the name are taken; the world's furniture names they name
        are kept ("meeting table" -> meeting_table), and the words no name holds are noted as unchecked."""
        color = room = None
        described: list[str] = []
        for word in nouns[:start]:
            if color_name(word) is not None:
                color = color_name(word)
            elif word not in DETERMINERS:
                described.append(word)
        rooms = [self.rooms[w] for w in described if w in self.rooms]
        if rooms:
            room = rooms[-1]
        said = [*described, *nouns[start:]]
        names: tuple[str, ...] = ()
        for first in range(len(said)):
            key = " ".join(said[first:])
            if key in self.furniture and key != furniture:
                names, described = self.furniture[key], described[:first]
                break
        unchecked = " ".join(w for w in described if w not in self.rooms and w not in IGNORED_MODIFIERS)
        return NounPhrase("furniture", furniture, color, room, text, names, unchecked)

    def _open_object(self, nouns: list[str], text: str) -> NounPhrase:
        """With an open vocabulary: the noun phrase's words, after its colour, size and room words, name the
        object class ("the small red stapler" -> stapler, red)."""
        k = 0
        while k < len(nouns) - 1 and (
            color_name(nouns[k]) is not None or nouns[k] in IGNORED_MODIFIERS or nouns[k] in self.rooms
        ):
            k += 1
        color, room = self._modifiers(nouns[:k], text)
        name = " ".join(nouns[k:])
        vague = [w for w in nouns[k:] if w in VAGUE_NOUNS or w in PRONOUNS or w in DETERMINERS]
        if vague or color_name(name) is not None:
            raise TaskParseError(
                f"did not understand {text!r}: {name!r} does not name an object; say what it is "
                "(e.g. 'the stapler', 'the red mug')",
                self.text,
            )
        return NounPhrase("object", name, color, room, text)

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

    def _known_modifiers(self, words: list[str]) -> bool:
        """Whether every word is one :meth:`_modifiers` reads (a colour, a room, a size, a compound noun)."""
        try:
            self._modifiers(words, "")
        except TaskParseError:
            return False
        return True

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
            elif word not in IGNORED_MODIFIERS and not _names_a_thing(word):
                raise TaskParseError(
                    f"did not understand {word!r} in {text!r}: only colours "
                    "(red, blue, ...) and room names (kitchen, ...) are understood before a name",
                    self.text,
                )
            k += 1
        return color, room


def _verb(words: list[str]) -> tuple[list[str], tuple[str, ...], str | None]:
    """(the clause's words from its verb on, the verb's words, the action) or (words, (), None) without a verb.

    The verb may be said in its -ing form ("would you mind bringing"); "go"/"come" before another verb ("go
    find", "come get") is dropped, while "go back", "go to", "come here" are verbs of their own."""
    verb_words, verb = _longest([GERUNDS.get(w, w) for w in words[:5]], 0, VERBS)
    if words[0] in MOTION_PREFIXES and len(words) > 1 and len(verb_words) <= 1:
        rest = words[1:]
        rest_words, rest_verb = _longest([GERUNDS.get(w, w) for w in rest[:5]], 0, VERBS)
        if rest_verb is not None:
            return rest, rest_words, rest_verb
    return words, verb_words, verb


def _without_descriptions(words: list[str]) -> list[str]:
    """The clause without the descriptions between a noun and its preposition ("the cup sitting on the table")."""
    out = list(words)
    k = 1
    while k < len(out):
        match = DESCRIPTIONS.match(out, k)
        if match is not None and _longest(out, k + len(match), PREPOSITIONS)[1] is not None:
            del out[k : k + len(match)]
            k = 1  # "which is lying on": "lying" first, then "which is"
            continue
        k += 1
    return out


def _names_a_thing(word: str) -> bool:
    """Whether a word before a noun is itself a noun of the vocabulary, making a compound ("the fruit bowl",
    "the soda can", "the book box"): still the head's class."""
    return object_class(word) is not None or word in CLASS_SYNONYMS or furniture_type(word) is not None


def _is_subject(words: list[str]) -> bool:
    """Whether ``words`` can be what a statement says is somewhere: "it", "they", "my book", "the cup"."""
    return (len(words) == 1 and words[0] in STATEMENT_SUBJECTS) or words[0] in DETERMINERS


def _longest(words: list[str], i: int, table: Mapping[tuple[str, ...], str]) -> tuple[tuple[str, ...], str | None]:
    for n in (5, 4, 3, 2, 1):
        key = tuple(words[i : i + n])
        if len(key) == n and key in table:
            return key, table[key]
    return (), None


def is_of_phrase(words: list[str], k: int) -> bool:
    """``words[k] == "of"`` inside a noun phrase ("bottle of water"), not the start of "out of" / "off of"."""
    return words[k] == "of" and k > 0 and words[k - 1] not in ("out", "off", "inside", "top")
