"""The pursuit game's rules compiled: observation, moves, capture and the prey's policy, on arrays.

The readable specification is :mod:`kcf.sim.game`; ``tests/sim/test_game.py`` asks both the same questions.
Every function is inlined into the learning loops of :mod:`kcf.sim.kernel`, which reads the rules as the
named structures of :mod:`kcf.sim.arrays` (``game``, ``board``, ``scratch``).
"""

from __future__ import annotations

from numba import njit

from kcf.sim.arrays import DX, DY, N_ACTIONS, PATH_STEPS, SIGHT_METRIC, SIGHT_RADIUS, UNIT_DX, UNIT_DY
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
