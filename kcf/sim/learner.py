"""The learning call: the Python API over the compiled kernel.

:func:`learn` takes agent types, a task and transfer setups built from mappings already resolved (plain data
from :mod:`kcf.model` and :mod:`kcf.sim.transfer`), checks them, packs them into arrays once
(:mod:`kcf.sim.packing`) and runs the whole learning loop in :mod:`kcf.sim.kernel`; :func:`learn_lanes`
does the same for several runs interleaved in one loop. Learning from names, through the ontologies, is
:func:`kcf.experiment.simulate`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from kcf.config import GameConfig, LearningConfig
from kcf.errors import ConfigError
from kcf.model import AgentType, TaskSpec
from kcf.sim import memory
from kcf.sim.arrays import (
    CAPPED,
    CLOCK_FIELDS,
    TURNS,
    Board,
    GameArrays,
    LearnerState,
    LearningParams,
    Scratch,
    TransferArrays,
)
from kcf.sim.game import Rules, build_rules
from kcf.sim.packing import (
    new_board,
    new_scratch,
    pack_lanes,
    pack_learning,
    pack_rules,
    pack_transfer,
)
from kcf.sim.rng import new_state
from kcf.sim.transfer import (
    CheckedSource,
    HunterSetup,
    TransferSource,
    check_run,
    check_sources,
    initial_tables,
)

__all__ = ["HunterSetup", "LearningResult", "LearningRun", "TransferSource", "learn", "learn_lanes"]


@dataclass(frozen=True)
class LearningResult:
    """The outcome of a learning run.

    Attributes:
        steps: steps (rounds) of every episode, int64; a capped episode counts ``GameConfig.step_cap``.
        capped: number of episodes that hit the step cap uncaptured.
        q_tables: one float32 table per hunter, shape (task.n_states(N), agent.n_actions).
        elapsed_s: wall time of the learning loop.
        agent_steps: hunter turns played (one turn = observe, update, select, move).
        cpu_s: CPU time of the learning loop's thread (unaffected by other processes waiting for the core).
    """

    steps: NDArray[np.int64]
    capped: int
    q_tables: list[NDArray[np.float32]]
    elapsed_s: float
    agent_steps: int
    cpu_s: float = 0.0

    @property
    def agent_steps_per_s(self) -> float:
        return self.agent_steps / self.elapsed_s if self.elapsed_s > 0 else float("inf")


@dataclass(frozen=True)
class LearningRun:
    """The inputs of one learning run, as :func:`learn` takes them (:func:`learn_lanes` takes several)."""

    task: TaskSpec
    hunters: Sequence[HunterSetup]
    prey: AgentType
    game: GameConfig
    learning: LearningConfig
    episodes: int
    seed: int


@dataclass(frozen=True)
class _Checked:
    """A run after every check, before any allocation: what its lane needs."""

    run: LearningRun
    rules: Rules
    sources: list[list[CheckedSource]]
    sizes: list[int]  # float32 entries of each hunter's Q-table

    @property
    def n_bytes(self) -> int:
        """The run's largest allocations: its Q-tables, the packed copy of its sources, its curve and its τ
        schedule (if any)."""
        copied = sum(source.q_table.size for hunter in self.sources for source in hunter)
        scheduled = any(source.schedule is not None for hunter in self.sources for source in hunter)
        return 4 * (sum(self.sizes) + copied) + 8 * self.run.episodes * (1 + scheduled)


def _check(run: LearningRun) -> _Checked:
    """Validate one run (see :func:`learn` for what is refused)."""
    check_run(run.learning, run.episodes)
    rules = build_rules(run.task, [setup.agent for setup in run.hunters], run.prey, run.game)
    sources = check_sources(run.task, run.hunters, run.game, run.learning, run.episodes)
    n_states = run.task.n_states(run.game.grid_size)
    return _Checked(run, rules, sources, [n_states * setup.agent.n_actions for setup in run.hunters])


def _check_memory(runs: Sequence[_Checked]) -> None:
    """A ConfigError (not a MemoryError traceback, nor the machine swapping) when the runs' Q-tables, the
    packed copies of their transferred sources and their curves do not fit together in the memory available
    now (:func:`kcf.sim.memory.available_memory`, less its margin)."""
    first = runs[0].run
    curve_bytes = 8 * sum(checked.run.episodes for checked in runs)
    total = sum(checked.n_bytes for checked in runs)
    what = f"the Q-tables of task {first.task.name} on a {first.game.grid_size}x{first.game.grid_size} grid"
    if len(runs) > 1:
        what = f"{what} ({len(runs)} runs interleaved)"
    if 100 * curve_bytes >= total - curve_bytes:  # the curves are not negligible: name them
        episodes = max(checked.run.episodes for checked in runs)
        what += f" and {'curves' if len(runs) > 1 else 'a curve'} of {episodes:,} episodes"
    problem = memory.shortfall(total, what, memory.available_memory())
    if problem:
        raise ConfigError(problem, element="grid_size" if total >= 2 * curve_bytes else "episodes")


Lane = tuple[GameArrays, LearningParams, TransferArrays, LearnerState, Board, Scratch]
"""The arguments of :func:`kcf.sim.kernel.run_learning` for one run."""


def _lane(checked: _Checked, q: NDArray[np.float32], steps: NDArray[np.int64]) -> Lane:
    """Fill the kernel's structures of one checked run; ``q`` and ``steps`` are its (uninitialised) Q-tables
    and curve, allocated by the caller."""
    run, sizes = checked.run, checked.sizes
    game_arrays = pack_rules(checked.rules)
    offsets = np.cumsum([0, *sizes[:-1]]).astype(np.int64)
    q[:] = np.float32(run.learning.q0)  # pre-touched: every page written
    initial = initial_tables(run.task, run.hunters, run.game)
    for table, offset, size in zip(initial, offsets, sizes, strict=True):
        if table is not None:
            q[offset : offset + size] = table.ravel()
    transfer = pack_transfer(checked.sources, game_arrays.moves.shape[2])
    previous, clock = np.full(len(run.hunters), -1, dtype=np.int64), np.zeros(CLOCK_FIELDS, dtype=np.int64)
    state = LearnerState(q, offsets, previous, new_state(run.seed), steps, clock)
    scratch = new_scratch(game_arrays, transfer.combos.shape[1])
    return game_arrays, pack_learning(run.learning), transfer, state, new_board(game_arrays), scratch


def _result(checked: _Checked, state: LearnerState, elapsed: float, cpu: float) -> LearningResult:
    n_states = checked.run.task.n_states(checked.run.game.grid_size)
    layout = zip(state.q_offset, checked.sizes, checked.run.hunters, strict=True)
    tables = [state.q[o : o + s].reshape(n_states, h.agent.n_actions) for o, s, h in layout]
    capped, turns = int(state.clock[CAPPED]), int(state.clock[TURNS])
    return LearningResult(state.steps, capped, tables, elapsed, turns, cpu)


def learn(
    task: TaskSpec,
    hunters: Sequence[HunterSetup],
    prey: AgentType,
    game: GameConfig,
    learning: LearningConfig,
    episodes: int,
    seed: int,
) -> LearningResult:
    """Learn ``episodes`` episodes of the pursuit game; the same seed gives the bitwise-same result.

    Raises:
        ConfigError: bad line-up, grid, start cells or τ (see :func:`kcf.sim.game.build_rules` and
            :func:`check_sources`), or tables that do not fit in the memory available.
        MappingError, KnowledgeError: a transfer source that does not fit.
    """
    from kcf.sim.kernel import run_learning  # compiled on first use (cached on disk)

    checked = _check(LearningRun(task, hunters, prey, game, learning, episodes, seed))
    _check_memory([checked])
    q, steps = np.empty(sum(checked.sizes), dtype=np.float32), np.zeros(episodes, dtype=np.int64)
    lane = _lane(checked, q, steps)
    started, started_cpu = time.perf_counter(), time.thread_time()
    run_learning(*lane)
    return _result(checked, lane[3], time.perf_counter() - started, time.thread_time() - started_cpu)


def learn_lanes(runs: Sequence[LearningRun]) -> list[LearningResult]:
    """Learn several independent runs interleaved in one compiled loop (:func:`kcf.sim.kernel.run_lanes`).

    The runs share the task, the agent types, the game rules and the learning parameters; each has its own
    transfer sources, initial tables, seed and number of episodes. Each result is bit for bit what
    :func:`learn` returns for that run alone, only sooner: the runs' memory accesses overlap. Every run is
    checked, and all their tables together against the memory available, before any is allocated. A
    result's ``elapsed_s`` and ``cpu_s`` are the group's, shared out in proportion to its agent-steps.

    Raises:
        ConfigError, MappingError, KnowledgeError: as :func:`learn`, for the first run refused; a
            ConfigError for runs with other rules or learning parameters than the first.
    """
    from kcf.sim.kernel import run_lanes  # compiled on first use (cached on disk)

    if not runs:
        return []
    checked = [_check(run) for run in runs]
    _check_memory(checked)
    q = np.empty(sum(sum(one.sizes) for one in checked), dtype=np.float32)
    steps = np.zeros(sum(one.run.episodes for one in checked), dtype=np.int64)
    q_start = np.cumsum([0, *(sum(one.sizes) for one in checked)])
    steps_start = np.cumsum([0, *(one.run.episodes for one in checked)])
    lanes = [
        _lane(one, q[q_start[i] : q_start[i + 1]], steps[steps_start[i] : steps_start[i + 1]])
        for i, one in enumerate(checked)
    ]
    _check_shared(lanes)
    group = pack_lanes(*lanes[0][:2], [lane[2] for lane in lanes], [lane[3] for lane in lanes], q, steps)
    started, started_cpu = time.perf_counter(), time.thread_time()
    run_lanes(group)
    elapsed, cpu = time.perf_counter() - started, time.thread_time() - started_cpu
    states = [lane[3]._replace(clock=clock) for lane, clock in zip(lanes, group.state.clock, strict=True)]
    share = 1 / max(1, sum(int(state.clock[TURNS]) for state in states))
    return [
        _result(one, state, elapsed * share * state.clock[TURNS], cpu * share * state.clock[TURNS])
        for one, state in zip(checked, states, strict=True)
    ]


def _check_shared(lanes: Sequence[Lane]) -> None:
    """Lanes interleaved in one loop read one set of rules and learning parameters."""
    game, learning = lanes[0][0], lanes[0][1]
    for number, (other_game, other_learning, *_) in enumerate(lanes):
        same_game = all(np.array_equal(mine, theirs) for mine, theirs in zip(game, other_game, strict=True))
        if not same_game or other_learning != learning:
            raise ConfigError(
                f"runs[{number}] has other rules or learning parameters than runs[0]; "
                "interleaved runs must share them",
                element=f"runs[{number}]",
            )
