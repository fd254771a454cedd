"""The learning call: the Python API over the compiled kernel.

:func:`learn` takes agent types, a task and transfer setups built from mappings already resolved (plain data
from :mod:`kcf.model` and :mod:`kcf.sim.transfer`), checks them, packs them into arrays once
(:mod:`kcf.sim.packing`) and runs the whole learning loop in :mod:`kcf.sim.kernel`. Learning from names,
through the ontologies, is :func:`kcf.experiment.simulate`.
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
from kcf.sim.arrays import LearnerState
from kcf.sim.game import build_rules
from kcf.sim.packing import new_board, new_scratch, pack_learning, pack_rules, pack_transfer
from kcf.sim.rng import new_state
from kcf.sim.transfer import (
    CheckedSource,
    HunterSetup,
    TransferSource,
    check_run,
    check_sources,
    initial_tables,
)

__all__ = ["HunterSetup", "LearningResult", "TransferSource", "learn"]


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


def _check_memory(
    sizes: Sequence[int],
    sources: Sequence[Sequence[CheckedSource]],
    episodes: int,
    task: TaskSpec,
    game: GameConfig,
) -> None:
    """A ConfigError (not a MemoryError traceback, nor the machine swapping) when the Q-tables (``sizes``
    float32 entries per hunter, plus the packed copy of the transferred ``sources``) and the curve of
    ``episodes`` do not fit in the memory available now (:func:`kcf.sim.memory.available_memory`)."""
    table_bytes = 4 * (sum(sizes) + sum(source.q_table.size for hunter in sources for source in hunter))
    what = f"the Q-tables of task {task.name} on a {game.grid_size}x{game.grid_size} grid"
    if 8 * episodes * 100 >= table_bytes:  # the curve is not negligible: name it
        what += f" and a curve of {episodes:,} episodes"
    problem = memory.shortfall(table_bytes + 8 * episodes, what, memory.available_memory())
    if problem:
        raise ConfigError(problem, element="grid_size" if table_bytes >= 8 * episodes else "episodes")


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
            :func:`check_sources`).
        MappingError, KnowledgeError: a transfer source that does not fit.
    """
    from kcf.sim.kernel import run_learning  # compiled on first use (cached on disk)

    check_run(learning, episodes)
    rules = build_rules(task, [setup.agent for setup in hunters], prey, game)
    sources = check_sources(task, hunters, game, learning)
    game_arrays = pack_rules(rules)
    n_states = task.n_states(game.grid_size)
    sizes = [n_states * setup.agent.n_actions for setup in hunters]
    offsets = np.cumsum([0, *sizes[:-1]]).astype(np.int64)
    _check_memory(sizes, sources, episodes, task, game)
    q = np.full(sum(sizes), np.float32(learning.q0), dtype=np.float32)  # pre-touched: every page written
    for table, offset, size in zip(initial_tables(task, hunters, game), offsets, sizes, strict=True):
        if table is not None:
            q[offset : offset + size] = table.ravel()
    transfer = pack_transfer(sources, game_arrays.moves.shape[2])
    steps = np.zeros(episodes, dtype=np.int64)
    state = LearnerState(q, offsets, np.full(len(hunters), -1, dtype=np.int64), new_state(seed), steps)
    params, board = pack_learning(learning), new_board(game_arrays)
    scratch = new_scratch(game_arrays, transfer.combos.shape[1])
    started, started_cpu = time.perf_counter(), time.thread_time()
    capped, agent_steps = run_learning(game_arrays, params, transfer, state, board, scratch, episodes)
    elapsed, cpu = time.perf_counter() - started, time.thread_time() - started_cpu
    layout = zip(offsets, sizes, hunters, strict=True)
    tables = [q[o : o + s].reshape(n_states, h.agent.n_actions) for o, s, h in layout]
    return LearningResult(steps, int(capped), tables, elapsed, int(agent_steps), cpu)
