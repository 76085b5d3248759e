"""The parser corpus: every phrasing gives its expected graph or refusal, and every limitation is refused."""

from pathlib import Path

import pytest

from anywherevla.task.corpus import CorpusEntry, check_entry, load_corpus, read_world_names, summarize

CORPUS = load_corpus(Path(__file__).with_name("parser_corpus.yaml"))
WORLDS = {name: read_world_names(name) for name in ("apartment", "lab")}


def test_the_corpus_is_large_and_covers_every_kind():
    counts = summarize([check_entry(e, WORLDS) for e in CORPUS])
    assert counts["phrasings"] >= 150
    assert counts["graph"]["count"] >= 150 and counts["refusal"]["count"] >= 20 and counts["limitation"]["count"] >= 10
    # no phrasing twice for the same world and vocabulary
    assert len({(e.say, e.world, e.open_vocabulary) for e in CORPUS}) == len(CORPUS)


@pytest.mark.parametrize("entry", CORPUS, ids=[e.say[:60] for e in CORPUS])
def test_phrasing(entry: CorpusEntry):
    result = check_entry(entry, WORLDS)
    if entry.kind == "limitation":
        assert not result.parsed, f"a limitation ({entry.limitation}) was misread as {result.detail}"
    elif entry.kind == "refusal":
        assert result.exact, f"expected a refusal with {entry.refuse!r}, got {result.detail}"
    else:
        assert result.exact, f"expected {entry.expected}, got {result.detail}"


def test_a_wrong_expectation_is_caught():
    entry = CorpusEntry.from_dict({"say": "bring me the cup", "nodes": "pick", "class": "cup"})
    result = check_entry(entry)
    assert result.understood and not result.exact
    refusal = CorpusEntry.from_dict({"say": "bring me the cup", "refuse": "anything"})
    assert not check_entry(refusal).understood


def test_world_names_are_read_from_the_world_files():
    lab = WORLDS["lab"]
    assert "office_b" in lab.rooms and "meeting_table" in lab.furniture
    assert lab.object_classes[:2] == ("bottle", "cup")
