"""The data-found mapping as one more variant of ``kcf evaluate --data-mapping`` (:mod:`kcf.sim.valuemap`).

The plan of the first ontology variant is copied with every transfer direction's action mapping replaced by
the one its learned values give: the source Q-tables of the experiment's first seed (from the knowledge
store the variants' runs filled, learned here if missing) against the target hunters' tables after a short
run of the target task without transfer (``episodes`` episodes, its own seed). The mapping is found once and
used for every seed, as the ontology's is. The short run is the baseline's extra experience: its episodes are
not in the variant's curves.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from kcf.errors import ConfigError
from kcf.experiment.plan import ExperimentPlan, derive_seed
from kcf.experiment.runner import execute, source_job
from kcf.experiment.store import KnowledgeStore
from kcf.sim.learner import HunterSetup, learn
from kcf.sim.valuemap import value_mapping

LABEL = "data-mapping"
"""The variant's name in the ranking (its run directory is ``NN-data-mapping``)."""


def default_episodes(plan: ExperimentPlan) -> int:
    """The short run's length when not given: a tenth of the target's episodes (at least one)."""
    return max(1, plan.config.episodes // 10)


def source_tables(plan: ExperimentPlan, seed: int, store_root: Path) -> tuple[NDArray[np.float32], ...]:
    """The source Q-tables of ``seed``: the knowledge store's entry, or learned now when it has none."""
    job = source_job(plan, seed)
    stored = KnowledgeStore(store_root).get(
        job.key, hunters=job.team.hunters, task=job.team.task, grid_size=job.game.grid_size
    )
    return stored.q_tables if stored is not None else execute(job).q_tables


def data_plan(plan: ExperimentPlan, store_root: Path, episodes: int | None = None) -> ExperimentPlan:
    """``plan`` with every direction's action mapping found from the learned values.

    Raises:
        ConfigError: the experiment has no source task (``source: {select: ...}``) or no transfer direction.
        MappingError: no state is learned in both tables (the short run is too short).
    """
    if plan.source is None or not plan.directions:
        raise ConfigError(
            "--data-mapping needs an experiment with a source task and transfer directions",
            element="--data-mapping",
        )
    seed, config = plan.seeds[0], plan.config
    short = learn(
        plan.team.task, [HunterSetup(agent) for agent in plan.team.hunters], plan.team.prey,
        config.game.rules, config.learning, episodes or default_episodes(plan),
        derive_seed(seed, plan.name, LABEL),
    )  # fmt: skip
    tables = source_tables(plan, seed, store_root)
    n_cells, q0 = config.game.rules.grid_size**2, (config.learning.q0, plan.source.learning.q0)
    sources, targets = plan.source.team.hunters, plan.team.hunters
    directions = tuple(
        replace(
            d,
            mapping=value_mapping(
                d.mapping, (sources[d.source_position], targets[d.target_position]),
                short.q_tables[d.target_position], tables[d.source_position], n_cells, q0,
            ),
        )  # fmt: skip
        for d in plan.directions
    )
    return replace(plan, directions=directions)
