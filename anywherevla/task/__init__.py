"""Language -> task graph, and grounding the graph's target in the semantic map.

- :func:`parse_instruction` (``parser.py``): an instruction -> :class:`TaskGraph` (``graph.py``), or a
  :class:`TaskParseError` saying what was not understood and giving an instruction that works;
- :class:`Grounder` (``grounding.py``): which mapped object is the one the instruction means, from its class,
  colour and relations (on a furniture type or the floor, in a room, near an object or furniture);
- ``vocabulary.py``: the words for object classes, colours, furniture and rooms, shared with the detectors.
"""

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
    TaskNode,
)
from anywherevla.task.grounding import (
    CandidateCheck,
    Grounder,
    GroundingConfig,
    GroundingResult,
    NamedRoom,
    SupportEstimate,
    SupportPrior,
)
from anywherevla.task.parser import (
    InstructionParser,
    ParserConfig,
    RuleBasedParser,
    TaskParseError,
    parse_instruction,
)

__all__ = [
    "ApproachNode",
    "CandidateCheck",
    "Grounder",
    "GroundingConfig",
    "GroundingResult",
    "NamedRoom",
    "SupportEstimate",
    "SupportPrior",
    "Destination",
    "FindNode",
    "InstructionParser",
    "ManipulateNode",
    "NavigateNode",
    "ParserConfig",
    "PlaceTarget",
    "Relation",
    "RuleBasedParser",
    "TargetObject",
    "TaskGraph",
    "TaskNode",
    "TaskParseError",
    "parse_instruction",
]
