"""Runs experiment plans: source tasks (or their stored knowledge), then both target arms for every seed.

One learning run is one job (:class:`SourceJob`, :class:`TargetJob`). Jobs of one condition (its seeds and
arms; a source's seeds) go out in lane groups: :func:`execute_lanes` learns a group interleaved in one
compiled loop (:func:`kcf.sim.learner.learn_lanes`; a group of one is :func:`execute`), in a worker: a
process pool on the local cores by default, the calling process with one job, or a Ray cluster. The number
of lanes per plan comes from :func:`kcf.experiment.budget.choose_lanes`. A with-transfer job is submitted as
soon as its seed's source knowledge exists; every finished target job is written at once, atomically, to
its run directory (:mod:`kcf.experiment.rundir`), so an interrupted run resumes where it stopped (a group
interrupted midway is learned again). Seeds come from the plan (:func:`kcf.experiment.plan.derive_seed`),
never from the order of completion or the grouping: the results are the same bit for bit whatever the
backend, the number of jobs and of lanes.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kcf.config.rules import GameConfig, LearningConfig
from kcf.errors import ConfigError
from kcf.experiment.backends import Backend, BackendName, check_reachable, make_backend
from kcf.experiment.budget import check_plans, choose_lanes
from kcf.experiment.plan import Arm, ExperimentPlan, Team, condition_keys
from kcf.experiment.progress import Progress, seeds_done
from kcf.experiment.publish import RepositoryStore
from kcf.experiment.rundir import RunDirectory, SeedResult, locked
from kcf.experiment.selection import select_sources, selection_key, store_for
from kcf.experiment.store import KnowledgeStore, content_key
from kcf.sim.learner import HunterSetup, LearningResult, LearningRun, TransferSource, learn, learn_lanes


@dataclass(frozen=True)
class SourceJob:
    """Learn a source task from scratch with one seed (its Q-tables go to the knowledge store)."""

    key: str
    label: str
    description: dict[str, Any]
    team: Team
    game: GameConfig
    learning: LearningConfig
    episodes: int
    run_seed: int


@dataclass(frozen=True)
class TargetJob:
    """Learn the target task of one condition, one arm, one seed."""

    condition: str
    arm: Arm
    seed: int
    run_seed: int
    team: Team
    setups: tuple[HunterSetup, ...]
    game: GameConfig
    learning: LearningConfig
    episodes: int
    keep_tables: bool = False  # send the Q-tables back (kcf run --repo publishes them)

    @property
    def label(self) -> str:
        return f"{self.condition} {self.arm} seed {self.seed}"


Job = SourceJob | TargetJob


@dataclass(frozen=True)
class Outcome:
    """What a worker sends back: the curve, and the Q-tables for a source job only (target ones are large)."""

    steps: NDArray[np.int64]
    capped: int
    elapsed_s: float
    agent_steps: int
    q_tables: tuple[NDArray[np.float32], ...] = ()


def execute(job: Job) -> Outcome:
    """Run one job (in a worker process, a Ray task or the calling process)."""
    run = _learning_run(job)
    result = learn(run.task, run.hunters, run.prey, run.game, run.learning, run.episodes, run.seed)
    return _outcome(job, result)


def execute_lanes(group: tuple[Job, ...]) -> tuple[Outcome, ...]:
    """Run a group of jobs sharing their rules interleaved (:func:`kcf.sim.learner.learn_lanes`); one job
    alone runs in the single-run kernel. The outcomes are those of :func:`execute`, bit for bit."""
    if len(group) == 1:
        return (execute(group[0]),)
    results = learn_lanes([_learning_run(job) for job in group])
    return tuple(_outcome(job, result) for job, result in zip(group, results, strict=True))


def _learning_run(job: Job) -> LearningRun:
    setups = [HunterSetup(agent) for agent in job.team.hunters] if isinstance(job, SourceJob) else job.setups
    task, prey = job.team.task, job.team.prey
    return LearningRun(task, tuple(setups), prey, job.game, job.learning, job.episodes, job.run_seed)


def _outcome(job: Job, result: LearningResult) -> Outcome:
    tables = tuple(result.q_tables) if isinstance(job, SourceJob) or job.keep_tables else ()
    return Outcome(result.steps, result.capped, result.elapsed_s, result.agent_steps, tables)


def lane_key(job: Job) -> str:
    """Jobs with the same key share task, agents, rules and learning parameters: they may share a group.

    A source's key is its description without the seed: two experiments (sweep points) whose sources
    have the same name but other rules or learning parameters never share a group."""
    if isinstance(job, SourceJob):
        return f"source {content_key({**job.description, 'seed': None})}"
    return job.condition


def lane_groups(jobs: Sequence[Job], most: dict[str, int]) -> list[tuple[Job, ...]]:
    """``jobs`` in groups of one key each, as few as ``most[key]`` lanes allow, of sizes differing by one at
    most (in the order of ``jobs``: sources, which others wait for, stay first)."""
    by_key: dict[str, list[Job]] = {}
    for job in jobs:
        by_key.setdefault(lane_key(job), []).append(job)
    groups = []
    for key, members in by_key.items():
        count = -(-len(members) // max(1, most.get(key, 1)))
        size, extra = divmod(len(members), count)
        starts = [number * size + min(number, extra) for number in range(count + 1)]
        groups += [tuple(members[first:last]) for first, last in zip(starts, starts[1:], strict=False)]
    return groups


@dataclass
class _Schedule:
    """Book-keeping of one :func:`run_plans` call."""

    store: KnowledgeStore | RepositoryStore
    sources: dict[str, tuple[NDArray[np.float32], ...]] = field(default_factory=dict)
    waiting: dict[str, list[tuple[int, int]]] = field(default_factory=dict)
    jobs: list[Job] = field(default_factory=list)


def _with_setups(plan: ExperimentPlan, tables: Sequence[NDArray[np.float32]]) -> tuple[HunterSetup, ...]:
    """The target hunters, each with its transfer sources (eq. 8) built from the source Q-tables."""
    setups = []
    for position, agent in enumerate(plan.team.hunters):
        sources = tuple(
            TransferSource(tables[d.source_position], d.mapping, d.tau)
            for d in plan.directions
            if d.target_position == position
        )
        setups.append(HunterSetup(agent, sources))
    return tuple(setups)


def _target_job(
    plan: ExperimentPlan, seed: int, arm: Arm, tables: Sequence[Any] = (), keep: bool = False, key: str = ""
) -> TargetJob:
    setups = (
        _with_setups(plan, tables)
        if arm == "with_transfer"
        else tuple(HunterSetup(a) for a in plan.team.hunters)
    )
    config = plan.config
    return TargetJob(
        key or plan.name,
        arm,
        seed,
        plan.target_seed(seed, arm),
        plan.team,
        setups,
        config.game.rules,
        config.learning,
        config.episodes,
        keep,
    )


def source_job(plan: ExperimentPlan, seed: int) -> SourceJob:
    source, run_seed = plan.source, plan.source_seed(seed)
    description = source.description(run_seed)
    return SourceJob(
        content_key(description),
        f"source {source.name} seed {seed}",
        description,
        source.team,
        source.game,
        source.learning,
        source.episodes,
        run_seed,
    )


def _plan_jobs(
    plans: Sequence[ExperimentPlan], run_dirs: Sequence[RunDirectory], store: KnowledgeStore | RepositoryStore
) -> _Schedule:
    """The jobs to run: sources first, then without-transfer arms; with-transfer arms wait for sources."""
    schedule = _Schedule(store)
    keep, keys = isinstance(store, RepositoryStore), condition_keys(plans)
    targets: list[Job] = []
    for number, (plan, run_dir) in enumerate(zip(plans, run_dirs, strict=True)):
        for seed in plan.seeds:
            if not run_dir.has_seed("without_transfer", seed):
                targets.append(_target_job(plan, seed, "without_transfer", keep=keep, key=keys[number]))
            if run_dir.has_seed("with_transfer", seed):
                continue
            if plan.selected is not None:  # source: {select: repository}: the pulled tables, every seed
                tables = plan.selected.tables
                targets.append(_target_job(plan, seed, "with_transfer", tables, keep, keys[number]))
                continue
            job = source_job(plan, seed)
            if job.key not in schedule.sources and job.key not in schedule.waiting:
                stored = store.get(
                    job.key, hunters=job.team.hunters, task=job.team.task, grid_size=job.game.grid_size
                )
                if stored is not None:
                    schedule.sources[job.key] = stored.q_tables
                else:
                    schedule.waiting[job.key] = []
                    schedule.jobs.append(job)
            if job.key in schedule.sources:
                tables = schedule.sources[job.key]
                targets.append(_target_job(plan, seed, "with_transfer", tables, keep, keys[number]))
            else:
                schedule.waiting[job.key].append((number, seed))
    schedule.jobs.extend(targets)
    return schedule


def run_plans(
    plans: Sequence[ExperimentPlan],
    run_dirs: Sequence[RunDirectory],
    *,
    store: KnowledgeStore | RepositoryStore,
    backend: Backend,
    progress: Progress | None = None,
    on_source: Callable[[SourceJob, Outcome], None] | None = None,
    lanes: Sequence[int] | None = None,
) -> None:
    """Run every missing job of ``plans`` (their run directories already prepared) with ``backend``.

    Finished target runs are written to their run directory at once; learned sources go to ``store``.
    ``lanes``: per plan, the most runs a worker interleaves (default 1: every run alone); a source's
    seeds take the lanes of the first plan that learns it.
    """
    schedule = _plan_jobs(plans, run_dirs, store)
    if progress:
        _start_progress(progress, schedule, plans, run_dirs)
    most = _lane_limits(plans, lanes or [1] * len(plans))
    running: dict[Any, tuple[Job, ...]] = {}

    def submit(jobs: Sequence[Job]) -> None:
        for group in lane_groups(jobs, most):
            running[backend.submit(execute_lanes, group)] = group

    submit(schedule.jobs)
    by_key = dict(zip(keys := condition_keys(plans), run_dirs, strict=True))
    try:
        while running:
            for handle in backend.wait_any(list(running)):
                group, outcomes = running.pop(handle), backend.result(handle)
                follow: list[Job] = []
                for job, outcome in zip(group, outcomes, strict=True):
                    if isinstance(job, SourceJob):
                        _source_done(job, outcome, schedule, on_source)
                        keep = isinstance(store, RepositoryStore)
                        for number, seed in schedule.waiting.pop(job.key, []):
                            plan, tables, key = plans[number], outcome.q_tables, keys[number]
                            follow.append(_target_job(plan, seed, "with_transfer", tables, keep, key))
                    else:
                        by_key[job.condition].write_seed(_seed_result(job, outcome))
                        _publish_target(job, outcome, plans[keys.index(job.condition)], store)
                    if progress:
                        progress.advance(job.label, job.episodes, seeds_done(plans, run_dirs))
                submit(follow)
    except BaseException:  # Ctrl-C, SIGTERM or a failed job: stop the workers, keep what is written
        backend.close(abort=True)
        raise
    backend.close()


def _start_progress(
    progress: Progress, schedule: _Schedule, plans: Sequence[ExperimentPlan], run_dirs: Sequence[RunDirectory]
) -> None:
    n_with_waiting = sum(len(v) for v in schedule.waiting.values())
    total_runs = len(schedule.jobs) + n_with_waiting
    total_episodes = sum(job.episodes for job in schedule.jobs) + sum(
        plans[number].config.episodes for waiting in schedule.waiting.values() for number, _ in waiting
    )
    total_seeds = sum(len(plan.seeds) for plan in plans)
    progress.start(total_runs, total_episodes, total_seeds, seeds_done(plans, run_dirs))


def _lane_limits(plans: Sequence[ExperimentPlan], lanes: Sequence[int]) -> dict[str, int]:
    """The most lanes per :func:`lane_key`: a plan's for its targets and, first come, its source's seeds."""
    most: dict[str, int] = {}
    for plan, key, count in zip(plans, condition_keys(plans), lanes, strict=True):
        most[key] = count
        if plan.source is not None:
            most.setdefault(lane_key(source_job(plan, 0)), count)
    return most


def _publish_target(job: TargetJob, outcome: Outcome, plan: ExperimentPlan, store: Any) -> None:
    """With ``kcf run --repo``: push the target run's tables, with the lineage of the reused knowledge."""
    if isinstance(store, RepositoryStore) and outcome.q_tables:
        source_key = selection_key(plan) if plan.selected else source_job(plan, job.seed).key
        store.publish_target(job, outcome.q_tables, plan.directions, source_key, outcome.steps)


def _seed_result(job: TargetJob, outcome: Outcome) -> SeedResult:
    return SeedResult(
        job.arm, job.seed, job.run_seed, outcome.steps, outcome.capped, outcome.elapsed_s, outcome.agent_steps
    )


def _source_done(
    job: SourceJob, outcome: Outcome, schedule: _Schedule, on_source: Callable[..., None] | None
) -> None:
    schedule.store.put(
        job.key,
        description={**job.description, "label": job.label},
        extra={"elapsed_s": outcome.elapsed_s, "capped": outcome.capped, "agent_steps": outcome.agent_steps},
        q_tables=outcome.q_tables,
        hunters=job.team.hunters,
        task=job.team.task,
        grid_size=job.game.grid_size,
        steps=outcome.steps,
    )
    schedule.sources[job.key] = outcome.q_tables
    if on_source:
        on_source(job, outcome)


def default_knowledge_root(run_dir: Path) -> Path:
    """The knowledge store beside the run directories: ``<parent of RUN_DIR>/knowledge``."""
    return Path(run_dir).resolve().parent / "knowledge"


def run_experiments(
    plans: Sequence[ExperimentPlan],
    run_paths: Sequence[Path | RunDirectory],
    *,
    knowledge_root: Path | None = None,
    backend: BackendName = "local",
    jobs: int = 1,
    address: str | None = None,
    resume: bool = False,
    force: bool = False,
    progress: Progress | None = None,
    lanes: int | None = None,
    repository: Any = None,
) -> list[Path]:
    """Prepare the run directories, run what is missing, write curves and metrics; returns the run
    directories.

    The report is not written here: load the runs (:func:`kcf.experiment.load_runs`) and hand them to
    :func:`kcf.results.write_report`, as ``kcf run`` does (holding the run directories' locks throughout).

    Args:
        plans: resolved experiments (:func:`kcf.experiment.plan.load_plans`); sweep points share a name.
        run_paths: one run directory per plan (a path, or a :class:`RunDirectory` the caller may hold).
        knowledge_root: the knowledge store (default: ``knowledge/`` beside the first run directory).
        backend, jobs, address: where the jobs run (:func:`make_backend`).
        resume, force: what to do with existing run directories (:meth:`RunDirectory.prepare`).
        lanes: the most runs a worker interleaves (default: :func:`choose_lanes` decides, by table size).
        repository: a knowledge repository (``kcf.knowledge.Repository.open``) to pull source knowledge
            from and publish every learned table to, with its lineage, instead of the knowledge store; an
            experiment with ``source: {select: repository}`` selects from it (else from its ``source.repo``).
    """
    paths = [str(Path(path.path if isinstance(path, RunDirectory) else path).resolve()) for path in run_paths]
    if len(set(paths)) != len(paths):
        raise ConfigError(f"two experiments share a run directory: {paths}", element="--out")
    if backend == "ray" and address:
        check_reachable(address)  # before anything is written
    plans = select_sources(plans, repository)  # before anything is written: nothing to select stops here
    check_plans(plans, backend=backend, jobs=jobs)  # the runs fit in memory: before anything is written
    choices = choose_lanes(plans, backend=backend, jobs=jobs, most=lanes)
    run_dirs = [path if isinstance(path, RunDirectory) else RunDirectory(path) for path in run_paths]
    with locked(run_dirs):  # every directory, before any is prepared: a second writer changes nothing
        for plan, run_dir in zip(plans, run_dirs, strict=True):
            run_dir.prepare(plan, resume=resume, force=force)
        store = store_for(plans, repository, knowledge_root or default_knowledge_root(run_dirs[0].path))
        chosen = make_backend(backend, jobs, address)
        counts = [choice.lanes for choice in choices]
        run_plans(plans, run_dirs, store=store, backend=chosen, progress=progress, lanes=counts)
        for plan, run_dir in zip(plans, run_dirs, strict=True):
            run_dir.finalize(plan)
    return [run_dir.path for run_dir in run_dirs]
