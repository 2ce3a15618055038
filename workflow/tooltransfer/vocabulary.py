"""Names of the UR5 tool dataset (its vocabulary): tools, behaviors, objects, modalities, contexts, projections.

A *context* is a (tool, behavior) pair, written ``"<tool>_<behavior>"`` (neither name holds
an underscore). A *projection* is an ordered (source, target) pair of contexts.
"""

from __future__ import annotations

import re
from itertools import permutations

TOOLS = (
    "metal-scissor",
    "metal-whisk",
    "plastic-knife",
    "plastic-spoon",
    "wooden-chopstick",
    "wooden-fork",
)
#: every behavior recorded (folder names); the paper uses the five interactive ones
BEHAVIORS = (
    "1-look",
    "2-stirring-slow",
    "3-stirring-fast",
    "4-stirring-twist",
    "5-whisk",
    "6-poke",
)
INTERACTIVE_BEHAVIORS = BEHAVIORS[1:]
#: sorted; an object's label is its index here (as in the released pickle)
OBJECTS = (
    "cane-sugar",
    "chia-seed",
    "chickpea",
    "detergent",
    "empty",
    "glass-bead",
    "kidney-bean",
    "metal-nut-bolt",
    "plastic-bead",
    "salt",
    "split-green-pea",
    "styrofoam-bead",
    "water",
    "wheat",
    "wooden-button",
)
MODALITIES = ("audio", "effort", "force")
#: feature dimension of each modality under the paper's recipe
FEATURE_DIMS = {"audio": 100, "effort": 60, "force": 30}
N_TRIALS = 10

#: the paper's two transfer tasks (the tables' columns)
TRANSFER_TASKS = ("cross_tool", "cross_behavior")
#: every task :func:`projections` knows (``all_pairs``: every ordered pair of contexts)
TASKS = (*TRANSFER_TASKS, "all_pairs")
#: joins the source contexts of a multi-source group into its id
GROUP_SEP = "+"
#: the task of multi-source groups (:mod:`tooltransfer.evaluation.multi_source`): groups, not projections
MULTI_SOURCE_TASK = "multi_source"


def group_id(sources) -> str:
    """The id of a group of ``sources`` (one source: its own id)."""
    return GROUP_SEP.join(sources)


def one_of(names) -> str:
    """A regular expression matching exactly one of ``names``."""
    return "(?:" + "|".join(re.escape(n) for n in names) + ")"


#: a context id, ``"<tool>_<behavior>"``, as a regular expression
CONTEXT_PATTERN = f"{one_of(TOOLS)}_{one_of(BEHAVIORS)}"
#: what the config schema's ``$defs`` take from here (enums, the context pattern)
SCHEMA_DEFS = {
    "tool": {"enum": list(TOOLS)},
    "behavior": {"enum": list(BEHAVIORS)},
    "object": {"enum": list(OBJECTS)},
    "modality": {"enum": list(MODALITIES)},
    "context": {"type": "string", "pattern": f"^{CONTEXT_PATTERN}$"},
}


def context_id(tool: str, behavior: str) -> str:
    """The id of a context, ``"<tool>_<behavior>"``."""
    return f"{tool}_{behavior}"


def split_context(context: str) -> tuple[str, str]:
    """Inverse of :func:`context_id`."""
    tool, sep, behavior = context.partition("_")
    if not sep or not tool or not behavior or "_" in behavior:
        raise ValueError(f"not a context id '<tool>_<behavior>': {context!r}")
    return tool, behavior


def behavior_label(behavior: str) -> str:
    """Human name of a behavior folder: ``"2-stirring-slow"`` -> ``"Stirring-Slow"``."""
    name = behavior.split("-", 1)[1] if behavior[:1].isdigit() else behavior
    return "-".join(part.capitalize() for part in name.split("-"))


def tool_label(tool: str) -> str:
    """Human name of a tool: ``"metal-scissor"`` -> ``"Metal-Scissor"``."""
    return "-".join(part.capitalize() for part in tool.split("-"))


def contexts(tools, behaviors) -> list[str]:
    """All context ids of the grid, tool-major."""
    return [context_id(t, b) for t in tools for b in behaviors]


def projections(task: str, tools, behaviors) -> list[tuple[str, str]]:
    """The (source, target) context pairs of one transfer task on the given grid."""
    ctxs = [(t, b) for t in tools for b in behaviors]
    if task == "cross_tool":
        keep = lambda s, t: s[1] == t[1] and s[0] != t[0]  # noqa: E731
    elif task == "cross_behavior":
        keep = lambda s, t: s[0] == t[0] and s[1] != t[1]  # noqa: E731
    elif task == "all_pairs":
        keep = lambda s, t: s != t  # noqa: E731
    else:
        raise ValueError(f"unknown task {task!r}; expected one of {TASKS}")
    return [(context_id(*s), context_id(*t)) for s, t in permutations(ctxs, 2) if keep(s, t)]


def projection_task(source: str, target: str) -> str:
    """``cross_tool``, ``cross_behavior`` or ``other`` (differs in both). ``source`` may be a
    multi-source group's id (contexts joined by ``+``): the task all its projections share, else
    ``other``."""
    if GROUP_SEP in source:
        tasks = {projection_task(s, target) for s in source.split(GROUP_SEP)}
        return tasks.pop() if len(tasks) == 1 else "other"
    (st, sb), (tt, tb) = split_context(source), split_context(target)
    if sb == tb and st != tt:
        return "cross_tool"
    if st == tt and sb != tb:
        return "cross_behavior"
    return "other"


def projection_id(source: str, target: str) -> str:
    """File stem of a projection: ``"<source>__<target>"``."""
    return f"{source}__{target}"
