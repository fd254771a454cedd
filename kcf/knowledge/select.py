"""Choosing knowledge for an environment a robot observes (the paper's Sec. I and Fig. 1).

- **Known environment** (the repository holds items of this agent type in this task on this grid): the
  agent's own items, best first (fewest mean steps over the last 100 episodes).
- **Unknown environment**: every other item whose action and state spaces map onto the agent through OITM,
  resolved on the repository's ontologies. Ranked by **coverage** (the share of the agent's actions and of the
  task's slots that have a source; their product), then the **relative level** (how deep the meeting classes
  lie: the mean level of the matched rows over the deepest level of each hierarchy), then measured
  performance.

Each :class:`Choice` says why it was chosen. Only plain data goes in and out: the summaries of
:mod:`kcf.knowledge.repository` and the :class:`~kcf.model.Mapping` s the knowledge base resolves.
"""

from __future__ import annotations

import heapq
import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from kcf.errors import KcfError
from kcf.model import Mapping, Match


@dataclass(frozen=True)
class Summary:
    """One row of a repository listing (what ``list`` shows and ``select`` ranks)."""

    id: str
    agent: str
    task: str
    grid_size: int
    seed: int
    episodes: int
    mean_steps_last_100: float
    episodes_learned: int
    byte_size: int
    label: str
    derived_from: tuple[str, ...]
    run_key: str = ""
    position: int = 0

    def as_json(self) -> dict[str, Any]:
        return {**self.__dict__, "derived_from": list(self.derived_from)}


@dataclass(frozen=True)
class Choice:
    """A selected item, with the mapping onto the agent (None for its own knowledge) and the reason."""

    item: Summary
    known: bool
    coverage: float
    relative_level: float
    reason: str
    mapping: Mapping | None = None

    def as_json(self) -> dict[str, Any]:
        return {
            "item": self.item.as_json(),
            "known": self.known,
            "coverage": self.coverage,
            "relative_level": self.relative_level,
            "reason": self.reason,
        }


def _share_matched(matches: Sequence[Match]) -> float:
    return sum(bool(match.sources) for match in matches) / len(matches) if matches else 0.0


def _relative_level(matches: Sequence[Match], deepest: int) -> float:
    levels = [match.level for match in matches if match.sources and match.level is not None]
    return sum(levels) / (len(levels) * deepest) if levels and deepest else 0.0


def rank(
    items: Sequence[Summary],
    agent: str,
    task: str,
    grid_size: int,
    resolve: Callable[[str, str, str, str], Mapping],
    deepest: tuple[int, int],
    limit: int | None = None,
) -> list[Choice]:
    """The choices for ``agent`` observing ``task`` on a ``grid_size`` grid, best first (the ``limit`` best).

    Args:
        items: every item of the repository (summaries).
        agent, task, grid_size: the robot and the environment it observes.
        resolve: ``(source agent, target agent, source task, target task) -> Mapping`` (OITM).
        deepest: the deepest level of the action and of the state hierarchy (the relative level's scale).
        limit: how many choices to return (None: all).
    """
    groups: dict[tuple[str, str], list[Summary]] = {}
    for item in items:  # in the listing's order: fewest mean steps first
        if item.grid_size == grid_size:
            groups.setdefault((item.agent, item.task), []).append(item)
    own = groups.get((agent, task), [])
    if own:
        reason = f"own knowledge: {agent} has learned {task} on this grid (mean {{:.1f}} steps over its last "
        reason += "100 episodes)"
        ordered = sorted(own, key=lambda i: (i.mean_steps_last_100, i.id))
        return [
            Choice(item, True, 1.0, 1.0, reason.format(item.mean_steps_last_100)) for item in ordered[:limit]
        ]
    fits = {pair: fit for pair in groups if (fit := _fit(*pair, agent, task, resolve, deepest)) is not None}
    runs = [  # one run per pair, its items best first; runs of equal fit merge by mean steps
        [((-fits[pair][0], -fits[pair][1], i.mean_steps_last_100, i.id), pair, i) for i in groups[pair]]
        for pair in fits
    ]
    for run in runs:
        run.sort(key=lambda entry: entry[0])
    best = itertools.islice(heapq.merge(*runs, key=lambda entry: entry[0]), limit)
    return [
        Choice(
            item, False, fits[pair][0], fits[pair][1], _reason(item, agent, task, fits[pair]), fits[pair][2]
        )
        for _, pair, item in best
    ]


Fit = tuple[float, float, Mapping, float, float]
"""Coverage, relative level, the mapping, and the shares of actions and of slots matched."""


def _fit(
    source_agent: str,
    source_task: str,
    agent: str,
    task: str,
    resolve: Callable[..., Mapping],
    deepest: tuple[int, int],
) -> Fit | None:
    """How knowledge of ``source_agent`` in ``source_task`` maps onto ``agent`` in ``task`` (None: not)."""
    try:
        mapping = resolve(source_agent, agent, source_task, task)
    except KcfError:
        return None  # no mapping between these spaces
    actions, slots = _share_matched(mapping.action_matches), _share_matched(mapping.slot_matches)
    if actions * slots == 0:
        return None
    relative_level = (
        _relative_level(mapping.action_matches, deepest[0])
        + _relative_level(mapping.slot_matches, deepest[1])
    ) / 2
    return actions * slots, relative_level, mapping, actions, slots


def _reason(item: Summary, agent: str, task: str, fit: Fit) -> str:
    return (
        f"unknown environment: {item.agent}'s knowledge of {item.task} maps onto {agent} in {task} "
        f"through OITM (covers {fit[3]:.0%} of the actions and {fit[4]:.0%} of the state slots, "
        f"relative level {fit[1]:.2f}; mean {item.mean_steps_last_100:.1f} steps)"
    )
