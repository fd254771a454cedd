"""A resolved :class:`~kcf.model.Mapping` as plain data: JSON-ready rows of its match tables and arrays.

``kcf resolve --json``, ``kcf run --dry-run`` and the tests compare and print mappings through these.
"""

from __future__ import annotations

from collections.abc import Mapping as MappingOf
from collections.abc import Sequence
from typing import Any, Protocol

from kcf.model import Mapping, Match
from kcf.vocabulary import LEVEL


class Resolver(Protocol):
    """What :func:`mapping_tables` needs of a :class:`kcf.semantic.oitm.KnowledgeBase` (which imports this
    module)."""

    agent_types: MappingOf[str, Any]
    tasks: MappingOf[str, Any]

    def resolve(self, source: str, target: str, source_task: str, target_task: str) -> Mapping: ...


def match_rows(matches: Sequence[Match]) -> list[dict[str, Any]]:
    """JSON-ready rows of a mapping table: target, sources, weights, meeting classes, level."""
    return [
        {
            "target": match.target,
            "sources": list(match.sources),
            "weights": list(match.weights),
            "meet_classes": list(match.meet_classes),
            LEVEL: match.level,
        }
        for match in matches
    ]


def mapping_as_dict(mapping: Mapping) -> dict[str, Any]:
    """A JSON-ready dict of a mapping: names, the match tables, the compiled arrays as lists, the warnings."""
    table = match_rows
    return {
        "source_agent": mapping.source_agent,
        "target_agent": mapping.target_agent,
        "source_task": mapping.source_task,
        "target_task": mapping.target_task,
        "action_matches": table(mapping.action_matches),
        "slot_matches": table(mapping.slot_matches),
        "action_sources": mapping.action_sources.tolist(),
        "action_weights": mapping.action_weights.tolist(),
        "state_combos": mapping.state_combos.tolist(),
        "state_weights": mapping.state_weights.tolist(),
        "warnings": list(mapping.warnings),
    }


def mapping_tables(kb: Resolver) -> dict[str, dict[tuple[str, str], tuple[Match, ...]]]:
    """Every match table of ``kb``: ``chi_A`` for every (source, target) pair of agent types, resolved in its
    first task, and ``chi_S`` for every pair of tasks, resolved for its first agent type (χ_A does not depend
    on the tasks, nor χ_S on the agent types). ``kcf diff`` and ``kcf docs`` show these."""
    task, agent = next(iter(kb.tasks)), next(iter(kb.agent_types))
    return {
        "chi_A": {
            (source, target): kb.resolve(source, target, task, task).action_matches
            for source in kb.agent_types
            for target in kb.agent_types
        },
        "chi_S": {
            (source, target): kb.resolve(agent, agent, source, target).slot_matches
            for source in kb.tasks
            for target in kb.tasks
        },
    }
