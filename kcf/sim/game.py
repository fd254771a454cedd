"""The pursuit game of Sec. IV, written for people: the executable specification of the rules.

:func:`build_rules` turns a task, the hunters' and the prey's agent types and a
:class:`~kcf.config.rules.GameConfig` into validated :class:`Rules`; :class:`PursuitGame` plays them one move
at a time. The pure-Python learner (:mod:`kcf.sim.reference`) and the PettingZoo environment
(:mod:`kcf.sim.pettingzoo_env`) use this module; the compiled kernel (:mod:`kcf.sim.kernel`) re-implements the
same rules over arrays and is tested against it step for step.

Cells: ``x`` = column (right positive), ``y`` = row (front positive), a cell is encoded ``x * N + y`` and
"not seen" is ``N * N`` (as in :mod:`kcf.model`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from kcf.config.rules import GameConfig, default_start_positions
from kcf.errors import ConfigError
from kcf.model import AgentType, TaskSpec, numbering_problem, slot_layout_problem
from kcf.vocabulary import SIGHT_METRICS

Cell = tuple[int, int]


@dataclass(frozen=True)
class Rules:
    """The game's rules resolved for one task and one line-up of agents.

    Attributes:
        task: the task (its slots define the observation).
        agents: the hunters in acting order, then the prey (agent index = position here).
        grid_size: N.
        adjacency: 4 or 8 (capture neighbourhood).
        capture_each_move: test capture after every single move instead of at the end of the round.
        prey_policy: ``flee`` or ``random``.
        prey_flee_probability: with ``flee``, the probability of fleeing when a hunter is in sight.
        prey_choose_free: a fleeing prey only considers moves that would succeed.
        all_or_nothing: a multi-cell straight move fails whole if any cell on its way is blocked.
        step_cap: an episode that reaches this many steps (rounds) ends uncaptured.
        sights: per agent, ``(metric, radius)`` after the config's overrides.
        slot_agents: per hunter, the agent index observed in each task slot (slot 0 = the hunter itself).
        starts: the start cell of every agent.
    """

    task: TaskSpec
    agents: tuple[AgentType, ...]
    grid_size: int
    adjacency: int
    capture_each_move: bool
    prey_policy: str
    prey_flee_probability: float
    prey_choose_free: bool
    all_or_nothing: bool
    step_cap: int
    sights: tuple[tuple[str, int], ...]
    slot_agents: tuple[tuple[int, ...], ...]
    starts: tuple[Cell, ...]

    @property
    def n_hunters(self) -> int:
        return len(self.agents) - 1

    @property
    def prey_index(self) -> int:
        return len(self.agents) - 1

    @property
    def n_cells(self) -> int:
        return self.grid_size * self.grid_size


def build_rules(task: TaskSpec, hunters: Sequence[AgentType], prey: AgentType, game: GameConfig) -> Rules:
    """Validate the line-up against the task and the config, and resolve sights, slots and start cells.

    Raises:
        ConfigError: wrong number of hunters, several prey, a malformed task, a grid too small for the agents,
            start positions outside the grid or shared.
    """
    if len(hunters) != task.n_hunters:
        raise ConfigError(
            f"task {task.name} has {task.n_hunters} hunters, got {len(hunters)}", element="hunters"
        )
    if task.n_prey != 1:
        raise ConfigError(
            f"task {task.name} has {task.n_prey} prey; the simulator supports exactly one prey",
            element=task.name,
        )
    for agent, role in [*[(h, "hunter") for h in hunters], (prey, "prey")]:
        if agent.role != role:
            raise ConfigError(
                f"agent type {agent.name} is a {agent.role}, used as a {role}", element=agent.name
            )
        problem = numbering_problem({action.name: action.index for action in agent.actions})
        if problem or agent.n_actions == 0:
            why = f"agent type {agent.name}: action indexes must be 0..n-1: {problem or 'no action'}"
            raise ConfigError(why, element=agent.name)
    agents = (*hunters, prey)
    n = game.grid_size
    if n * n < len(agents):
        raise ConfigError(
            f"a {n}x{n} grid has {n * n} cells, too few for {len(agents)} agents", element="grid_size"
        )
    return Rules(
        task=task,
        agents=agents,
        grid_size=n,
        adjacency=game.adjacency,
        capture_each_move=game.capture_check == "after_each_move",
        prey_policy=game.prey_policy,
        prey_flee_probability=game.prey_flee_probability,
        prey_choose_free=game.prey_flee_blocked == "choose_free",
        all_or_nothing=game.long_move == "all_or_nothing",
        step_cap=game.step_cap,
        sights=tuple(_sight(agent, game) for agent in agents),
        slot_agents=_slot_agents(task),
        starts=_starts(task, len(hunters), game),
    )


def _sight(agent: AgentType, game: GameConfig) -> tuple[str, int]:
    """The ontology's sight range, replaced by ``game.sight_hunters`` (a hunter), then by
    ``game.sight[name]``, then by ``game.sight_all``."""
    if agent.sight_metric not in SIGHT_METRICS or agent.sight_radius < 0:
        raise ConfigError(
            f"agent type {agent.name}: sight {agent.sight_metric!r} radius {agent.sight_radius} is not "
            f"one of {', '.join(SIGHT_METRICS)} with a radius >= 0",
            element=agent.name,
        )
    sight = (agent.sight_metric, agent.sight_radius)
    if game.sight_hunters is not None and agent.role == "hunter":
        sight = (game.sight_hunters.metric, game.sight_hunters.radius)
    if agent.name in game.sight:
        sight = (game.sight[agent.name].metric, game.sight[agent.name].radius)
    if game.sight_all is not None:
        sight = (game.sight_all.metric, game.sight_all.radius)
    return sight


def _slot_agents(task: TaskSpec) -> tuple[tuple[int, ...], ...]:
    """Per hunter, the agent index in each slot: other hunters in agent order (self skipped), then prey."""
    kinds = [(slot.kind, slot.ordinal) for slot in task.slots]
    problem = slot_layout_problem(kinds, task.n_hunters, task.n_prey)
    if problem:
        raise ConfigError(f"task {task.name}: {problem}", element=task.name)
    result = []
    for hunter in range(task.n_hunters):
        others = [h for h in range(task.n_hunters) if h != hunter]
        row = []
        for kind, ordinal in kinds:
            row.append(hunter if kind == "self" else others[ordinal] if kind == "hunter" else task.n_hunters)
        result.append(tuple(row))
    return tuple(result)


def _starts(task: TaskSpec, n_hunters: int, game: GameConfig) -> tuple[Cell, ...]:
    """The start cells (hunters in order, then the prey): the config's for this task, else the defaults."""
    n = game.grid_size
    given = game.start_positions.get(task.name)
    cells = given or default_start_positions(task.name, n_hunters, 1, n)
    cells = [(int(x), int(y)) for x, y in cells]
    where = f"start_positions.{task.name}"
    # the user did not write the default cells: say so, and how to give them
    origin = "" if given else f"the default layout on a {n}x{n} grid fails ({where} sets the cells): "
    if len(cells) != n_hunters + 1:
        raise ConfigError(f"{len(cells)} start cells for {n_hunters + 1} agents", element=where)
    for x, y in cells:
        if not (0 <= x < n and 0 <= y < n):
            raise ConfigError(f"{origin}start cell ({x}, {y}) is outside the {n}x{n} grid", element=where)
    if len(set(cells)) != len(cells):
        raise ConfigError(f"{origin}two agents share a start cell: {cells}", element=where)
    return tuple(cells)


def distance_within(metric: str, dx: int, dy: int, radius: int) -> bool:
    """Whether a displacement lies within a sight range of that metric and radius.

    >>> distance_within("manhattan", 2, 2, 3), distance_within("chebyshev", 2, 2, 3)
    (False, True)
    >>> distance_within("euclidean", 2, 2, 2), distance_within("euclidean", 2, 1, 2)
    (False, False)
    """
    if metric == "chebyshev":
        return max(abs(dx), abs(dy)) <= radius
    if metric == "manhattan":
        return abs(dx) + abs(dy) <= radius
    return dx * dx + dy * dy <= radius * radius


class PursuitGame:
    """The pursuit game on an N x N grid.

    ## Description
    Hunters (learning agents) and one prey (fixed policy) move on an N x N grid. Agents act one after another
    in a fixed order, hunters in order then the prey; one round of moves is one step. No two agents share a
    cell and nobody leaves the grid: a move into an occupied or off-grid cell leaves the agent where it is.
    A multi-cell straight move (hunter 3's 2-cell moves) either stops before the first blocked cell
    (``stop_before_obstacle``) or fails whole (``all_or_nothing``); a jump that is not a straight line of unit
    steps checks only its final cell.

    ## Action Space
    Per agent type, its concrete actions from the action ontology, indexed by ``kcf:actionIndex``; an action
    moves by its ``(dx, dy)``.

    ## Observation Space
    A hunter observes one value per task slot (eq. 9/10): its own cell, then the other hunters in agent order
    (itself skipped), then the prey; a cell is ``x * N + y``, or ``N * N`` ("not seen") when the other agent
    is outside the hunter's sight range (metric and radius per agent type). :meth:`state_code` packs the slots
    into one integer in ``range(task.n_states(N))`` (mixed radix, self most significant).

    ## Starting State
    Every agent on its start cell (``GameConfig.start_positions``, else
    :func:`kcf.config.rules.default_start_positions`).

    ## Reward
    Every hunter receives ``LearningConfig.reward`` on capture, 0 otherwise (applied by the learner).

    ## Episode End
    Capture: every hunter is adjacent (4- or 8-neighbourhood) to the prey, tested at the end of the round or
    after every move. Truncation: the step cap. Positions are then reset to the start cells.

    >>> from kcf.config.rules import GameConfig
    >>> from kcf.model import ActionSpec, AgentType, StateSlot, TaskSpec
    >>> stay = (ActionSpec("urn:s", "stop", "stop", 0, 0, 0),)
    >>> hunter = AgentType("urn:h", "h", "h", "hunter", stay, "chebyshev", 1)
    >>> prey = AgentType("urn:p", "p", "p", "prey", stay, "chebyshev", 1)
    >>> slots = tuple(StateSlot(f"urn:{k}", k, k, i, k, 0) for i, k in enumerate(["self", "hunter", "prey"]))
    >>> task = TaskSpec("urn:t", "2v1", "2v1", 2, 1, slots)
    >>> game = PursuitGame(build_rules(task, [hunter, hunter], prey, GameConfig(grid_size=3)))
    >>> game.positions
    [(0, 0), (2, 0), (1, 1)]
    >>> game.captured()
    True
    """

    def __init__(self, rules: Rules) -> None:
        self.rules = rules
        self.positions: list[Cell] = list(rules.starts)

    def reset(self) -> None:
        """Put every agent back on its start cell."""
        self.positions = list(self.rules.starts)

    def inside(self, cell: Cell) -> bool:
        n = self.rules.grid_size
        return 0 <= cell[0] < n and 0 <= cell[1] < n

    def free(self, cell: Cell) -> bool:
        """Inside the grid and not occupied."""
        return self.inside(cell) and cell not in self.positions

    def move_result(self, agent: int, action: int) -> Cell:
        """The cell where ``agent`` would end up after ``action`` (its current cell if blocked)."""
        spec = self.rules.agents[agent].actions[action]
        steps, (ux, uy) = spec.path_steps, spec.unit_step
        x, y = self.positions[agent]
        reached = (x, y)
        for step in range(1, steps + 1):
            cell = (x + ux * step, y + uy * step)
            if not self.free(cell):
                return (x, y) if self.rules.all_or_nothing else reached
            reached = cell
        return reached

    def move(self, agent: int, action: int) -> bool:
        """Carry out ``action`` for ``agent``; returns whether it moved."""
        target = self.move_result(agent, action)
        moved = target != self.positions[agent]
        self.positions[agent] = target
        return moved

    def adjacent(self, a: Cell, b: Cell) -> bool:
        """Whether two distinct cells are neighbours under the capture adjacency."""
        dx, dy = abs(a[0] - b[0]), abs(a[1] - b[1])
        return dx + dy == 1 if self.rules.adjacency == 4 else max(dx, dy) == 1

    def captured(self) -> bool:
        """Every hunter is adjacent to the prey."""
        prey = self.positions[self.rules.prey_index]
        return all(self.adjacent(self.positions[h], prey) for h in range(self.rules.n_hunters))

    def sees(self, observer: int, other: int) -> bool:
        """Whether ``other`` is within ``observer``'s sight range."""
        metric, radius = self.rules.sights[observer]
        (ox, oy), (x, y) = self.positions[observer], self.positions[other]
        return distance_within(metric, x - ox, y - oy, radius)

    def cell_code(self, cell: Cell) -> int:
        return cell[0] * self.rules.grid_size + cell[1]

    def observation(self, hunter: int) -> tuple[int, ...]:
        """The slot values of ``hunter``'s observation (cell codes, ``N * N`` = not seen)."""
        values = []
        for slot, agent in enumerate(self.rules.slot_agents[hunter]):
            seen = slot == 0 or self.sees(hunter, agent)
            values.append(self.cell_code(self.positions[agent]) if seen else self.rules.n_cells)
        return tuple(values)

    def state_code(self, hunter: int) -> int:
        """The observation packed into one integer: ``self * (N²+1)^(k-1) + ...`` (mixed radix)."""
        return pack_observation(self.observation(hunter), self.rules.n_cells)

    def prey_sees_a_hunter(self) -> bool:
        return any(self.sees(self.rules.prey_index, h) for h in range(self.rules.n_hunters))

    def prey_candidates(self, flee: bool = True) -> list[int]:
        """The prey actions its policy chooses from, uniformly (see the module docs for the flee rule).

        ``random``, or ``flee`` with no hunter in sight: all its actions. ``flee`` with one seen hunter: the
        moves that maximise the squared Euclidean distance to it. With several: the "escape" moves, which
        increase the distance to the nearest seen hunter; if none does, those that maximise it. A move is
        judged by the cell it aims at: with ``stay`` the prey ignores walls and agents (a blocked choice then
        fails and it stays), with ``choose_free`` it only considers moves that would succeed.
        """
        prey = self.rules.prey_index
        actions = self.rules.agents[prey].actions
        seen = [h for h in range(self.rules.n_hunters) if self.sees(prey, h)]
        if self.rules.prey_policy == "random" or not seen or not flee:
            return list(range(len(actions)))
        x, y = self.positions[prey]

        def nearest(cell: Cell) -> int:
            return min(
                (cell[0] - hx) ** 2 + (cell[1] - hy) ** 2 for hx, hy in (self.positions[h] for h in seen)
            )

        options = []
        for spec in actions:
            target = (x + spec.dx, y + spec.dy)
            if self.rules.prey_choose_free and self.move_result(prey, spec.index) != target:
                continue
            options.append((spec.index, nearest(target), (spec.dx, spec.dy) != (0, 0)))
        if len(seen) > 1:
            now = nearest((x, y))
            escapes = [index for index, dist, moves in options if moves and dist > now]
            if escapes:
                return escapes
        best = max(dist for _, dist, _ in options)
        return [index for index, dist, _ in options if dist == best]

    def prey_action(self, draw: Callable[[], float]) -> int:
        """The prey's action; ``draw()`` gives uniforms in [0, 1).

        One draw picks among :meth:`prey_candidates`; before it, when the prey flees with a probability
        below 1 and sees a hunter, one draw decides whether it flees (``draw() < p``) or moves at random.
        """
        flee = True
        if (
            self.rules.prey_policy == "flee"
            and self.rules.prey_flee_probability < 1.0
            and self.prey_sees_a_hunter()
        ):
            flee = draw() < self.rules.prey_flee_probability
        candidates = self.prey_candidates(flee)
        return candidates[int(draw() * len(candidates))]

    def play_round(self, hunter_actions: Sequence[int], draw: Callable[[], float]) -> bool:
        """One step: every hunter's action in agent order, then the prey's; returns whether it is captured.

        ``draw()`` gives the prey's uniforms. With ``capture_check = after_each_move`` the round stops at the
        first move that captures.
        """
        for hunter, action in enumerate(hunter_actions):
            self.move(hunter, action)
            if self.rules.capture_each_move and self.captured():
                return True
        self.move(self.rules.prey_index, self.prey_action(draw))
        return self.captured()

    def render(self) -> str:
        """The grid as text, front row on top: ``1``.. hunters, ``P`` prey, ``.`` empty."""
        n = self.rules.grid_size
        rows = []
        for y in reversed(range(n)):
            row = ["."] * n
            for agent, (x, cell_y) in enumerate(self.positions):
                if cell_y == y:
                    row[x] = "P" if agent == self.rules.prey_index else str(agent + 1)
            rows.append(" ".join(row))
        return "\n".join(rows)


def pack_observation(values: Sequence[int], n_cells: int) -> int:
    """Mixed-radix state code: the self cell has ``n_cells`` values, every other slot ``n_cells + 1``.

    >>> pack_observation([3, 49, 10], 49)
    9960
    """
    code = values[0]
    for value in values[1:]:
        code = code * (n_cells + 1) + value
    return code
