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
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from kcf.sim.arrays import (
    DX,
    DY,
    N_ACTIONS,
    N_COMBOS,
    N_SOURCE_SLOTS,
    PATH_STEPS,
    ROW_LENGTH,
    SIGHT_METRIC,
    SIGHT_RADIUS,
    TABLE_OFFSET,
    UNIT_DX,
    UNIT_DY,
    USE_MAX,
)
from kcf.sim.rng import next_index, next_uniform
from kcf.vocabulary import SIGHT_METRIC_CODES

CHEBYSHEV, MANHATTAN = SIGHT_METRIC_CODES["chebyshev"], SIGHT_METRIC_CODES["manhattan"]  # else euclidean


@njit(cache=True, inline="always", _nrt=False)
def _sees(metric, radius, dx, dy):
    if metric == CHEBYSHEV:
        return max(abs(dx), abs(dy)) <= radius
    if metric == MANHATTAN:
        return abs(dx) + abs(dy) <= radius
    return dx * dx + dy * dy <= radius * radius


@njit(cache=True, inline="always", _nrt=False)
def _observe(game, board, hunter, observation):
    """Fill ``observation`` with the slot values and return the state code."""
    n, pos = game.grid_size, board.positions
    n_cells = n * n
    sx, sy = pos[hunter, 0], pos[hunter, 1]
    code = sx * n + sy
    observation[0] = code
    for slot in range(1, game.n_slots):
        other = game.slot_agents[hunter, slot]
        ox, oy = pos[other, 0], pos[other, 1]
        value = n_cells
        if _sees(game.agents[hunter, SIGHT_METRIC], game.agents[hunter, SIGHT_RADIUS], ox - sx, oy - sy):
            value = ox * n + oy
        observation[slot] = value
        code = code * (n_cells + 1) + value
    return code


@njit(cache=True, inline="always", _nrt=False)
def _move_target(game, board, agent, action):
    """The cell (x, y) where ``agent`` would end up (its own if blocked)."""
    n, pos, occupant, moves = game.grid_size, board.positions, board.occupant, game.moves
    x, y = pos[agent, 0], pos[agent, 1]
    rx, ry = x, y
    ux, uy = moves[UNIT_DX, agent, action], moves[UNIT_DY, agent, action]
    for step in range(1, moves[PATH_STEPS, agent, action] + 1):
        cx = x + ux * step
        cy = y + uy * step
        if cx < 0 or cy < 0 or cx >= n or cy >= n or occupant[cx * n + cy] != 0:
            if game.all_or_nothing:
                return x, y
            return rx, ry
        rx, ry = cx, cy
    return rx, ry


@njit(cache=True, inline="always", _nrt=False)
def _move_result(game, board, agent, action):
    """The cell code ``x * N + y`` where ``agent`` would end up."""
    x, y = _move_target(game, board, agent, action)
    return x * game.grid_size + y


@njit(cache=True, inline="always", _nrt=False)
def _move(game, board, agent, action):
    n, pos, occupant = game.grid_size, board.positions, board.occupant
    x, y = _move_target(game, board, agent, action)
    occupant[pos[agent, 0] * n + pos[agent, 1]] = 0
    pos[agent, 0] = x
    pos[agent, 1] = y
    occupant[x * n + y] = agent + 1


@njit(cache=True, inline="always", _nrt=False)
def _captured(game, board):
    pos, n_hunters = board.positions, game.n_hunters
    px, py = pos[n_hunters, 0], pos[n_hunters, 1]
    for h in range(n_hunters):
        dx, dy = abs(pos[h, 0] - px), abs(pos[h, 1] - py)
        if game.adjacency == 4:
            if dx + dy != 1:
                return False
        elif max(dx, dy) != 1:
            return False
    return True


@njit(cache=True, inline="always", _nrt=False)
def _nearest(x, y, pos, seen, n_seen):
    best = 1 << 60
    for i in range(n_seen):
        dx, dy = x - pos[seen[i], 0], y - pos[seen[i], 1]
        best = min(best, dx * dx + dy * dy)
    return best


@njit(cache=True, inline="always", _nrt=False)
def _prey_options(game, board, scratch, n_seen):
    """Fill ``scratch.candidates``/``distances`` with the moves the prey may consider and their distance to
    the nearest of the ``n_seen`` hunters in ``scratch.seen``."""
    n, pos, prey = game.grid_size, board.positions, game.n_hunters
    x, y = pos[prey, 0], pos[prey, 1]
    n_options = 0
    for a in range(game.agents[prey, N_ACTIONS]):
        tx, ty = x + game.moves[DX, prey, a], y + game.moves[DY, prey, a]
        if game.prey_choose_free:
            inside = 0 <= tx < n and 0 <= ty < n
            if not inside or _move_result(game, board, prey, a) != tx * n + ty:
                continue
        scratch.candidates[n_options] = a
        scratch.distances[n_options] = _nearest(tx, ty, pos, scratch.seen, n_seen)
        n_options += 1
    return n_options


@njit(cache=True, inline="always", _nrt=False)
def _flee(game, board, scratch, n_seen):
    """The number of flee candidates left at the front of ``scratch.candidates`` (as
    ``PursuitGame.prey_candidates``)."""
    pos, prey, cand, dist = board.positions, game.n_hunters, scratch.candidates, scratch.distances
    n_options = _prey_options(game, board, scratch, n_seen)
    chosen = 0
    if n_seen > 1:
        now = _nearest(pos[prey, 0], pos[prey, 1], pos, scratch.seen, n_seen)
        for i in range(n_options):
            a = cand[i]
            if (game.moves[DX, prey, a] != 0 or game.moves[DY, prey, a] != 0) and dist[i] > now:
                cand[chosen] = a
                chosen += 1
    if chosen == 0:
        best = -1
        for i in range(n_options):
            best = max(best, dist[i])
        for i in range(n_options):
            if dist[i] == best:
                cand[chosen] = cand[i]
                chosen += 1
    return chosen


@njit(cache=True, inline="always", _nrt=False)
def _prey_action(game, board, scratch, rng):
    """The prey's action, as :meth:`kcf.sim.game.PursuitGame.prey_action` chooses it."""
    pos, prey, agents = board.positions, game.n_hunters, game.agents
    x, y = pos[prey, 0], pos[prey, 1]
    n_seen = 0
    for h in range(game.n_hunters):
        if _sees(agents[prey, SIGHT_METRIC], agents[prey, SIGHT_RADIUS], pos[h, 0] - x, pos[h, 1] - y):
            scratch.seen[n_seen] = h
            n_seen += 1
    if not game.prey_flees or n_seen == 0:
        return next_index(rng, agents[prey, N_ACTIONS])
    if game.prey_flee_probability < 1.0 and next_uniform(rng) >= game.prey_flee_probability:
        return next_index(rng, agents[prey, N_ACTIONS])
    chosen = _flee(game, board, scratch, n_seen)
    return scratch.candidates[next_index(rng, chosen)]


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


@njit(cache=True, _nrt=False)
def blend(transfer, hunter, row, count, observation, q, n_cells, out, bases):
    """Eq. 8: ``out[a] = (1 - Σ τ_k) Q_t(s,a) + Σ_k τ_k · T_k(s,a)`` over the hunter's sources ``k``.

    ``T_k(s,a)`` aggregates ``Q_k`` over the state combos and the matched source actions: the weighted mean
    (state weight × action weight) or the max; a target action without a source uses ``Q_t(s,a)``.
    ``transfer`` is packed by :func:`kcf.sim.packing.pack_transfer`; ``bases`` is work space.
    """
    action_sources, source_q = transfer.action_sources, transfer.source_q
    for a in range(count):
        out[a] = transfer.keep[hunter] * np.float64(q[row + a])
    for k in range(transfer.first_source[hunter], transfer.first_source[hunter + 1]):
        n_combos = transfer.sources[k, N_COMBOS]
        tau, use_max = transfer.tau[k], transfer.sources[k, USE_MAX] != 0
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
        blend(transfer, hunter, row, count, scratch.observation, q, n_cells, values, scratch.bases)
    else:
        for a in range(count):
            values[a] = np.float64(q[row + a])
    return boltzmann(values, count, learning.inverse_temperature, state.rng, scratch.weights)


@njit(cache=True, inline="always", _nrt=False)
def _hunter_turn(game, learning, transfer, state, board, scratch, hunter):
    """Observe, update the previous pair with reward 0 (eq. 1-2), select (eq. 3, 8) and move."""
    count, q, previous = game.agents[hunter, N_ACTIONS], state.q, state.previous
    row = state.q_offset[hunter] + _observe(game, board, hunter, scratch.observation) * count
    if previous[hunter] >= 0:
        _q_update(q, previous[hunter], learning.gamma * _row_max(q, row, count), learning.alpha)
    action = _select(game, learning, transfer, state, scratch, hunter, row, count)
    previous[hunter] = row + action
    _move(game, board, hunter, action)


@njit(cache=True, inline="always", _nrt=False)
def _start_episode(game, state, board):
    """Every agent back on its start cell; no previous (state, action) pair."""
    n, pos, starts, occupant = game.grid_size, board.positions, game.starts, board.occupant
    occupant[:] = 0
    for agent in range(game.n_hunters + 1):
        pos[agent, 0], pos[agent, 1] = starts[agent, 0], starts[agent, 1]
        occupant[starts[agent, 0] * n + starts[agent, 1]] = agent + 1
    for hunter in range(game.n_hunters):
        state.previous[hunter] = -1


@njit(cache=True, inline="always", _nrt=False)
def _episode(game, learning, transfer, state, board, scratch):
    """One episode, rewarded at capture; returns (steps, captured, hunter turns)."""
    _start_episode(game, state, board)
    n_hunters, steps, turns, captured = game.n_hunters, 0, 0, False
    while steps < game.step_cap and not captured:
        steps += 1
        for h in range(n_hunters):
            _hunter_turn(game, learning, transfer, state, board, scratch, h)
            turns += 1
            if game.capture_each_move and _captured(game, board):
                captured = True
                break
        if not captured:
            _move(game, board, n_hunters, _prey_action(game, board, scratch, state.rng))
            captured = _captured(game, board)
    if captured:
        for h in range(n_hunters):
            if state.previous[h] >= 0:
                _q_update(state.q, state.previous[h], learning.reward, learning.alpha)
    return steps, captured, turns


@njit(cache=True, _nrt=False)
def run_learning(game, learning, transfer, state, board, scratch, episodes):
    """Run ``episodes`` learning episodes in place on ``state``; returns (capped episodes, agent-steps).

    Args:
        game: the rules (:func:`kcf.sim.packing.pack_rules`).
        learning: α, γ, r, 1/T (:func:`kcf.sim.packing.pack_learning`).
        transfer: the eq. 8 tables (:func:`kcf.sim.packing.pack_transfer`).
        state: Q-tables, previous pairs, RNG (all advanced in place) and ``steps``, which receives the steps
            of each episode.
        board: the positions, overwritten (:func:`kcf.sim.packing.new_board`).
        scratch: work space (:func:`kcf.sim.packing.new_scratch`).
        episodes: number of episodes.
    """
    capped = 0
    turns = 0
    for episode in range(episodes):
        steps, captured, episode_turns = _episode(game, learning, transfer, state, board, scratch)
        state.steps[episode] = steps
        turns += episode_turns
        if not captured:
            capped += 1
    return capped, turns
