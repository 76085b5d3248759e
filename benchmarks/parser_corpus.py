"""Share of the parser corpus's phrasings understood, and exactly right, by the rule-based parser.

    python benchmarks/parser_corpus.py [--corpus tests/task/parser_corpus.yaml] [--out outputs/parser_corpus.json]
        [--show]

A phrasing that asks for a task (an expected graph, or a listed limitation) is understood when the parser gives
a graph, and exactly right when the graph's steps, target class and colour, relations, place and final
location are those expected; a phrasing to refuse is understood when the refusal names what it must.
``--show`` lists every phrasing not exactly right with what the parser made of it.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from anywherevla.task.corpus import check_entry, load_corpus, read_world_names, summarize

DEFAULT_CORPUS = Path(__file__).resolve().parents[1] / "tests" / "task" / "parser_corpus.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--corpus", default=str(DEFAULT_CORPUS))
    parser.add_argument("--out", default="outputs/parser_corpus.json")
    parser.add_argument("--show", action="store_true", help="list the phrasings not exactly right")
    args = parser.parse_args()
    entries = load_corpus(args.corpus)
    worlds = {name: read_world_names(name) for name in {e.world for e in entries} - {None}}
    results = [check_entry(e, worlds) for e in entries]
    summary = summarize(results)
    graph, refusal, limitation = summary["graph"], summary["refusal"], summary["limitation"]
    tasks = graph["count"] + limitation["count"]
    print(f"{summary['phrasings']} phrasings: {tasks} ask for a task, {refusal['count']} must be refused")
    print(
        f"tasks understood: {graph['understood'] + limitation['understood']}/{tasks} "
        f"({100 * summary['tasks_understood_share']:.1f}%), exactly right: {graph['exact']}/{tasks} "
        f"({100 * summary['tasks_exact_share']:.1f}%)"
    )
    misread = len(summary["misread_limitations"])
    print(f"  of which {limitation['count']} are listed limitations, {misread} of them misread as a graph")
    print(f"refusals right: {refusal['exact']}/{refusal['count']}")
    if args.show:
        for r in results:
            if not r.exact:
                print(f"- [{r.entry.kind}] {r.entry.say!r}: {r.entry.limitation or r.detail}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(summary, indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
