"""Array packing: the game rules, the learning parameters and the eq. 8 transfer setups as the named
structures of :mod:`kcf.sim.arrays`, and the kernel's work space.

Done once per learning run; :mod:`kcf.sim.kernel` sees only what these functions return.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kcf.config import LearningConfig
from kcf.sim.arrays import (
    AGENT_COLUMNS,
    DX,
    DY,
    MOVE_PLANES,
    N_ACTIONS,
    N_COMBOS,
    N_SOURCE_SLOTS,
    PATH_STEPS,
    ROW_LENGTH,
    SCHEDULED,
    SIGHT_METRIC,
    SIGHT_RADIUS,
    SOURCE_COLUMNS,
    TABLE_OFFSET,
    UNIT_DX,
    UNIT_DY,
    USE_MAX,
    Board,
    GameArrays,
    LaneGroup,
    LearnerState,
    LearningParams,
    Scratch,
    TransferArrays,
)
from kcf.sim.game import Rules
from kcf.sim.transfer import CheckedSource, source_tau
from kcf.vocabulary import SIGHT_METRIC_CODES


def pack_rules(rules: Rules) -> GameArrays:
    """The game rules for :func:`kcf.sim.kernel.run_learning`."""
    agents = rules.agents
    max_actions = max(agent.n_actions for agent in agents)
    moves = np.zeros((MOVE_PLANES, len(agents), max_actions), dtype=np.int64)
    table = np.zeros((len(agents), AGENT_COLUMNS), dtype=np.int64)
    for i, (agent, (metric, radius)) in enumerate(zip(agents, rules.sights, strict=True)):
        table[i, N_ACTIONS], table[i, SIGHT_METRIC], table[i, SIGHT_RADIUS] = (
            agent.n_actions,
            SIGHT_METRIC_CODES[metric],
            radius,
        )
        for spec in agent.actions:
            a = spec.index
            moves[DX, i, a], moves[DY, i, a], moves[PATH_STEPS, i, a] = spec.dx, spec.dy, spec.path_steps
            moves[UNIT_DX, i, a], moves[UNIT_DY, i, a] = spec.unit_step
    return GameArrays(
        grid_size=int(rules.grid_size),
        n_hunters=int(rules.n_hunters),
        n_slots=len(rules.task.slots),
        adjacency=int(rules.adjacency),
        capture_each_move=bool(rules.capture_each_move),
        prey_flees=rules.prey_policy == "flee",
        prey_choose_free=bool(rules.prey_choose_free),
        all_or_nothing=bool(rules.all_or_nothing),
        step_cap=int(rules.step_cap),
        prey_flee_probability=float(rules.prey_flee_probability),
        agents=table,
        moves=moves,
        slot_agents=np.array(rules.slot_agents, dtype=np.int64),
        starts=np.array(rules.starts, dtype=np.int64),
    )


def pack_learning(learning: LearningConfig) -> LearningParams:
    """Eq. 1-3's parameters for :func:`kcf.sim.kernel.run_learning`."""
    alpha, gamma, reward = float(learning.alpha), float(learning.gamma), float(learning.reward)
    return LearningParams(alpha, gamma, reward, inverse_temperature=1.0 / float(learning.temperature))


def keep_weight(sources: Sequence[CheckedSource], episode: int = 0) -> float:
    """The weight of the target's own value in eq. 8, ``1 - Σ τ_k`` over one hunter's sources (1 with none),
    in episode ``episode`` (a scheduled τ changes with it).

    The τ are summed in source order, from 0.0, here for the reference
    (:func:`kcf.sim.reference.blend_values`) as in the kernel's loop (:func:`kcf.sim.kernel.blend`): the
    same float.

    >>> from types import SimpleNamespace as Source
    >>> keep_weight([Source(tau=0.3, schedule=None), Source(tau=0.4, schedule=None)]), keep_weight([])
    (0.30000000000000004, 1.0)
    """
    total = 0.0
    for source in sources:
        total += source_tau(source, episode)
    return 1.0 - total


def pack_transfer(sources: list[list[CheckedSource]], max_actions: int) -> TransferArrays:
    """The eq. 8 tables: per hunter its sources; per source τ (or the schedule), its table, combos and χ_A.

    Every scheduled source of a run takes the same schedule (``learning.tau``): one array is packed."""
    flat = [source for per_hunter in sources for source in per_hunter]
    schedules = [source.schedule for source in flat if source.schedule is not None]
    if any(schedule is not schedules[0] for schedule in schedules):
        raise ValueError("the scheduled sources of one run share one schedule (check_sources makes it)")
    n_sources = max(len(flat), 1)
    max_combos = max([s.mapping.state_combos.shape[0] for s in flat] or [1])
    max_slots = max([s.mapping.n_source_slots for s in flat] or [1])
    max_matches = max([s.mapping.action_sources.shape[1] for s in flat] or [1])
    table = np.zeros((n_sources, SOURCE_COLUMNS), dtype=np.int64)
    combos = np.full((n_sources, max_combos, max_slots), -1, dtype=np.int64)
    combo_weights = np.zeros((n_sources, max_combos), dtype=np.float64)
    action_sources = np.full((n_sources, max_actions, max_matches), -1, dtype=np.int64)
    action_weights = np.zeros((n_sources, max_actions, max_matches), dtype=np.float64)
    offset = 0
    for k, source in enumerate(flat):
        mapping = source.mapping
        n_combos, n_slots = mapping.state_combos.shape
        table[k, TABLE_OFFSET], table[k, ROW_LENGTH] = offset, source.q_table.shape[1]
        table[k, N_SOURCE_SLOTS], table[k, N_COMBOS], table[k, USE_MAX] = n_slots, n_combos, source.use_max
        table[k, SCHEDULED] = source.schedule is not None
        combos[k, :n_combos, :n_slots] = mapping.state_combos
        combo_weights[k, :n_combos] = mapping.state_weights
        rows, matches = mapping.action_sources.shape
        action_sources[k, :rows, :matches] = mapping.action_sources
        action_weights[k, :rows, :matches] = mapping.action_weights
        offset += source.q_table.size
    return TransferArrays(
        first_source=np.cumsum([0, *map(len, sources)]).astype(np.int64),
        tau=np.array([s.tau for s in flat] or [0.0], dtype=np.float64),
        schedule=schedules[0] if schedules else np.zeros(1, dtype=np.float64),
        sources=table,
        source_q=np.concatenate([s.q_table.ravel() for s in flat]) if flat else np.zeros(1, dtype=np.float32),
        combos=combos,
        combo_weights=combo_weights,
        action_sources=action_sources,
        action_weights=action_weights,
    )


def new_board(game: GameArrays) -> Board:
    """An empty board (the kernel puts the agents on their start cells at every episode)."""
    n_agents = game.n_hunters + 1
    return Board(np.zeros((n_agents, 2), dtype=np.int64), np.zeros(game.grid_size**2, dtype=np.int64))


def new_scratch(game: GameArrays, max_combos: int = 1) -> Scratch:
    """The work space of one turn, for these rules and sources with up to ``max_combos`` state combos."""
    max_actions = game.moves.shape[2]
    return Scratch(
        observation=np.zeros(game.n_slots, dtype=np.int64),
        seen=np.zeros(game.n_hunters, dtype=np.int64),
        candidates=np.zeros(max_actions, dtype=np.int64),
        distances=np.zeros(max_actions, dtype=np.int64),
        bases=np.zeros(max_combos, dtype=np.int64),
        values=np.zeros(max_actions, dtype=np.float64),
        weights=np.zeros(max_actions, dtype=np.float64),
    )


PADDING = {"combos": -1, "action_sources": -1}
"""The "none" value of the transfer tables whose rows end with -1 (the others are padded with 0)."""


def _stack(arrays: Sequence[np.ndarray], fill: float) -> np.ndarray:
    """Arrays of one field stacked along a new leading axis, each padded to the largest shape."""
    shape = tuple(max(sizes) for sizes in zip(*(array.shape for array in arrays), strict=True))
    stacked = np.full((len(arrays), *shape), fill, dtype=arrays[0].dtype)
    for number, array in enumerate(arrays):
        stacked[(number, *(slice(0, size) for size in array.shape))] = array
    return stacked


def pack_lanes(
    game: GameArrays,
    learning: LearningParams,
    transfers: Sequence[TransferArrays],
    states: Sequence[LearnerState],
    q: np.ndarray,
    steps: np.ndarray,
) -> LaneGroup:
    """Several runs of the same rules and learning parameters as one :class:`~kcf.sim.arrays.LaneGroup`.

    ``states[i].q`` and ``states[i].steps`` must be consecutive views of ``q`` and ``steps`` (lane 0
    first), so that the Q-tables are not copied; the transfer tables are padded and stacked, their source
    tables put end to end (a copy: the sources are the small tables).
    """
    fields = {
        name: _stack([getattr(t, name) for t in transfers], PADDING.get(name, 0))
        for name in TransferArrays._fields
        if name != "source_q"
    }
    transfer = TransferArrays(**fields, source_q=np.concatenate([t.source_q for t in transfers]))
    state = LearnerState(
        q,
        np.stack([s.q_offset for s in states]),
        np.stack([s.previous for s in states]),
        np.concatenate([s.rng for s in states]),
        steps,
        np.stack([s.clock for s in states]),
    )
    n_lanes, n_agents = len(states), game.n_hunters + 1
    board = Board(
        np.zeros((n_lanes, n_agents, 2), np.int64), np.zeros((n_lanes, game.grid_size**2), np.int64)
    )
    scratch = new_scratch(game, transfer.combos.shape[2])._replace(
        observation=np.zeros((n_lanes, game.n_slots), dtype=np.int64)
    )

    def starts(sizes: list[int]) -> np.ndarray:
        return np.cumsum([0, *sizes]).astype(np.int64)

    return LaneGroup(
        game,
        learning,
        transfer,
        state,
        board,
        scratch,
        starts([s.q.size for s in states]),
        starts([s.steps.size for s in states]),
        starts([t.source_q.size for t in transfers]),
    )
