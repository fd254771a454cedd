"""Whether the runs of some plans fit in memory: checked before a run directory is created.

The largest allocations of a run are sized by counts of the experiment file: the Q-tables (grid size, task,
agents), the curves (episodes, seeds), the tables of every seed's source. :func:`check_plans` adds them up as
the runner holds them and compares the sum with the memory available now (:mod:`kcf.sim.memory`, with its
margin), so that ``episodes: 500000000`` or a 4 vs. 1 task on a 7x7 grid is a ConfigError naming the key and
the figures, not a MemoryError from a worker in a half-written run directory. Each learning run checks again
when it allocates (:func:`kcf.sim.learner.learn`), against what is available then.

What is counted (an upper bound; the interpreter and the compiled kernel are the margin's):

- learning: the source tables of every seed (the runner keeps them for the with-transfer runs), plus one
  run per worker in the calling process or the local pool (a Ray cluster's workers count their own memory):
  its Q-tables, a copy of its transferred source tables, its curve;
- results, afterwards: every curve as an array, in ``curves.csv`` and in the metrics
  (:data:`CURVE_ROW_BYTES` per episode of each arm and seed).

A worker interleaves up to :data:`MAX_LANES` runs of one condition in one compiled loop
(:func:`kcf.sim.learner.learn_lanes`); :func:`choose_lanes` picks how many from the same sums: as many as
fit beside the kept tables, one group per worker at a time, with the margin.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from kcf.errors import ConfigError
from kcf.experiment.plan import ExperimentPlan, Team
from kcf.sim import memory

CURVE_ROW_BYTES = 160
"""Memory per episode of one curve when the results are written: 8 bytes as int64, about 106 bytes of
``curves.csv`` text at its peak (measured), the rest for the float64 copies of the metrics."""
STEP_BYTES = 8
"""One episode of a curve (int64) while it is learned."""
MAX_LANES = 2
"""Most runs one worker interleaves by default. Measured here (``kcf bench --quick`` and side-by-side scripts
on a loaded 2-core machine, README "Benchmarks"), 3 vs. 1 over the single run: 2 lanes 0.95-1.35x, 4 lanes
0.9-1.3x, 8 lanes 0.85-1.05x (3.2 GB of tables), with transfer about 1.0x at any K: 2 is the best or tied,
and more do not pay for their memory."""
LANE_MIN_TABLE_BYTES = 64 * 2**20
"""Smaller Q-tables than this (2 vs. 1: 14 MiB) stay in the caches, and interleaving does not pay: 2 vs. 1
ran at 0.6-0.75x the single run. Their runs go alone unless ``--lanes`` asks otherwise."""


def table_bytes(team: Team, grid_size: int) -> int:
    """Bytes of the float32 Q-tables of every hunter of ``team`` on an N x N grid."""
    return 4 * team.task.n_states(grid_size) * sum(agent.n_actions for agent in team.hunters)


@dataclass(frozen=True)
class PlanNeeds:
    """The memory one plan's runs take (bytes)."""

    job: int  # the largest single learning run
    job_what: str
    kept: int  # source tables of every seed, held by the calling process
    results: int  # curves when the results are written

    @staticmethod
    def of(plan: ExperimentPlan) -> PlanNeeds:
        source, config = plan.source, plan.config
        grid = config.game.rules.grid_size
        if source is None:  # selected from the repository: the pulled tables, held once for every seed
            return PlanNeeds.selected(plan)
        source_grid = source.game.grid_size
        per_hunter = [4 * source.team.task.n_states(source_grid) * a.n_actions for a in source.team.hunters]
        transferred = sum(per_hunter[d.source_position] for d in plan.directions)
        per_episode = STEP_BYTES * (1 if isinstance(config.learning.tau, float) else 2)  # a schedule: τ too
        target_job = table_bytes(plan.team, grid) + 2 * transferred + per_episode * config.episodes
        source_job = table_bytes(source.team, source_grid) + STEP_BYTES * source.episodes
        task, size = (plan.team.task, grid) if target_job >= source_job else (source.team.task, source_grid)
        return PlanNeeds(
            max(target_job, source_job),
            f"task {task.name} on a {size}x{size} grid",
            len(plan.seeds) * table_bytes(source.team, source_grid),
            2 * len(plan.seeds) * config.episodes * CURVE_ROW_BYTES,
        )

    @staticmethod
    def selected(plan: ExperimentPlan) -> PlanNeeds:
        """A plan whose source knowledge is selected from the repository (no source task to learn)."""
        config, grid = plan.config, plan.config.game.rules.grid_size
        tables = plan.selected.tables if plan.selected else ()
        held = sum(int(table.nbytes) for table in tables)
        transferred = sum(int(tables[d.source_position].nbytes) for d in plan.directions)
        return PlanNeeds(
            table_bytes(plan.team, grid) + 2 * transferred + STEP_BYTES * config.episodes,
            f"task {plan.team.task.name} on a {grid}x{grid} grid",
            held,
            2 * len(plan.seeds) * config.episodes * CURVE_ROW_BYTES,
        )


@dataclass(frozen=True)
class LaneChoice:
    """How many runs of one plan a worker interleaves, and why."""

    lanes: int
    reason: str


def choose_lanes(
    plans: Sequence[ExperimentPlan],
    *,
    backend: str = "local",
    jobs: int = 1,
    available: memory.Memory | None = None,
    most: int | None = None,
) -> list[LaneChoice]:
    """Lanes per plan: up to ``most``, as many as fit in the memory left beside the kept source tables when
    every worker learns such a group at once (:mod:`kcf.sim.memory`'s margin kept). Unknown memory: ``most``.
    Without ``most``: up to :data:`MAX_LANES` for tables of :data:`LANE_MIN_TABLE_BYTES` or more, else 1.
    """
    available = available or memory.available_memory()
    needs = [PlanNeeds.of(plan) for plan in plans]
    workers = max(1, min(jobs, sum(3 * len(plan.seeds) for plan in plans)))
    room = None if available is None else available.usable - sum(need.kept for need in needs)
    choices = []
    for plan, need in zip(plans, needs, strict=True):
        if most is None and table_bytes(plan.team, plan.config.game.rules.grid_size) < LANE_MIN_TABLE_BYTES:
            size = memory.format_bytes(table_bytes(plan.team, plan.config.game.rules.grid_size))
            choices.append(LaneChoice(1, f"Q-tables of {size} stay in the caches: interleaving does not pay"))
            continue
        limit = MAX_LANES if most is None else most
        fit = limit if room is None else max(1, min(limit, room // max(1, workers * need.job)))
        where = f"--jobs {jobs}" if backend != "ray" else "Ray workers, sized from this machine's memory"
        reason = f"each run up to {memory.format_bytes(need.job)} ({need.job_what}), {workers} at a time"
        reason += f" ({where})"
        if available is not None:
            usable = memory.format_bytes(available.usable)
            reason += f"; {usable} usable ({available.source}, after the margin)"
        choices.append(LaneChoice(fit, reason if fit < limit else f"{reason}; at most {limit}"))
    return choices


def check_plans(
    plans: Sequence[ExperimentPlan],
    *,
    backend: str = "local",
    jobs: int = 1,
    available: memory.Memory | None = None,
) -> None:
    """Refuse plans whose runs cannot fit in the memory available (see the module docstring).

    Args:
        plans: the plans run together (one ``kcf run`` or ``kcf reproduce``).
        backend, jobs: where the learning runs execute (``ray``: not in this machine's memory).
        available: the memory available (default: :func:`kcf.sim.memory.available_memory`, read now).

    Raises:
        ConfigError: at ``game.grid_size`` (learning) or ``episodes`` (results), with the figures.
    """
    if not plans:
        return
    available = available or memory.available_memory()
    needs = [PlanNeeds.of(plan) for plan in plans]
    largest = max(range(len(plans)), key=lambda number: needs[number].job)
    runs = sum(3 * len(plan.seeds) for plan in plans)  # a source and two target runs per seed
    workers = 0 if backend == "ray" else min(jobs, runs)
    kept = sum(need.kept for need in needs)
    learning = kept + workers * needs[largest].job
    what = (
        f"the learning runs of {plans[largest].name} ({workers} at a time, --jobs {jobs}, each up to "
        f"{memory.format_bytes(needs[largest].job)} for {needs[largest].job_what}; "
        f"{memory.format_bytes(kept)} of source Q-tables kept)"
    )
    problem = memory.shortfall(learning, what, available)
    if problem:
        raise ConfigError(
            problem,
            element="game.grid_size",
            hint="lower --jobs, the grid size or the number of seeds",
        )
    results = sum(need.results for need in needs)
    n_curves = sum(2 * len(plan.seeds) for plan in plans)
    names = ", ".join(plan.name for plan in plans)[:200]
    problem = memory.shortfall(results, f"the results of {names} ({n_curves:,} curves)", available)
    if problem:
        raise ConfigError(
            problem,
            element="episodes",
            hint="lower the episodes or the number of seeds",
        )
