"""``kcf run --repo``: the runner's knowledge goes to (and comes from) a knowledge repository.

:class:`RepositoryStore` answers the runner as :class:`~kcf.experiment.store.KnowledgeStore` does (``get``
and ``put`` by the content key of a source run's description), but keeps each hunter's Q-table as an item
of a :class:`kcf.knowledge.Repository` (a folder or a ``kcf serve``): the key is the item's ``run_key``, so a
second run of the same source configuration finds and reuses the stored tables, checked against the
ontologies' spaces. :meth:`RepositoryStore.publish_target` pushes what a target run learned, each hunter
that reused knowledge with its lineage: the source items and the mapping (its hash) that carried them. Every
blob carries the learning curve of the run that learned it (:mod:`kcf.knowledge.curve`).
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kcf.experiment.store import StoredKnowledge, content_key
from kcf.knowledge.curve import curve_members
from kcf.knowledge.item import Derivation, ItemDescription, mapping_hash
from kcf.model import AgentType, TaskSpec
from kcf.sim.qtable import save_q_table
from kcf.vocabulary import LAST_EPISODES


def table_blob(
    table: NDArray[np.float32],
    agent: AgentType,
    task: TaskSpec,
    grid_size: int,
    steps: NDArray[np.int64] | None = None,
) -> bytes:
    """A Q-table as :func:`kcf.sim.qtable.save_q_table` writes it (shape and values checked), as bytes, with
    the learning curve of the run's ``steps`` per episode (binned: :mod:`kcf.knowledge.curve`) when given."""
    meta, members = curve_members(steps)
    with tempfile.TemporaryDirectory(prefix="kcf-push-") as folder:
        path = Path(folder) / "table.npz"
        save_q_table(path, table, agent=agent, task=task, grid_size=grid_size, meta=meta, members=members)
        return path.read_bytes()


def evaluation(steps: NDArray[np.int64]) -> dict[str, Any]:
    """An item's measured evaluation: mean steps of the last 100 episodes, and the episodes learned."""
    tail = np.asarray(steps[-LAST_EPISODES:], dtype=np.float64)
    return {
        "mean_steps_last_100": float(tail.mean()) if tail.size else 0.0,
        "episodes_learned": int(len(steps)),
    }


class RepositoryStore:
    """The runner's knowledge store on a repository.

    Args:
        repo: the repository (``Repository.open(PATH_OR_URL)``).
    """

    def __init__(self, repo: Any) -> None:
        self.repo = repo
        self.items: dict[str, dict[int, str]] = {}
        """Source key -> hunter position -> item id (what targets are derived from)."""

    def get(
        self, key: str, *, hunters: Sequence[AgentType], task: TaskSpec, grid_size: int
    ) -> StoredKnowledge | None:
        """The source run ``key``'s tables from the repository (each checked); None unless all are there."""
        found = {summary.position: summary.id for summary in self.repo.list(run_key=key)}
        if sorted(found) != list(range(len(hunters))):
            return None
        tables = tuple(self.repo.load(found[position]) for position in range(len(hunters)))
        self.items[key] = found
        return StoredKnowledge(
            key, Path(str(getattr(self.repo, "root", ""))), tables, np.zeros(0, np.int64), {}
        )

    def put(
        self,
        key: str,
        *,
        description: dict[str, Any],
        q_tables: Sequence[NDArray[np.float32]],
        hunters: Sequence[AgentType],
        task: TaskSpec,
        grid_size: int,
        steps: NDArray[np.int64],
        extra: dict[str, Any] | None = None,
    ) -> None:
        """Push a learned source run: one item per hunter, sharing the run key."""
        common = {
            "task": task.name,
            "grid_size": grid_size,
            "seed": description["seed"],
            "episodes": description["episodes"],
            "game": description["game"],
            "learning": description["learning"],
            "code_fingerprint": description["code"],
            "label": description.get("label", ""),
            "run_key": key,
            **evaluation(steps),
        }
        self.items[key] = {}
        for position, (agent, table) in enumerate(zip(hunters, q_tables, strict=True)):
            item = self.repo.put(
                table_blob(table, agent, task, grid_size, steps),
                ItemDescription(agent=agent.name, position=position, **common),
            )
            self.items[key][position] = item.id

    def publish_target(
        self,
        job: Any,
        tables: Sequence[NDArray[np.float32]],
        directions: Sequence[Any],
        source_key: str,
        steps: NDArray[np.int64],
    ) -> None:
        """Push a target run's tables; a hunter that reused knowledge names its sources and mappings."""
        from kcf.experiment.fingerprint import code_fingerprint

        code = code_fingerprint()
        run = {
            "kind": "target",
            "condition": job.condition,
            "arm": job.arm,
            "seed": job.run_seed,
            "code": code,
        }
        key = content_key(run)
        sources = self.items.get(source_key, {})
        for position, (agent, table) in enumerate(zip(job.team.hunters, tables, strict=True)):
            derived = _derivations(directions, position, sources) if job.arm == "with_transfer" else ()
            description = ItemDescription(
                agent=agent.name,
                task=job.team.task.name,
                grid_size=job.game.grid_size,
                seed=job.run_seed,
                episodes=job.episodes,
                game=job.game.model_dump(mode="json"),
                learning=job.learning.model_dump(mode="json"),
                code_fingerprint=code,
                derived_from=derived,
                label=f"{job.label}",
                run_key=key,
                position=position,
                **evaluation(steps),
            )
            self.repo.put(table_blob(table, agent, job.team.task, job.game.grid_size, steps), description)


def _derivations(directions: Sequence[Any], position: int, sources: dict[int, str]) -> tuple[Derivation, ...]:
    """Where the target hunter at ``position`` took knowledge from: each source item and its mapping."""
    return tuple(
        Derivation(
            sources[d.source_position],
            mapping_hash(d.mapping),
            d.mapping.source_agent,
            d.mapping.target_agent,
            d.mapping.source_task,
            d.mapping.target_task,
        )
        for d in directions
        if d.target_position == position and d.source_position in sources
    )
