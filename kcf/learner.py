"""Learning runs: the Python API over the compiled kernel.

:func:`learn` takes agent types, a task and mappings already resolved (plain data from :mod:`kcf.model`),
packs them into integer and float arrays once, and runs the whole learning loop in :mod:`kcf.kernel`.
:func:`simulate` does the same from names, through the ontology knowledge base.

>>> from kcf.config import GameConfig
>>> result = simulate(task="2v1", hunters=("hunter1", "hunter2"), episodes=20, seed=1,
...                   game=GameConfig.preset("calibrated"))  # doctest: +SKIP
>>> result.steps.shape  # doctest: +SKIP
(20,)
"""

from __future__ import annotations

import math
import numbers
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kcf.config import GameConfig, LearningConfig, check_names
from kcf.errors import ConfigError, KnowledgeError, MappingError
from kcf.game import Rules, build_rules
from kcf.model import AgentType, Mapping, TaskSpec
from kcf.rng import new_state

METRIC_CODES = {"chebyshev": 0, "manhattan": 1, "euclidean": 2}


@dataclass(frozen=True)
class TransferSource:
    """Knowledge reused by one hunter through eq. 8.

    Attributes:
        q_table: the source agent's Q-table, shape (source n_states, source n_actions); read only.
        mapping: χ_S, χ_A from the source agent/task to the target hunter/task.
        tau: τ of eq. 8 for this source; None uses ``LearningConfig.tau``.
    """

    q_table: NDArray[np.float32]
    mapping: Mapping
    tau: float | None = None


@dataclass(frozen=True)
class HunterSetup:
    """One learning hunter: its agent type and the knowledge it reuses (none: learning from scratch).

    Attributes:
        agent: its agent type.
        sources: knowledge reused through eq. 8 (read only).
        initial_q: its own earlier Q-table to continue learning from (copied; default: all ``q0``).
    """

    agent: AgentType
    sources: tuple[TransferSource, ...] = ()
    initial_q: NDArray[np.float32] | None = None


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
class CheckedSource:
    """A transfer source after validation: contiguous float32 table, τ resolved, aggregation chosen."""

    q_table: NDArray[np.float32]
    mapping: Mapping
    tau: float
    use_max: bool


def check_sources(
    task: TaskSpec, hunters: Sequence[HunterSetup], game: GameConfig, learning: LearningConfig
) -> list[list[CheckedSource]]:
    """Validate every hunter's transfer sources against its agent type, the task and the grid.

    Raises:
        ConfigError: a τ outside (0, 1) (or not a number), or Σ τ >= 1 for one hunter.
        MappingError: a mapping for another agent or task, or with malformed index arrays.
        KnowledgeError: a source Q-table whose shape does not fit the mapping, or holding NaN or infinity.
    """
    n_cells = game.grid_size**2
    checked = []
    for number, setup in enumerate(hunters):
        where = f"hunters[{number}] ({setup.agent.name})"
        result = []
        for source in setup.sources:
            tau = learning.tau if source.tau is None else source.tau
            if not isinstance(tau, numbers.Real) or not 0.0 < tau < 1.0:
                raise ConfigError(f"τ = {tau!r} must lie in (0, 1)", element=f"{where}.tau")
            _check_mapping(source.mapping, setup.agent, task, where)
            table = np.ascontiguousarray(source.q_table, dtype=np.float32)
            n_slots = source.mapping.n_source_slots
            expected_states = n_cells * (n_cells + 1) ** (n_slots - 1)
            needed_actions = int(source.mapping.action_sources.max(initial=-1)) + 1
            if (
                table.ndim != 2
                or table.shape[0] != expected_states
                or table.shape[1] < max(needed_actions, 1)
            ):
                raise KnowledgeError(
                    f"source Q-table of {source.mapping.source_agent} has shape {table.shape}; the mapping "
                    f"needs "
                    f"({expected_states}, >= {needed_actions}) ({n_slots} slots on a {game.grid_size}x"
                    f"{game.grid_size} grid)",
                    element=where,
                )
            _check_finite(table, f"source Q-table of {source.mapping.source_agent}", where)
            result.append(CheckedSource(table, source.mapping, float(tau), learning.aggregation == "max"))
        total = 0.0
        for source in result:
            total += source.tau
        if result and total >= 1.0:
            raise ConfigError(
                f"the τ of its sources sum to {total:g}; they must sum to less than 1", element=where
            )
        checked.append(result)
    return checked


def initial_tables(
    task: TaskSpec, hunters: Sequence[HunterSetup], game: GameConfig
) -> list[NDArray[np.float32] | None]:
    """Every hunter's ``initial_q`` as float32, checked against its spaces (KnowledgeError if not)."""
    tables: list[NDArray[np.float32] | None] = []
    for number, setup in enumerate(hunters):
        if setup.initial_q is None:
            tables.append(None)
            continue
        table = np.asarray(setup.initial_q, dtype=np.float32)
        expected = (task.n_states(game.grid_size), setup.agent.n_actions)
        if table.shape != expected:
            raise KnowledgeError(
                f"initial Q-table has shape {table.shape}; {setup.agent.name} in {task.name} on a "
                f"{game.grid_size}x{game.grid_size} grid needs {expected}",
                element=f"hunters[{number}] ({setup.agent.name})",
            )
        _check_finite(table, "initial Q-table", f"hunters[{number}] ({setup.agent.name})")
        tables.append(table)
    return tables


def _check_finite(table: NDArray[np.float32], what: str, where: str) -> None:
    """NaN or infinity in a table would silently freeze Boltzmann selection (eq. 3) on the first action."""
    bad = table.size - int(np.count_nonzero(np.isfinite(table)))
    if bad:
        raise KnowledgeError(f"{what} holds {bad} value(s) that are NaN or infinite", element=where)


def check_run(learning: LearningConfig, episodes: int) -> None:
    """Episodes a whole number >= 0, and α, γ, r, T, Q0 finite (float32-representable for Q0).

    Raises:
        ConfigError: naming the value.
    """
    if isinstance(episodes, bool) or not isinstance(episodes, numbers.Integral) or episodes < 0:
        raise ConfigError(f"episodes must be a whole number >= 0, got {episodes!r}", element="episodes")
    for name in ("alpha", "gamma", "reward", "temperature", "q0"):
        value = getattr(learning, name)
        if not math.isfinite(value) or (name == "q0" and abs(value) > float(np.finfo(np.float32).max)):
            raise ConfigError(f"{name} = {value!r} must be a finite number", element=name)


def _check_mapping(mapping: Mapping, agent: AgentType, task: TaskSpec, where: str) -> None:
    if mapping.target_agent != agent.name or mapping.target_task != task.name:
        raise MappingError(
            f"mapping targets {mapping.target_agent}/{mapping.target_task}, not {agent.name}/{task.name}",
            element=where,
        )
    combos, weights = mapping.state_combos, mapping.state_weights
    if (
        mapping.action_sources.shape[0] != agent.n_actions
        or mapping.action_weights.shape != mapping.action_sources.shape
    ):
        raise MappingError(f"action arrays do not have {agent.n_actions} rows", element=where)
    if combos.ndim != 2 or combos.shape[0] == 0 or weights.shape != (combos.shape[0],):
        raise MappingError(
            "state_combos must be (n_combos, n_source_slots) with one weight per combo", element=where
        )
    if (combos[:, 0] != 0).any() or (combos < -1).any() or (combos >= len(task.slots)).any():
        raise MappingError(
            "every state combo must fill source slot 0 (self) from target slot 0 and use target slots or -1",
            element=where,
        )


def _check_memory(n_bytes: int, task: TaskSpec, game: GameConfig) -> None:
    """A ConfigError (not a MemoryError traceback) when the Q-tables cannot fit in this machine's memory."""
    try:
        physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return
    if n_bytes > physical:
        raise ConfigError(
            f"the Q-tables of task {task.name} on a {game.grid_size}x{game.grid_size} grid need "
            f"{n_bytes / 2**30:.1f} GiB; this machine has {physical / 2**30:.1f} GiB",
            element="grid_size",
        )


def pack_rules(rules: Rules) -> dict[str, Any]:
    """The integer arrays of the game rules for :func:`kcf.kernel.run_learning`."""
    agents = rules.agents
    max_actions = max(agent.n_actions for agent in agents)
    moves = np.zeros((5, len(agents), max_actions), dtype=np.int64)
    for i, agent in enumerate(agents):
        for spec in agent.actions:
            moves[:, i, spec.index] = (spec.dx, spec.dy, spec.path_steps, *spec.unit_step)
    agents_int = np.array(
        [
            (a.n_actions, METRIC_CODES[metric], radius)
            for a, (metric, radius) in zip(agents, rules.sights, strict=True)
        ],
        dtype=np.int64,
    )
    game_int = np.array(
        [
            rules.grid_size,
            rules.n_hunters,
            rules.adjacency,
            rules.capture_each_move,
            rules.prey_policy == "flee",
            rules.prey_choose_free,
            rules.all_or_nothing,
            rules.step_cap,
            len(rules.task.slots),
        ],
        dtype=np.int64,
    )
    return {
        "agents_int": agents_int,
        "moves": moves,
        "slot_agents": np.array(rules.slot_agents, dtype=np.int64),
        "starts": np.array(rules.starts, dtype=np.int64),
        "game_int": game_int,
    }


def pack_transfer(sources: list[list[CheckedSource]], max_actions: int) -> tuple[NDArray[Any], ...]:
    """The eq. 8 arrays: per hunter its source range and 1 - Σ τ; per source offsets, τ, combos, χ_A."""
    flat = [source for per_hunter in sources for source in per_hunter]
    n_sources = max(len(flat), 1)
    max_combos = max([s.mapping.state_combos.shape[0] for s in flat] or [1])
    max_slots = max([s.mapping.n_source_slots for s in flat] or [1])
    max_matches = max([s.mapping.action_sources.shape[1] for s in flat] or [1])
    hunter_sources = np.zeros((len(sources), 2), dtype=np.int64)
    keep = np.ones(len(sources), dtype=np.float64)
    source_int = np.zeros((n_sources, 4), dtype=np.int64)
    source_float = np.zeros((n_sources, 2), dtype=np.float64)
    combos = np.full((n_sources, max_combos, max_slots), -1, dtype=np.int64)
    combo_w = np.zeros((n_sources, max_combos), dtype=np.float64)
    act_src = np.full((n_sources, max_actions, max_matches), -1, dtype=np.int64)
    act_w = np.zeros((n_sources, max_actions, max_matches), dtype=np.float64)
    offset = 0
    k = 0
    for hunter, per_hunter in enumerate(sources):
        hunter_sources[hunter] = (k, k + len(per_hunter))
        total = 0.0
        for source in per_hunter:
            total += source.tau
            mapping = source.mapping
            n_combos, n_slots = mapping.state_combos.shape
            source_int[k] = (offset, source.q_table.shape[1], n_slots, n_combos)
            source_float[k] = (source.tau, float(source.use_max))
            combos[k, :n_combos, :n_slots] = mapping.state_combos
            combo_w[k, :n_combos] = mapping.state_weights
            rows, matches = mapping.action_sources.shape
            act_src[k, :rows, :matches] = mapping.action_sources
            act_w[k, :rows, :matches] = mapping.action_weights
            offset += source.q_table.size
            k += 1
        keep[hunter] = 1.0 - total
    src_q = np.concatenate([s.q_table.ravel() for s in flat]) if flat else np.zeros(1, dtype=np.float32)
    return (hunter_sources, keep, source_int, source_float, src_q, combos, combo_w, act_src, act_w)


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
        ConfigError: bad line-up, grid, start cells or τ (see :func:`kcf.game.build_rules` and
            :func:`check_sources`).
        MappingError, KnowledgeError: a transfer source that does not fit.
    """
    from kcf.kernel import run_learning  # compiled on first use (cached on disk)

    check_run(learning, episodes)
    rules = build_rules(task, [setup.agent for setup in hunters], prey, game)
    sources = check_sources(task, hunters, game, learning)
    packed = pack_rules(rules)
    n_states = task.n_states(game.grid_size)
    sizes = [n_states * setup.agent.n_actions for setup in hunters]
    offsets = np.cumsum([0, *sizes[:-1]]).astype(np.int64)
    _check_memory(sum(sizes) * 4, task, game)
    q = np.full(sum(sizes), np.float32(learning.q0), dtype=np.float32)  # pre-touched: every page written
    for table, offset, size in zip(initial_tables(task, hunters, game), offsets, sizes, strict=True):
        if table is not None:
            q[offset : offset + size] = table.ravel()
    transfer = pack_transfer(sources, packed["moves"].shape[2])
    learn_float = np.array(
        [learning.alpha, learning.gamma, learning.reward, learning.temperature, game.prey_flee_probability]
    )
    steps = np.zeros(episodes, dtype=np.int64)
    started, started_cpu = time.perf_counter(), time.thread_time()
    rule_arrays = [packed[key] for key in ("agents_int", "moves", "slot_agents", "starts", "game_int")]
    capped, agent_steps = run_learning(
        q, offsets, *rule_arrays, learn_float, *transfer, episodes, new_state(seed), steps
    )
    elapsed, cpu = time.perf_counter() - started, time.thread_time() - started_cpu
    layout = zip(offsets, sizes, hunters, strict=True)
    tables = [q[o : o + s].reshape(n_states, h.agent.n_actions) for o, s, h in layout]
    return LearningResult(steps, int(capped), tables, elapsed, int(agent_steps), cpu)


def simulate(
    task: str = "2v1",
    hunters: Sequence[str] = ("hunter1", "hunter2"),
    episodes: int = 1000,
    seed: int = 0,
    game: GameConfig | None = None,
    learning: LearningConfig | None = None,
    kb: Any = None,
    prey: str = "prey",
) -> LearningResult:
    """Learn from names: agent types and the task are read from the knowledge base (the ontologies).

    Args:
        task: task name (``kcf:taskName``).
        hunters: hunter agent-type names in acting order.
        episodes: number of episodes.
        seed: RNG seed.
        game: game rules (default :class:`GameConfig`).
        learning: learning parameters (default :class:`LearningConfig`).
        kb: a :class:`kcf.oitm.KnowledgeBase`; loaded from the shipped ontologies when None.
        prey: the prey's agent-type name.

    Raises:
        UnknownNameError: an agent type or task the ontology does not define.
        ConfigError: ``hunters`` given as one string, or what :func:`learn` refuses.
    """
    if isinstance(hunters, str):
        raise ConfigError(f"hunters must be a list of names, not the string {hunters!r}", element="hunters")
    if kb is None:
        from kcf.oitm import load_knowledge_base

        kb = load_knowledge_base()
    check_names(game or GameConfig(), kb.agent_types, kb.tasks)
    setups = [HunterSetup(kb.agent(name)) for name in hunters]
    return learn(
        kb.task(task),
        setups,
        kb.agent(prey),
        game or GameConfig(),
        learning or LearningConfig(),
        episodes,
        seed,
    )
