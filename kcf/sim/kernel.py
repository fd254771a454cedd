"""The compiled learning run: pursuit game + Q-learning (eq. 1-3) + eq. 8 transfer in one numba loop.

Only arrays and scalars cross into this module; :func:`kcf.sim.learner.pack_rules` and
:func:`kcf.sim.learner.pack_transfer` pack them.
The rules are those of :mod:`kcf.sim.game` (the readable specification) and the learner is that of
:mod:`kcf.sim.reference`; tests check that all three agree bit for bit on the same seed.

Layout: every hunter's Q-table lives in one flat ``float32`` array ``q`` at ``q_offset[h]``, row-major
``(n_states, n_actions[h])``; a state code is the mixed-radix packing of the observation (self most
significant). Values are read as float64, all arithmetic is float64, stores round to float32.
An "agent-step" is one hunter's turn: observe, update its previous pair, select (with transfer), move.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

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
def _observe(hunter, pos, slot_agents, n_slots, agents_int, n, obs):
    """Fill ``obs`` with the slot values and return the state code."""
    n_cells = n * n
    sx, sy = pos[hunter, 0], pos[hunter, 1]
    code = sx * n + sy
    obs[0] = code
    for slot in range(1, n_slots):
        other = slot_agents[hunter, slot]
        ox, oy = pos[other, 0], pos[other, 1]
        value = n_cells
        if _sees(agents_int[hunter, 1], agents_int[hunter, 2], ox - sx, oy - sy):
            value = ox * n + oy
        obs[slot] = value
        code = code * (n_cells + 1) + value
    return code


@njit(cache=True, inline="always", _nrt=False)
def _move_target(agent, action, pos, occ, n, moves, all_or_nothing):
    """The cell (x, y) where ``agent`` would end up (its own if blocked). ``moves``: dx, dy, steps, ux, uy."""
    x, y = pos[agent, 0], pos[agent, 1]
    rx, ry = x, y
    ux, uy = moves[3, agent, action], moves[4, agent, action]
    for step in range(1, moves[2, agent, action] + 1):
        cx = x + ux * step
        cy = y + uy * step
        if cx < 0 or cy < 0 or cx >= n or cy >= n or occ[cx * n + cy] != 0:
            if all_or_nothing:
                return x, y
            return rx, ry
        rx, ry = cx, cy
    return rx, ry


@njit(cache=True, inline="always", _nrt=False)
def _move_result(agent, action, pos, occ, n, moves, all_or_nothing):
    """The cell code ``x * n + y`` where ``agent`` would end up."""
    x, y = _move_target(agent, action, pos, occ, n, moves, all_or_nothing)
    return x * n + y


@njit(cache=True, inline="always", _nrt=False)
def _move(agent, action, pos, occ, n, moves, all_or_nothing):
    x, y = _move_target(agent, action, pos, occ, n, moves, all_or_nothing)
    occ[pos[agent, 0] * n + pos[agent, 1]] = 0
    pos[agent, 0] = x
    pos[agent, 1] = y
    occ[x * n + y] = agent + 1


@njit(cache=True, inline="always", _nrt=False)
def _captured(pos, n_hunters, adjacency):
    px, py = pos[n_hunters, 0], pos[n_hunters, 1]
    for h in range(n_hunters):
        dx, dy = abs(pos[h, 0] - px), abs(pos[h, 1] - py)
        if adjacency == 4:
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
def _prey_options(
    pos, occ, n, prey, agents_int, moves, choose_free, all_or_nothing, seen, n_seen, cand, dist
):
    """Fill ``cand``/``dist`` with the moves the prey may consider and their distance to the nearest."""
    x, y = pos[prey, 0], pos[prey, 1]
    n_options = 0
    for a in range(agents_int[prey, 0]):
        tx, ty = x + moves[0, prey, a], y + moves[1, prey, a]
        if choose_free:
            inside = 0 <= tx < n and 0 <= ty < n
            if not inside or _move_result(prey, a, pos, occ, n, moves, all_or_nothing) != tx * n + ty:
                continue
        cand[n_options] = a
        dist[n_options] = _nearest(tx, ty, pos, seen, n_seen)
        n_options += 1
    return n_options


@njit(cache=True, inline="always", _nrt=False)
def _flee(pos, occ, n, prey, agents_int, moves, choose_free, all_or_nothing, seen, n_seen, cand, dist):
    """The number of flee candidates left at the front of ``cand`` (as ``PursuitGame.prey_candidates``)."""
    n_options = _prey_options(
        pos, occ, n, prey, agents_int, moves, choose_free, all_or_nothing, seen, n_seen, cand, dist
    )
    chosen = 0
    if n_seen > 1:
        now = _nearest(pos[prey, 0], pos[prey, 1], pos, seen, n_seen)
        for i in range(n_options):
            a = cand[i]
            if (moves[0, prey, a] != 0 or moves[1, prey, a] != 0) and dist[i] > now:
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
def _prey_action(
    rng, pos, occ, n, n_hunters, agents_int, moves, game_int, flee_probability, seen, cand, dist
):
    """The prey's action for one uniform draw, as :meth:`kcf.sim.game.PursuitGame.prey_action` chooses it."""
    prey = n_hunters
    x, y = pos[prey, 0], pos[prey, 1]
    n_seen = 0
    for h in range(n_hunters):
        if _sees(agents_int[prey, 1], agents_int[prey, 2], pos[h, 0] - x, pos[h, 1] - y):
            seen[n_seen] = h
            n_seen += 1
    if game_int[4] == 0 or n_seen == 0:
        return next_index(rng, agents_int[prey, 0])
    if flee_probability < 1.0 and next_uniform(rng) >= flee_probability:
        return next_index(rng, agents_int[prey, 0])
    chosen = _flee(
        pos, occ, n, prey, agents_int, moves, game_int[5] != 0, game_int[6] != 0, seen, n_seen, cand, dist
    )
    return cand[next_index(rng, chosen)]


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
def _source_base(k, combo, obs, combos, source_int, n_cells):
    """Flat index of the source row that combo ``combo`` of source ``k`` builds from the target slots."""
    code = 0
    for j in range(source_int[k, 2]):
        slot = combos[k, combo, j]
        value = n_cells if slot < 0 else obs[slot]
        code = value if j == 0 else code * (n_cells + 1) + value
    return source_int[k, 0] + code * source_int[k, 1]


# fmt: off
@njit(cache=True, _nrt=False)
def blend(hunter, row, count, obs, q, n_cells, out, bases, hunter_sources, keep, source_int, source_float,
          src_q, combos, combo_w, act_src, act_w):
    # fmt: on
    """Eq. 8: ``out[a] = (1 - Σ τ_k) Q_t(s,a) + Σ_k τ_k · T_k(s,a)`` over the hunter's sources ``k``.

    ``T_k(s,a)`` aggregates ``Q_k`` over the state combos and the matched source actions: the weighted mean
    (state weight × action weight) or the max; a target action without a source uses ``Q_t(s,a)``.
    The transfer arrays are those packed by :func:`kcf.sim.learner.pack_transfer`.
    """
    for a in range(count):
        out[a] = keep[hunter] * np.float64(q[row + a])
    for k in range(hunter_sources[hunter, 0], hunter_sources[hunter, 1]):
        n_combos = source_int[k, 3]
        tau, use_max = source_float[k, 0], source_float[k, 1] != 0.0
        for c in range(n_combos):
            bases[c] = _source_base(k, c, obs, combos, source_int, n_cells)
        for a in range(count):
            if act_src[k, a, 0] < 0:
                out[a] += tau * np.float64(q[row + a])
                continue
            value = 0.0
            for c in range(n_combos):
                inner = 0.0
                for i in range(act_src.shape[2]):
                    source_action = act_src[k, a, i]
                    if source_action < 0:
                        break
                    sq = np.float64(src_q[bases[c] + source_action])
                    if use_max:
                        value = sq if (c == 0 and i == 0) else max(value, sq)
                    else:
                        inner += act_w[k, a, i] * sq
                if not use_max:
                    value += combo_w[k, c] * inner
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


# fmt: off
@njit(cache=True)
def run_learning(q, q_offset, agents_int, moves, slot_agents, starts, game_int, learn_float, hunter_sources,
                 keep, source_int, source_float, src_q, combos, combo_w, act_src, act_w, episodes, rng,
                 steps_out):
    # fmt: on
    """Run ``episodes`` learning episodes in place on ``q``; returns (capped episodes, agent-steps).

    Args:
        q: all hunters' Q-tables, flat float32 (updated in place).
        q_offset: per hunter, the index of its table in ``q``.
        agents_int: per agent (hunters, then prey): n_actions, sight metric code, sight radius.
        moves: ``(5, n_agents, max_actions)``: dx, dy, path steps, unit dx, unit dy.
        slot_agents: per hunter, the agent observed in each slot.
        starts: per agent, the start cell (x, y).
        game_int: N, n_hunters, adjacency, capture after each move, flee, choose_free, all_or_nothing,
            step cap, n_slots.
        learn_float: alpha, gamma, reward, temperature, prey flee probability.
        hunter_sources ... act_w: the eq. 8 arrays packed by :func:`kcf.sim.learner.pack_transfer`.
        episodes: number of episodes.
        rng: SplitMix64 state (advanced in place).
        steps_out: int64 array receiving the steps of each episode.
    """
    n_hunters = game_int[1]
    size = max(n_hunters + 1, moves.shape[2], game_int[8], combos.shape[1]) + 1
    pos, occ = np.zeros((n_hunters + 1, 2), dtype=np.int64), np.zeros(game_int[0] ** 2, dtype=np.int64)
    ints = np.zeros((7, size), dtype=np.int64)  # prev, obs, seen, cand, dist, bases
    floats = np.zeros((2, size), dtype=np.float64)  # values, weights
    # The work arrays are arguments of the loop function so that numba does not reference-count them per use.
    # fmt: off
    return _run_episodes(q, q_offset, agents_int, moves, slot_agents, starts, game_int, learn_float,
                         hunter_sources, keep, source_int, source_float, src_q, combos, combo_w, act_src,
                         act_w, episodes, rng, steps_out, pos, occ, ints[0], ints[1], ints[2], ints[3],
                         ints[4], ints[5], floats[0], floats[1])
    # fmt: on


@njit(cache=True, inline="always", _nrt=False)
def _start_episode(pos, occ, prev, starts, n, n_agents):
    """Every agent back on its start cell; no previous (state, action) pair."""
    occ[:] = 0
    for agent in range(n_agents):
        pos[agent, 0], pos[agent, 1] = starts[agent, 0], starts[agent, 1]
        occ[starts[agent, 0] * n + starts[agent, 1]] = agent + 1
        prev[agent] = -1


# fmt: off
@njit(cache=True, inline="always", _nrt=False)
def _select(h, row, count, obs, q, n_cells, values, weights, bases, rng, inverse_temperature, hunter_sources,
            keep, source_int, source_float, src_q, combos, combo_w, act_src, act_w):
    # fmt: on
    """Eq. 3 on ``Q_j`` (eq. 8) when the hunter has sources, else on its own row of ``Q_t``."""
    if hunter_sources[h, 1] > hunter_sources[h, 0]:
        blend(h, row, count, obs, q, n_cells, values, bases, hunter_sources, keep, source_int, source_float,
              src_q, combos, combo_w, act_src, act_w)  # fmt: skip
    else:
        for a in range(count):
            values[a] = np.float64(q[row + a])
    return boltzmann(values, count, inverse_temperature, rng, weights)


# fmt: off
@njit(cache=True, _nrt=False)
def _run_episodes(q, q_offset, agents_int, moves, slot_agents, starts, game_int, learn_float, hunter_sources,
                  keep, source_int, source_float, src_q, combos, combo_w, act_src, act_w, episodes, rng,
                  steps_out, pos, occ, prev, obs, seen, cand, dist, bases, values, weights):
    # fmt: on
    """The episode loop of :func:`run_learning` (work arrays passed in)."""
    n, n_hunters, adjacency, each_move = game_int[0], game_int[1], game_int[2], game_int[3] != 0
    all_or_nothing, step_cap, n_slots = game_int[6] != 0, game_int[7], game_int[8]
    alpha, gamma, reward = learn_float[0], learn_float[1], learn_float[2]
    inverse_temperature, flee_probability = 1.0 / learn_float[3], learn_float[4]
    capped = 0
    turns = 0
    for episode in range(episodes):
        _start_episode(pos, occ, prev, starts, n, n_hunters + 1)
        steps = 0
        captured = False
        while steps < step_cap and not captured:
            steps += 1
            for h in range(n_hunters):
                count = agents_int[h, 0]
                row = q_offset[h] + _observe(h, pos, slot_agents, n_slots, agents_int, n, obs) * count
                if prev[h] >= 0:
                    _q_update(q, prev[h], gamma * _row_max(q, row, count), alpha)
                action = _select(h, row, count, obs, q, n * n, values, weights, bases, rng,
                                 inverse_temperature, hunter_sources, keep, source_int, source_float, src_q,
                                 combos, combo_w, act_src, act_w)  # fmt: skip
                prev[h] = row + action
                _move(h, action, pos, occ, n, moves, all_or_nothing)
                turns += 1
                if each_move and _captured(pos, n_hunters, adjacency):
                    captured = True
                    break
            if not captured:
                action = _prey_action(rng, pos, occ, n, n_hunters, agents_int, moves, game_int,
                                      flee_probability, seen, cand, dist)  # fmt: skip
                _move(n_hunters, action, pos, occ, n, moves, all_or_nothing)
                captured = _captured(pos, n_hunters, adjacency)
        if captured:
            for h in range(n_hunters):
                if prev[h] >= 0:
                    _q_update(q, prev[h], reward, alpha)
        else:
            capped += 1
        steps_out[episode] = steps
    return capped, turns
