"""``kcf cocreate``: the paper's co-creation cycle (Sec. I, Fig. 1) on one machine.

Robot types join one after another. Each observes its task and asks the repository for knowledge
(:meth:`kcf.knowledge.Repository.select`): its own if it knows the environment, else another type's through
OITM. It learns the task with that knowledge (eq. 8) and, with the same seed, alone; it pushes what it
learned with transfer (the first hunter's table), with its lineage. The result says, for each robot, what it
reused, why, and what the reuse bought: the jumpstart (mean steps of the first episodes alone minus with
transfer, :func:`kcf.results.metrics.jumpstart`). A team is the robot type in every hunter position.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from kcf.config.presets import preset_rules
from kcf.config.rules import GameConfig, LearningConfig
from kcf.experiment.fingerprint import code_fingerprint
from kcf.experiment.publish import evaluation, table_blob
from kcf.knowledge.item import Derivation, ItemDescription, mapping_hash
from kcf.results.metrics import jumpstart
from kcf.sim.learner import HunterSetup, TransferSource, learn

DEFAULT_ROBOTS: tuple[tuple[str, str], ...] = (
    ("hunter1", "2v1"),
    ("hunter2", "2v1"),
    ("hunter3", "2v1"),
    ("hunter3", "3v1"),
    ("hunter3", "3v1"),
)
"""The order robots join in: a new type each time in 2-vs-1, then hunter 3 meets 3-vs-1 (unknown), then again
(known: it reuses its own knowledge)."""


@dataclass(frozen=True)
class Joined:
    """What one robot did: what it reused (None: nothing to reuse), why, what it pushed and the jumpstart."""

    agent: str
    task: str
    reused: str | None
    reason: str
    pushed: str
    jumpstart: float
    mean_steps_alone: float
    mean_steps_with: float

    def as_json(self) -> dict[str, Any]:
        return dict(self.__dict__)


def game_rules(preset: str, grid_size: int) -> GameConfig:
    """The rules of ``preset`` on a ``grid_size`` grid."""
    return GameConfig.model_validate({**preset_rules(preset), "grid_size": grid_size})


def cocreate(
    repo: Any,
    kb: Any,
    *,
    robots: Sequence[tuple[str, str]] = DEFAULT_ROBOTS,
    episodes: int = 300,
    seed: int = 0,
    game: GameConfig | None = None,
    learning: LearningConfig | None = None,
    window: int = 50,
) -> list[Joined]:
    """Run the cycle: each robot selects, learns (with the knowledge and alone) and pushes; what each did.

    Args:
        repo: the repository (``Repository.open``).
        kb: the knowledge base (agent types, tasks, OITM).
        robots: (agent type, task) in the order they join.
        episodes, seed: each robot's budget; robot n learns with seed ``seed * 1000 + n``.
        game, learning: the rules (default: ``closest-levels`` on a 5x5 grid) and the learning parameters.
        window: the episodes the jumpstart and the final means are taken over.
    """
    game = game or game_rules("closest-levels", 5)
    learning = learning or LearningConfig()
    prey = next(agent for agent in kb.agent_types.values() if agent.role == "prey")
    context = (repo, kb, prey, game, learning, episodes, min(window, episodes))
    return [
        _join(context, agent, task, seed * 1000 + number, number)
        for number, (agent, task) in enumerate(robots)
    ]


def _join(context: tuple[Any, ...], agent_name: str, task_name: str, run_seed: int, number: int) -> Joined:
    """One robot joins: it selects, learns alone and with the chosen knowledge, and pushes."""
    repo, kb, prey, game, learning, episodes, window = context
    agent, task = kb.agent(agent_name), kb.task(task_name)
    choices = repo.select(agent_name, task_name, game.grid_size)
    chosen = choices[0] if choices else None
    alone = learn(task, [HunterSetup(agent)] * task.n_hunters, prey, game, learning, episodes, run_seed)
    result, derived = alone, ()
    if chosen is not None:
        mapping = chosen.mapping or kb.resolve(agent_name, agent_name, task_name, task_name)
        source = TransferSource(repo.load(chosen.item.id), mapping)  # τ: learning.tau
        team = [HunterSetup(agent, (source,))] * task.n_hunters
        result = learn(task, team, prey, game, learning, episodes, run_seed)
        ends = (mapping.source_agent, mapping.target_agent, mapping.source_task, mapping.target_task)
        derived = (Derivation(chosen.item.id, mapping_hash(mapping), *ends),)
    description = ItemDescription(
        agent=agent_name,
        task=task_name,
        grid_size=game.grid_size,
        seed=run_seed,
        episodes=episodes,
        game=game.model_dump(mode="json"),
        learning=learning.model_dump(mode="json"),
        code_fingerprint=code_fingerprint(),
        derived_from=derived,
        label=f"cocreate robot {number + 1}",
        **evaluation(result.steps),
    )
    item = repo.put(table_blob(result.q_tables[0], agent, task, game.grid_size, result.steps), description)
    return Joined(
        agent_name,
        task_name,
        chosen.item.id if chosen else None,
        chosen.reason if chosen else "nothing in the repository maps onto it: learned alone",
        item.id,
        jumpstart(result.steps, alone.steps, window) if chosen is not None else 0.0,
        _tail(alone.steps, window),
        _tail(result.steps, window),
    )


def _tail(steps: Any, window: int) -> float:
    return float(np.mean(np.asarray(steps[-window:], dtype=np.float64)))


def format_joined(joined: Sequence[Joined], window: int) -> str:
    """A Markdown table of the cycle."""
    lines = [
        f"| robot | task | reused | jumpstart (first {window} episodes) | last {window}: alone / with |",
        "|---|---|---|---|---|",
    ]
    for step in joined:
        reused = step.reused[:12] if step.reused else "—"
        lines.append(
            f"| {step.agent} | {step.task} | {reused} | {step.jumpstart:+.1f} | "
            f"{step.mean_steps_alone:.1f} / {step.mean_steps_with:.1f} |"
        )
    lines += ["", *(f"- {step.agent} in {step.task}: {step.reason}" for step in joined)]
    return "\n".join(lines)
