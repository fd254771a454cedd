"""Hand-made agent types, tasks and mappings for the simulator tests (written from the team brief's
vocabulary, independently of the ontology loader)."""

from __future__ import annotations

import numpy as np

from kcf.model import ActionSpec, AgentType, Mapping, StateSlot, TaskSpec

ACT = "https://w3id.org/kcf/actions#"
AGT = "https://w3id.org/kcf/agents#"
ST = "https://w3id.org/kcf/states#"

MOVES = {
    "hunter1": [("front", 0, 1), ("back", 0, -1), ("right", 1, 0), ("left", -1, 0), ("stop", 0, 0)],
    "prey": [("front", 0, 1), ("back", 0, -1), ("right", 1, 0), ("left", -1, 0), ("stop", 0, 0)],
    "hunter2": [
        ("upper_right", 1, 1),
        ("lower_right", 1, -1),
        ("lower_left", -1, -1),
        ("upper_left", -1, 1),
        ("stop", 0, 0),
    ],
    "hunter3": [
        ("long_front", 0, 2),
        ("long_right", 2, 0),
        ("lower_right", 1, -1),
        ("lower_left", -1, -1),
        ("long_left", -2, 0),
        ("stop", 0, 0),
    ],
}
SIGHT = {
    "hunter1": ("manhattan", 3),
    "hunter2": ("chebyshev", 3),
    "hunter3": ("chebyshev", 4),
    "prey": ("chebyshev", 4),
}


def agent(
    name: str,
    moves: list[tuple[str, int, int]] | None = None,
    sight: tuple[str, int] | None = None,
    role: str | None = None,
) -> AgentType:
    """An agent type like the ontology's (or a custom one for a rule test)."""
    moves = moves if moves is not None else MOVES[name]
    metric, radius = sight or SIGHT.get(name, ("chebyshev", 1))
    actions = tuple(
        ActionSpec(iri=f"{ACT}{name}_{move}", name=f"{name}_{move}", label=move, index=i, dx=dx, dy=dy)
        for i, (move, dx, dy) in enumerate(moves)
    )
    role = role or ("prey" if name == "prey" else "hunter")
    return AgentType(f"{AGT}{name}", name, name, role, actions, metric, radius)  # type: ignore[arg-type]


def task(n_hunters: int) -> TaskSpec:
    """The 2v1 or 3v1 task (or any k-vs-1): self, the other hunters in order, the prey."""
    name = f"{n_hunters}v1"
    kinds = (
        [("self", "self", 0)]
        + [(f"hunter{i}", "hunter", i) for i in range(n_hunters - 1)]
        + [("prey", "prey", 0)]
    )
    slots = tuple(
        StateSlot(f"{ST}s{name}_{label}", f"s{name}_{label}", label, i, kind, ordinal)  # type: ignore[arg-type]
        for i, (label, kind, ordinal) in enumerate(kinds)
    )
    return TaskSpec(f"{ST}task{name}", name, name, n_hunters, 1, slots)


def mapping(
    source_agent: str,
    target_agent: str,
    action_table: list[list[int]],
    source_task: str = "2v1",
    target_task: str = "2v1",
    combos: list[list[int]] | None = None,
    combo_weights: list[float] | None = None,
) -> Mapping:
    """A compiled mapping; ``action_table[a]`` lists the source actions of target action ``a``."""
    width = max(len(row) for row in action_table) or 1
    sources = np.full((len(action_table), width), -1, dtype=np.int32)
    weights = np.zeros((len(action_table), width), dtype=np.float64)
    for a, row in enumerate(action_table):
        sources[a, : len(row)] = row
        weights[a, : len(row)] = 1.0 / len(row) if row else 0.0
    combos = combos if combos is not None else [[0, 1, 2]]
    combo_weights = combo_weights if combo_weights is not None else [1.0 / len(combos)] * len(combos)
    return Mapping(
        source_agent,
        target_agent,
        source_task,
        target_task,
        (),
        (),
        sources,
        weights,
        np.array(combos, dtype=np.int32),
        np.array(combo_weights, dtype=np.float64),
    )


def identity_mapping(name: str, task_name: str = "2v1") -> Mapping:
    n = len(MOVES[name])
    slots = int(task_name[0]) + 1
    return mapping(name, name, [[a] for a in range(n)], task_name, task_name, [list(range(slots))])


# h1 (source) -> h2 (target) by the brief's χ_A table: upper_right->{front,right}, lower_right->{back,right},
# lower_left->{back,left}, upper_left->{front,left}, stop->{stop}
H1_TO_H2 = [[0, 2], [1, 2], [1, 3], [0, 3], [4]]
# 3v1 target onto a 2v1 source: self->self, both other hunters -> the second hunter (two combos), prey->prey
COMBOS_3V1_TO_2V1 = [[0, 1, 3], [0, 2, 3]]
