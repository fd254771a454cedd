"""The compiled learning run: pursuit game + Q-learning (eq. 1-3) + eq. 8 transfer in one numba loop.

Only arrays and scalars cross into this module; :mod:`kcf.learner` packs them (see :class:`Packed` there).
The rules are those of :mod:`kcf.game` (the readable specification) and the learner is that of
:mod:`kcf.reference`; tests check that all three agree bit for bit on the same seed.

Layout: every hunter's Q-table lives in one flat ``float32`` array ``q`` at ``q_offset[h]``, row-major
``(n_states, n_actions[h])``; a state code is the mixed-radix packing of the observation (self most
significant). Values are read as float64, all arithmetic is float64, stores round to float32.
An "agent-step" is one hunter's turn: observe, update its previous pair, select (with transfer), move.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from kcf.rng import next_index, next_uniform

CHEBYSHEV, MANHATTAN, EUCLIDEAN = 0, 1, 2


@njit(cache=True)
def _sees(metric: int, radius: int, dx: int, dy: int) -> bool:
    if metric == CHEBYSHEV:
        return max(abs(dx), abs(dy)) <= radius
    if metric == MANHATTAN:
        return abs(dx) + abs(dy) <= radius
    return dx * dx + dy * dy <= radius * radius


@njit(cache=True)
def _observe(hunter, pos, slot_agents, n_slots, metric, radius, n, obs):
    """Fill ``obs`` with the slot values and return the state code."""
    n_cells = n * n
    sx, sy = pos[hunter, 0], pos[hunter, 1]
    code = sx * n + sy
    obs[0] = code
    for slot in range(1, n_slots):
        other = slot_agents[hunter, slot]
        ox, oy = pos[other, 0], pos[other, 1]
        value = n_cells
        if _sees(metric[hunter], radius[hunter], ox - sx, oy - sy):
            value = ox * n + oy
        obs[slot] = value
        code = code * (n_cells + 1) + value
    return code


@njit(cache=True)
def _move_result(agent, action, pos, occ, n, steps, ux, uy, all_or_nothing):
    """The cell code where ``agent`` would end up (its own if blocked)."""
    x, y = pos[agent, 0], pos[agent, 1]
    rx, ry = x, y
    for step in range(1, steps[agent, action] + 1):
        cx = x + ux[agent, action] * step
        cy = y + uy[agent, action] * step
        if cx < 0 or cy < 0 or cx >= n or cy >= n or occ[cx * n + cy] != 0:
            if all_or_nothing:
                return x * n + y
            return rx * n + ry
        rx, ry = cx, cy
    return rx * n + ry


@njit(cache=True)
def _move(agent, action, pos, occ, n, steps, ux, uy, all_or_nothing):
    target = _move_result(agent, action, pos, occ, n, steps, ux, uy, all_or_nothing)
    occ[pos[agent, 0] * n + pos[agent, 1]] = 0
    pos[agent, 0] = target // n
    pos[agent, 1] = target % n
    occ[target] = agent + 1


@njit(cache=True)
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


@njit(cache=True)
def _nearest(x, y, pos, seen, n_seen):
    best = 1 << 60
    for i in range(n_seen):
        dx, dy = x - pos[seen[i], 0], y - pos[seen[i], 1]
        best = min(best, dx * dx + dy * dy)
    return best


@njit(cache=True)
def _prey_action(rng, pos, occ, n, n_hunters, n_actions, dx, dy, steps, ux, uy, metric, radius, rules, work):
    """The prey's action (one uniform draw), as :meth:`kcf.game.PursuitGame.prey_candidates` chooses it."""
    prey = n_hunters
    flee, choose_free, all_or_nothing = rules[0], rules[1], rules[2]
    x, y = pos[prey, 0], pos[prey, 1]
    seen, cand, dist = work[0], work[1], work[2]
    n_seen = 0
    for h in range(n_hunters):
        if _sees(metric[prey], radius[prey], pos[h, 0] - x, pos[h, 1] - y):
            seen[n_seen] = h
            n_seen += 1
    count = n_actions[prey]
    if not flee or n_seen == 0:
        return next_index(rng, count)
    n_options = 0
    for a in range(count):
        tx, ty = x + dx[prey, a], y + dy[prey, a]
        if tx < 0 or ty < 0 or tx >= n or ty >= n:
            continue
        if choose_free and _move_result(prey, a, pos, occ, n, steps, ux, uy, all_or_nothing) != tx * n + ty:
            continue
        cand[n_options] = a
        dist[n_options] = _nearest(tx, ty, pos, seen, n_seen)
        n_options += 1
    chosen = 0
    if n_seen > 1:
        now = _nearest(x, y, pos, seen, n_seen)
        for i in range(n_options):
            a = cand[i]
            if (dx[prey, a] != 0 or dy[prey, a] != 0) and dist[i] > now:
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
    return cand[next_index(rng, chosen)]


@njit(cache=True)
def boltzmann(values, count, temperature, rng, weights):
    """Eq. 3 with the maximum subtracted; all-equal values take the uniform shortcut (same distribution)."""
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
        weights[a] = math.exp((values[a] - top) / temperature)
        total += weights[a]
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


@njit(cache=True)
def _source_base(k, combo, obs, combos, source_int, n_cells):
    """Flat index of the source row that combo ``combo`` of source ``k`` builds from the target slots."""
    code = 0
    for j in range(source_int[k, 2]):
        slot = combos[k, combo, j]
        value = n_cells if slot < 0 else obs[slot]
        code = value if j == 0 else code * (n_cells + 1) + value
    return source_int[k, 0] + code * source_int[k, 1]


@njit(cache=True)
def blend(hunter, row, count, obs, q, transfer, n_cells, out, bases):
    """Eq. 8: ``out[a] = (1 - Σ τ_k) Q_t(s,a) + Σ_k τ_k · T_k(s,a)`` over the hunter's sources ``k``.

    ``T_k(s,a)`` aggregates ``Q_k`` over the state combos and the matched source actions: the weighted mean
    (state weight × action weight) or the max; a target action without a source uses ``Q_t(s,a)``.
    ``transfer`` is the tuple packed by :func:`kcf.learner.pack_transfer`.
    """
    hunter_sources, keep, source_int, source_float, src_q, combos, combo_w, act_src, act_w = transfer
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


@njit(cache=True)
def _hunter_turn(h, ctx, transfer, rng, learn_float):
    """One agent-step of hunter ``h``: observe, update the previous pair (reward 0), select, move."""
    q, q_offset, agents_int, moves, slot_agents, pos, occ, game_int, prev, work, fwork = ctx
    n, n_slots = game_int[0], game_int[8]
    count = agents_int[h, 0]
    obs = work[3]
    state = _observe(h, pos, slot_agents, n_slots, agents_int[:, 1], agents_int[:, 2], n, obs)
    row = q_offset[h] + state * count
    alpha, gamma, temperature = learn_float[0], learn_float[1], learn_float[3]
    if prev[h] >= 0:
        best = np.float64(q[row])
        for a in range(1, count):
            best = max(best, np.float64(q[row + a]))
        old = np.float64(q[prev[h]])
        q[prev[h]] = np.float32(old + alpha * (gamma * best - old))
    values = fwork[0]
    if transfer[0][h, 1] > transfer[0][h, 0]:
        blend(h, row, count, obs, q, transfer, n * n, values, work[4])
    else:
        for a in range(count):
            values[a] = np.float64(q[row + a])
    action = boltzmann(values, count, temperature, rng, fwork[1])
    prev[h] = row + action
    _move(h, action, pos, occ, n, moves[2], moves[3], moves[4], game_int[6] != 0)


@njit(cache=True)
def _episode(ctx, transfer, rng, learn_float, starts):
    """One episode from the start cells; returns (steps, captured, agent_steps)."""
    q, q_offset, agents_int, moves, slot_agents, pos, occ, game_int, prev, work, fwork = ctx
    n, n_hunters, adjacency, each_move, step_cap = (
        game_int[0],
        game_int[1],
        game_int[2],
        game_int[3],
        game_int[7],
    )
    occ[:] = 0
    for agent in range(n_hunters + 1):
        pos[agent, 0], pos[agent, 1] = starts[agent, 0], starts[agent, 1]
        occ[starts[agent, 0] * n + starts[agent, 1]] = agent + 1
        if agent < n_hunters:
            prev[agent] = -1
    steps = 0
    turns = 0
    captured = False
    while steps < step_cap and not captured:
        steps += 1
        for h in range(n_hunters):
            _hunter_turn(h, ctx, transfer, rng, learn_float)
            turns += 1
            if each_move != 0 and _captured(pos, n_hunters, adjacency):
                captured = True
                break
        if not captured:
            action = _prey_action(
                rng,
                pos,
                occ,
                n,
                n_hunters,
                agents_int[:, 0],
                moves[0],
                moves[1],
                moves[2],
                moves[3],
                moves[4],
                agents_int[:, 1],
                agents_int[:, 2],
                game_int[4:7],
                work,
            )
            _move(n_hunters, action, pos, occ, n, moves[2], moves[3], moves[4], game_int[6] != 0)
            captured = _captured(pos, n_hunters, adjacency)
    if captured:
        alpha, reward = learn_float[0], learn_float[2]
        for h in range(n_hunters):
            if prev[h] >= 0:
                old = np.float64(q[prev[h]])
                q[prev[h]] = np.float32(old + alpha * (reward - old))
    return steps, captured, turns


@njit(cache=True)
def run_learning(
    q,
    q_offset,
    agents_int,
    moves,
    slot_agents,
    starts,
    game_int,
    learn_float,
    transfer,
    episodes,
    rng,
    steps_out,
):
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
        learn_float: alpha, gamma, reward, temperature.
        transfer: the tuple packed by :func:`kcf.learner.pack_transfer`.
        episodes: number of episodes.
        rng: SplitMix64 state (advanced in place).
        steps_out: int64 array receiving the steps of each episode.
    """
    n_agents = agents_int.shape[0]
    max_actions = moves.shape[2]
    pos = np.zeros((n_agents, 2), dtype=np.int64)
    occ = np.zeros(game_int[0] * game_int[0], dtype=np.int64)
    prev = np.full(n_agents, -1, dtype=np.int64)
    size = max(n_agents, max_actions, game_int[8], transfer[5].shape[1] if transfer[5].ndim == 3 else 1) + 1
    work = np.zeros((5, size), dtype=np.int64)
    fwork = np.zeros((2, max_actions), dtype=np.float64)
    ctx = (q, q_offset, agents_int, moves, slot_agents, pos, occ, game_int, prev, work, fwork)
    capped = 0
    agent_steps = 0
    for episode in range(episodes):
        steps, captured, turns = _episode(ctx, transfer, rng, learn_float, starts)
        steps_out[episode] = steps
        agent_steps += turns
        if not captured:
            capped += 1
    return capped, agent_steps
