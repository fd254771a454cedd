"""The compiled learning run: pursuit game + Q-learning (eq. 1-3) + eq. 8 transfer in one numba loop.

Only the named structures of :mod:`kcf.sim.arrays` cross into this module (:mod:`kcf.sim.packing` fills
them): ``game`` (:class:`~kcf.sim.arrays.GameArrays`, the rules), ``learning`` (α, γ, r, 1/T), ``transfer``
(the eq. 8 tables), ``state`` (the learner: Q-tables, previous pairs, RNG, curve), ``board`` (positions)
and ``scratch`` (work space of one turn).
The rules are those of :mod:`kcf.sim.game` (the readable specification) and the learner is that of
:mod:`kcf.sim.reference`; tests check that all three agree bit for bit on the same seed.

Layout: every hunter's Q-table lives in one flat ``float32`` array ``state.q`` at ``state.q_offset[h]``,
row-major ``(n_states, n_actions[h])``; a state code is the mixed-radix packing of the observation (self
most significant). Values are read as float64, all arithmetic is float64, stores round to float32.
An "agent-step" is one hunter's turn: observe, update its previous pair, select (with transfer), move.

Two loops share one per-agent-step function (:func:`_agent_step`): :func:`run_learning` plays one run,
:func:`run_lanes` several independent runs in turn, one agent-step each, so that their memory misses
overlap. The game rules themselves are compiled in :mod:`kcf.sim.kernel_game`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from kcf.sim.arrays import (
    CAPPED,
    EPISODE,
    HUNTER,
    N_ACTIONS,
    N_COMBOS,
    N_SOURCE_SLOTS,
    ROUND,
    ROW,
    ROW_LENGTH,
    SCHEDULED,
    TABLE_OFFSET,
    TURNS,
    USE_MAX,
    Board,
    LearnerState,
    Scratch,
    TransferArrays,
)
from kcf.sim.kernel_game import _captured, _move, _observe, _prey_action
from kcf.sim.prefetch import prefetch
from kcf.sim.rng import next_uniform


@njit(cache=True, inline="always", _nrt=False)
def boltzmann(values, count, inverse_temperature, rng, weights):
    """Eq. 3 with the maximum subtracted; all-equal values take the uniform shortcut (same distribution).

    ``inverse_temperature`` is ``1 / T``: a multiplication instead of a division on the hot path.
    """
    top = values[0]
    low = values[0]
    for a in range(1, count):
        top = max(top, values[a])
        low = min(low, values[a])
    u = next_uniform(rng)
    if top == low:
        return int(u * count)
    total = 0.0
    for a in range(count):
        # exp(0) = 1 and exp(x < -746) = 0 exactly: skipping those calls leaves every bit unchanged
        exponent = (values[a] - top) * inverse_temperature
        weight = 1.0 if exponent == 0.0 else 0.0 if exponent < -746.0 else math.exp(exponent)
        weights[a] = weight
        total += weight
    threshold = u * total
    cumulative = 0.0
    last = 0
    for a in range(count):
        cumulative += weights[a]
        if weights[a] > 0.0:
            last = a
        if threshold < cumulative:
            return a
    return last


@njit(cache=True, inline="always", _nrt=False)
def _source_base(transfer, k, combo, observation, n_cells):
    """Flat index in ``source_q`` of the row that combo ``combo`` of source ``k`` builds from the target's."""
    code = 0
    for j in range(transfer.sources[k, N_SOURCE_SLOTS]):
        slot = transfer.combos[k, combo, j]
        value = n_cells if slot < 0 else observation[slot]
        code = value if j == 0 else code * (n_cells + 1) + value
    return transfer.sources[k, TABLE_OFFSET] + code * transfer.sources[k, ROW_LENGTH]


@njit(cache=True, inline="always", _nrt=False)
def _tau(transfer, k, episode):
    """τ_k in episode ``episode``: the schedule's value for a scheduled source, else its constant."""
    if transfer.sources[k, SCHEDULED] != 0:
        return transfer.schedule[episode]
    return transfer.tau[k]


@njit(cache=True, _nrt=False)
def blend(transfer, hunter, row, count, observation, q, n_cells, out, bases, episode):
    """Eq. 8: ``out[a] = (1 - Σ τ_k) Q_t(s,a) + Σ_k τ_k · T_k(s,a)`` over the hunter's sources ``k``.

    ``T_k(s,a)`` aggregates ``Q_k`` over the state combos and the matched source actions: the weighted mean
    (state weight × action weight) or the max; a target action without a source uses ``Q_t(s,a)``.
    ``transfer`` is packed by :func:`kcf.sim.packing.pack_transfer`; ``bases`` is work space; τ_k is that
    of episode ``episode`` (0-based), summed as :func:`kcf.sim.packing.keep_weight` sums it.
    """
    action_sources, source_q = transfer.action_sources, transfer.source_q
    first, last = transfer.first_source[hunter], transfer.first_source[hunter + 1]
    total = 0.0
    for k in range(first, last):
        total += _tau(transfer, k, episode)
    keep = 1.0 - total
    for a in range(count):
        out[a] = keep * np.float64(q[row + a])
    for k in range(first, last):
        n_combos = transfer.sources[k, N_COMBOS]
        tau, use_max = _tau(transfer, k, episode), transfer.sources[k, USE_MAX] != 0
        for c in range(n_combos):
            bases[c] = _source_base(transfer, k, c, observation, n_cells)
        for a in range(count):
            if action_sources[k, a, 0] < 0:
                out[a] += tau * np.float64(q[row + a])
                continue
            value = 0.0
            for c in range(n_combos):
                inner = 0.0
                for i in range(action_sources.shape[2]):
                    source_action = action_sources[k, a, i]
                    if source_action < 0:
                        break
                    sq = np.float64(source_q[bases[c] + source_action])
                    if use_max:
                        value = sq if (c == 0 and i == 0) else max(value, sq)
                    else:
                        inner += transfer.action_weights[k, a, i] * sq
                if not use_max:
                    value += transfer.combo_weights[k, c] * inner
            out[a] += tau * value


@njit(cache=True, inline="always", _nrt=False)
def _q_update(q, index, target, alpha):
    """Eq. 1 at flat ``index``: ``Q + α (target - Q)`` in float64, stored as float32."""
    old = np.float64(q[index])
    q[index] = np.float32(old + alpha * (target - old))


@njit(cache=True, inline="always", _nrt=False)
def _row_max(q, row, count):
    best = np.float64(q[row])
    for a in range(1, count):
        best = max(best, np.float64(q[row + a]))
    return best


@njit(cache=True, inline="always", _nrt=False)
def _select(game, learning, transfer, state, scratch, hunter, row, count):
    """Eq. 3 on ``Q_j`` (eq. 8) when the hunter has sources, else on its own row of ``Q_t``."""
    q, values = state.q, scratch.values
    if transfer.first_source[hunter + 1] > transfer.first_source[hunter]:
        n_cells = game.grid_size * game.grid_size
        episode = state.clock[EPISODE]
        blend(transfer, hunter, row, count, scratch.observation, q, n_cells, values, scratch.bases, episode)
    else:
        for a in range(count):
            values[a] = np.float64(q[row + a])
    return boltzmann(values, count, learning.inverse_temperature, state.rng, scratch.weights)


@njit(cache=True, inline="always", _nrt=False)
def _prepare_turn(game, state, board, scratch, hunter):
    """Observe for ``hunter``'s coming turn: its row of ``Q_t`` into the clock, the row's cache lines
    fetched ahead (other lanes play meanwhile, :func:`run_lanes`)."""
    count, clock = game.agents[hunter, N_ACTIONS], state.clock
    row = state.q_offset[hunter] + _observe(game, board, hunter, scratch.observation) * count
    clock[HUNTER], clock[ROW] = hunter, row
    prefetch(state.q, row)
    prefetch(state.q, row + count - 1)


@njit(cache=True, inline="always", _nrt=False)
def _hunter_turn(game, learning, transfer, state, board, scratch, hunter):
    """Update the previous pair with reward 0 (eq. 1-2), select (eq. 3, 8) and move, from the observation
    :func:`_prepare_turn` made."""
    count, q, previous, row = game.agents[hunter, N_ACTIONS], state.q, state.previous, state.clock[ROW]
    if previous[hunter] >= 0:
        _q_update(q, previous[hunter], learning.gamma * _row_max(q, row, count), learning.alpha)
    action = _select(game, learning, transfer, state, scratch, hunter, row, count)
    previous[hunter] = row + action
    _move(game, board, hunter, action)


@njit(cache=True, inline="always", _nrt=False)
def _start_episode(game, state, board, scratch):
    """Every agent back on its start cell; no previous (state, action) pair; hunter 0 to act."""
    n, pos, starts, occupant = game.grid_size, board.positions, game.starts, board.occupant
    occupant[:] = 0
    for agent in range(game.n_hunters + 1):
        pos[agent, 0], pos[agent, 1] = starts[agent, 0], starts[agent, 1]
        occupant[starts[agent, 0] * n + starts[agent, 1]] = agent + 1
    for hunter in range(game.n_hunters):
        state.previous[hunter] = -1
    state.clock[ROUND] = 0
    _prepare_turn(game, state, board, scratch, 0)


@njit(cache=True, inline="always", _nrt=False)
def _end_episode(game, learning, state, board, scratch, captured):
    """Reward every hunter's last pair at capture, record the episode, start the next one if any is left."""
    clock = state.clock
    if captured:
        for h in range(game.n_hunters):
            if state.previous[h] >= 0:
                _q_update(state.q, state.previous[h], learning.reward, learning.alpha)
    else:
        clock[CAPPED] += 1
    state.steps[clock[EPISODE]] = clock[ROUND]
    clock[EPISODE] += 1
    if clock[EPISODE] < state.steps.size:
        _start_episode(game, state, board, scratch)


@njit(cache=True, inline="always", _nrt=False)
def _agent_step(game, learning, transfer, state, board, scratch):
    """One agent-step of a run: the next hunter's turn, the prey's move after the last hunter's, and at an
    episode's end (capture or step cap) its reward, its record and the next episode's start.

    Returns False once the run has played its last episode (``state.steps`` is full).
    """
    clock, n_hunters = state.clock, game.n_hunters
    hunter = clock[HUNTER]
    if hunter == 0:
        clock[ROUND] += 1
    _hunter_turn(game, learning, transfer, state, board, scratch, hunter)
    clock[TURNS] += 1
    captured = game.capture_each_move and _captured(game, board)
    if not captured and hunter + 1 < n_hunters:
        _prepare_turn(game, state, board, scratch, hunter + 1)
        return True
    if not captured:
        _move(game, board, n_hunters, _prey_action(game, board, scratch, state.rng))
        captured = _captured(game, board)
    if captured or clock[ROUND] == game.step_cap:
        _end_episode(game, learning, state, board, scratch, captured)
        return clock[EPISODE] < state.steps.size
    _prepare_turn(game, state, board, scratch, 0)
    return True


@njit(cache=True, inline="always", _nrt=False)
def _start_run(game, state, board, scratch):
    """The clock at zero and the first episode started; returns whether there is an episode to play."""
    state.clock[:] = 0
    if state.steps.size == 0:
        return False
    _start_episode(game, state, board, scratch)
    return True


@njit(cache=True, _nrt=False)
def run_learning(game, learning, transfer, state, board, scratch):
    """Run ``state.steps.size`` learning episodes in place on ``state``; returns (capped episodes,
    agent-steps).

    Args:
        game: the rules (:func:`kcf.sim.packing.pack_rules`).
        learning: α, γ, r, 1/T (:func:`kcf.sim.packing.pack_learning`).
        transfer: the eq. 8 tables (:func:`kcf.sim.packing.pack_transfer`).
        state: Q-tables, previous pairs, RNG and clock (all advanced in place) and ``steps``, which receives
            the steps of each episode.
        board: the positions, overwritten (:func:`kcf.sim.packing.new_board`).
        scratch: work space (:func:`kcf.sim.packing.new_scratch`).
    """
    if _start_run(game, state, board, scratch):
        while _agent_step(game, learning, transfer, state, board, scratch):
            pass
    return state.clock[CAPPED], state.clock[TURNS]


@njit(cache=True, inline="always", _nrt=False)
def _lane(group, lane):
    """Lane ``lane`` of ``group`` as the structures of one run: views, nothing copied or allocated."""
    t, s, b, c = group.transfer, group.state, group.board, group.scratch
    first, last = group.source_start[lane], group.source_start[lane + 1]
    transfer = TransferArrays(
        t.first_source[lane], t.tau[lane], t.schedule[lane], t.sources[lane], t.source_q[first:last],
        t.combos[lane], t.combo_weights[lane], t.action_sources[lane], t.action_weights[lane],
    )  # fmt: skip
    q = s.q[group.q_start[lane] : group.q_start[lane + 1]]
    steps = s.steps[group.steps_start[lane] : group.steps_start[lane + 1]]
    rng = s.rng[lane : lane + 1]
    state = LearnerState(q, s.q_offset[lane], s.previous[lane], rng, steps, s.clock[lane])
    scratch = Scratch(
        c.observation[lane], c.seen, c.candidates, c.distances, c.bases, c.values, c.weights
    )  # fmt: skip
    return transfer, state, Board(b.positions[lane], b.occupant[lane]), scratch


@njit(cache=True, _nrt=False)
def run_lanes(group):
    """Run independent learning runs interleaved, one agent-step of each lane in turn, until all are done.

    Each lane ends up exactly as :func:`run_learning` would leave it alone: lanes share no array they
    write (only the rules and the turn's work space), and each draws from its own RNG. A lane that has
    played its episodes drops out; the others go on. While one lane waits for a Q row from memory, the
    next ones compute: their misses overlap (each turn's row is requested at the end of the lane's
    previous agent-step, :func:`_prepare_turn`).

    Args:
        group: the lanes, stacked (:class:`kcf.sim.arrays.LaneGroup`, :func:`kcf.sim.packing.pack_lanes`).
    """
    game, learning, n_lanes = group.game, group.learning, group.q_start.size - 1
    active = 0
    for lane in range(n_lanes):
        transfer, state, board, scratch = _lane(group, lane)
        active += _start_run(game, state, board, scratch)
    while active > 0:
        for lane in range(n_lanes):
            transfer, state, board, scratch = _lane(group, lane)
            if state.clock[EPISODE] < state.steps.size:
                if not _agent_step(game, learning, transfer, state, board, scratch):
                    active -= 1
