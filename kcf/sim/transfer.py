"""Transfer setups and their checks: what each hunter reuses through eq. 8, validated before any learning.

:class:`HunterSetup` and :class:`TransferSource` are what a caller builds from resolved mappings
(:class:`kcf.model.Mapping`) and source Q-tables; :func:`check_sources` turns them into
:class:`CheckedSource` (contiguous float32 table, τ resolved, aggregation chosen) or refuses them with an
error naming the hunter.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from kcf.config.rules import GameConfig, LearningConfig, check_tau, check_tau_sum
from kcf.config.schedule import tau_peak
from kcf.errors import ConfigError, KnowledgeError, MappingError
from kcf.model import AgentType, Mapping, TaskSpec


@dataclass(frozen=True)
class TransferSource:
    """Knowledge reused by one hunter through eq. 8.

    Attributes:
        q_table: the source agent's Q-table, shape (source n_states, source n_actions); read only.
        mapping: χ_S, χ_A from the source agent/task to the target hunter/task.
        tau: τ of eq. 8 for this source, a constant; None uses ``LearningConfig.tau`` (a constant or a
            schedule).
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
class CheckedSource:
    """A transfer source after validation: contiguous float32 table, τ resolved, aggregation chosen.

    ``schedule`` holds τ of every episode when ``learning.tau`` is a schedule (:mod:`kcf.config.schedule`)
    and the source takes it; ``tau`` is then the schedule's peak. None: τ is the constant ``tau``.
    """

    q_table: NDArray[np.float32]
    mapping: Mapping
    tau: float
    use_max: bool
    schedule: NDArray[np.float64] | None = None


def source_tau(source: CheckedSource, episode: int) -> float:
    """τ of ``source`` in episode ``episode`` (0-based) of the run."""
    return source.tau if source.schedule is None else float(source.schedule[episode])


def check_sources(
    task: TaskSpec,
    hunters: Sequence[HunterSetup],
    game: GameConfig,
    learning: LearningConfig,
    episodes: int = 0,
) -> list[list[CheckedSource]]:
    """Validate every hunter's transfer sources against its agent type, the task and the grid.

    A source without its own τ takes ``learning.tau``; when that is a schedule, its values over the run's
    ``episodes`` are computed here, once (one array shared by every such source).

    Raises:
        ConfigError: a τ outside (0, 1) (or not a number), or Σ τ >= 1 for one hunter.
        MappingError: a mapping for another agent or task, or with malformed index arrays.
        KnowledgeError: a source Q-table whose shape does not fit the mapping, or holding NaN or infinity.
    """
    n_cells = game.grid_size**2
    scheduled, schedule = _shared_schedule(hunters, learning, episodes)
    checked = []
    for number, setup in enumerate(hunters):
        where = f"hunters[{number}] ({setup.agent.name})"
        result = []
        for source in setup.sources:
            own = source.tau is not None or not scheduled
            tau = check_tau(tau_peak(learning.tau if source.tau is None else source.tau), f"{where}.tau")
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
            use_max = learning.aggregation == "max"
            result.append(CheckedSource(table, source.mapping, tau, use_max, None if own else schedule))
        check_tau_sum([source.tau for source in result], where)
        checked.append(result)
    return checked


def _shared_schedule(
    hunters: Sequence[HunterSetup], learning: LearningConfig, episodes: int
) -> tuple[bool, NDArray[np.float64] | None]:
    """Whether ``learning.tau`` is a schedule, and its values over the run if a source takes it."""
    scheduled = not isinstance(learning.tau, numbers.Real)
    takes = any(source.tau is None for setup in hunters for source in setup.sources)
    return scheduled, learning.tau.values(episodes) if scheduled and takes else None  # type: ignore[union-attr]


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
