"""The pursuit game's rules one by one, with expectations written from the paper (Sec. IV) and the rule
options of GameConfig. Every position is checked twice: in the readable game (kcf.sim.game) and in the
compiled kernel's game helpers (kcf.sim.kernel_game), which must agree."""

from __future__ import annotations

import numpy as np
import pytest

from kcf.config.rules import GameConfig, Sight
from kcf.errors import ConfigError
from kcf.sim import kernel_game as kernel
from kcf.sim.arrays import N_ACTIONS, SIGHT_METRIC, SIGHT_RADIUS, Board
from kcf.sim.game import PursuitGame, build_rules
from kcf.sim.packing import new_scratch, pack_rules
from tests.sim.sim_specs import agent, task

# action indexes (eq. 11-14)
FRONT, BACK, RIGHT, LEFT, STOP = 0, 1, 2, 3, 4
UPPER_RIGHT = 0
LONG_FRONT, LONG_RIGHT, H3_STOP = 0, 1, 5


def rules_for(hunters=("hunter1", "hunter2"), prey=None, **game):
    hunter_types = [agent(h) if isinstance(h, str) else h for h in hunters]
    return build_rules(task(len(hunter_types)), hunter_types, prey or agent("prey"), GameConfig(**game))


class Both:
    """One position in the readable game and in the kernel's arrays; every query is asked of both."""

    def __init__(self, rules, positions):
        self.rules = rules
        self.game = PursuitGame(rules)
        self.game.positions = [tuple(p) for p in positions]
        self.packed = pack_rules(rules)
        self.n = rules.grid_size
        self.pos = np.array(positions, dtype=np.int64)
        self.occ = np.zeros(self.n * self.n, dtype=np.int64)
        for i, (x, y) in enumerate(positions):
            self.occ[x * self.n + y] = i + 1
        self.board = Board(self.pos, self.occ)

    def move_result(self, agent_index, action):
        expected = self.game.move_result(agent_index, action)
        code = kernel._move_result(self.packed, self.board, agent_index, action)
        assert (code // self.n, code % self.n) == expected
        return expected

    def captured(self):
        expected = self.game.captured()
        assert kernel._captured(self.packed, self.board) == expected
        return expected

    def observation(self, hunter):
        expected = self.game.observation(hunter)
        obs = np.zeros(8, dtype=np.int64)
        code = kernel._observe(self.packed, self.board, hunter, obs)
        assert tuple(obs[: len(expected)]) == expected
        assert code == self.game.state_code(hunter)
        return expected

    def prey_candidates(self):
        expected = self.game.prey_candidates()
        prey = self.rules.prey_index
        metric, radius = self.packed.agents[prey, SIGHT_METRIC], self.packed.agents[prey, SIGHT_RADIUS]
        seen = [
            h
            for h in range(self.rules.n_hunters)
            if kernel._sees(metric, radius, *(self.pos[h] - self.pos[prey]))
        ]
        if self.rules.prey_policy == "random" or not seen:
            got = list(range(self.packed.agents[prey, N_ACTIONS]))
        else:
            scratch = new_scratch(self.packed)
            scratch.seen[: len(seen)] = seen
            count = kernel._flee(self.packed, self.board, scratch, len(seen))
            got = list(scratch.candidates[:count])
        assert got == expected
        return expected


def test_moves_follow_the_ontology_displacements():
    both = Both(rules_for(), [(3, 3), (6, 0), (0, 6)])
    assert both.move_result(0, FRONT) == (3, 4)  # front = +y
    assert both.move_result(0, BACK) == (3, 2)
    assert both.move_result(0, RIGHT) == (4, 3)  # right = +x
    assert both.move_result(0, LEFT) == (2, 3)
    assert both.move_result(0, STOP) == (3, 3)
    assert both.move_result(1, UPPER_RIGHT) == (6, 0)  # off the grid: stays


def test_nobody_leaves_the_grid():
    both = Both(rules_for(), [(0, 0), (6, 6), (3, 3)])
    assert both.move_result(0, LEFT) == (0, 0)
    assert both.move_result(0, BACK) == (0, 0)
    assert both.move_result(1, UPPER_RIGHT) == (6, 6)
    assert both.move_result(1, 1) == (6, 6)  # lower_right leaves to x = 7


def test_a_move_into_an_occupied_cell_leaves_the_agent_in_place():
    both = Both(rules_for(), [(2, 3), (3, 4), (3, 3)])
    assert both.move_result(0, RIGHT) == (2, 3)  # the prey is there
    assert both.move_result(1, 2) == (3, 4)  # hunter 2 lower_left -> (2, 3): hunter 1 is there
    assert both.move_result(2, LEFT) == (3, 3)


def test_a_diagonal_move_only_checks_its_target_cell():
    both = Both(rules_for(), [(1, 0), (0, 0), (0, 1)])
    assert both.move_result(1, UPPER_RIGHT) == (1, 1)


@pytest.mark.parametrize(
    ("long_move", "blocker", "expected"),
    [
        ("stop_before_obstacle", (2, 0), (1, 0)),  # stops before the agent on the final cell
        ("all_or_nothing", (2, 0), (0, 0)),
        ("stop_before_obstacle", (1, 0), (0, 0)),  # the first cell is blocked: no move at all
        ("all_or_nothing", (1, 0), (0, 0)),
        ("stop_before_obstacle", (6, 6), (2, 0)),  # free path
        ("all_or_nothing", (6, 6), (2, 0)),
    ],
)
def test_two_cell_moves_of_hunter3(long_move, blocker, expected):
    both = Both(rules_for(("hunter3", "hunter1"), long_move=long_move), [(0, 0), blocker, (4, 4)])
    assert both.move_result(0, LONG_RIGHT) == expected


@pytest.mark.parametrize(
    ("long_move", "expected"), [("stop_before_obstacle", (3, 6)), ("all_or_nothing", (3, 5))]
)
def test_a_two_cell_move_at_the_border(long_move, expected):
    both = Both(rules_for(("hunter3", "hunter1"), long_move=long_move), [(3, 5), (0, 0), (6, 0)])
    assert both.move_result(0, LONG_FRONT) == expected


def test_a_jump_checks_only_its_final_cell():
    knight = agent("knight", [("jump", 1, 2), ("stop", 0, 0)])
    both = Both(rules_for((knight, "hunter1"), long_move="all_or_nothing"), [(0, 0), (0, 1), (1, 1)])
    assert both.move_result(0, 0) == (1, 2)
    blocked = Both(rules_for((knight, "hunter1")), [(0, 0), (1, 2), (5, 5)])
    assert blocked.move_result(0, 0) == (0, 0)


def test_hunters_act_in_order_then_the_prey():
    rules = rules_for(prey=agent("prey", [("stop", 0, 0)]))
    game = PursuitGame(rules)
    game.positions = [(0, 0), (2, 0), (6, 6)]
    game.play_round(
        [RIGHT, 3], lambda: 0.5
    )  # both want (1, 0); hunter 1 moves first (hunter 2's 3 = upper_left)
    assert game.positions[:2] == [(1, 0), (1, 1)]
    game.positions = [(0, 0), (2, 0), (6, 6)]
    game.play_round([RIGHT, 2], lambda: 0.5)  # hunter 2 lower_left leaves the grid
    assert game.positions[:2] == [(1, 0), (2, 0)]
    prey_first = PursuitGame(rules_for())
    prey_first.positions = [(2, 3), (5, 5), (3, 3)]
    prey_first.play_round([RIGHT, 4], lambda: 0.0)  # the prey still stands on (3, 3) when hunter 1 moves
    assert prey_first.positions[0] == (2, 3)


@pytest.mark.parametrize(
    ("hunters", "adjacency", "captured"),
    [
        ([(2, 3), (4, 3)], 4, True),
        ([(2, 3), (4, 3)], 8, True),
        ([(2, 2), (4, 4)], 4, False),  # diagonal neighbours
        ([(2, 2), (4, 4)], 8, True),
        ([(2, 3), (5, 3)], 8, False),  # one hunter two cells away
        ([(3, 4), (3, 2)], 4, True),
    ],
)
def test_capture_requires_every_hunter_adjacent(hunters, adjacency, captured):
    both = Both(rules_for(adjacency=adjacency), [*hunters, (3, 3)])
    assert both.captured() is captured


def test_capture_after_each_move_ends_the_round_early():
    start = [(2, 3), (5, 4), (3, 3)]
    each_move = PursuitGame(rules_for(capture_check="after_each_move", adjacency=4))
    each_move.positions = list(start)
    assert each_move.play_round([STOP, 2], lambda: 0.0)  # hunter 2 lower_left -> (4, 3): captured at once
    assert each_move.positions[2] == (3, 3)  # the prey never moved
    end_of_round = PursuitGame(rules_for(capture_check="end_of_round", adjacency=4))
    end_of_round.positions = list(start)
    assert end_of_round.play_round([STOP, 2], lambda: 0.0) is False  # the prey flees front before the check
    assert end_of_round.positions[2] == (3, 4)


@pytest.mark.parametrize(
    ("metric", "radius", "other", "seen"),
    [
        ("manhattan", 3, (5, 4), True),  # |2| + |1| = 3
        ("manhattan", 3, (5, 5), False),  # 4
        ("chebyshev", 3, (6, 6), True),  # max = 3
        ("chebyshev", 3, (0, 6), True),
        ("chebyshev", 2, (6, 4), False),
        ("euclidean", 2, (5, 3), True),  # 2² = 4
        ("euclidean", 2, (5, 4), False),  # 5 > 4
        ("chebyshev", 0, (4, 3), False),
    ],
)
def test_sight_shapes(metric, radius, other, seen):
    hunter = agent("hunter1", sight=(metric, radius))
    both = Both(rules_for((hunter, "hunter2")), [(3, 3), (0, 0), other])
    cells = 49
    assert both.observation(0)[2] == (other[0] * 7 + other[1] if seen else cells)


def test_observation_slots_and_state_code():
    both = Both(rules_for(), [(0, 0), (6, 0), (3, 0)])
    # hunter 1 (manhattan 3): self (0,0) = 0; hunter 2 six cells away: not seen (49); prey (3,0) = 21
    assert both.observation(0) == (0, 49, 21)
    assert both.game.state_code(0) == 0 * 50 * 50 + 49 * 50 + 21
    # hunter 2 (chebyshev 3): self (6,0) = 42; hunter 1 not seen; prey at distance 3 seen
    assert both.observation(1) == (42, 49, 21)


def test_three_hunter_slots_follow_agent_order():
    both = Both(rules_for(("hunter1", "hunter2", "hunter3")), [(0, 0), (1, 1), (2, 2), (3, 3)])
    assert both.observation(1) == (8, 0, 16, 24)  # self, hunter 1, hunter 3, prey
    assert both.observation(2) == (16, 0, 8, 24)


def test_sight_overrides():
    far = [(0, 0), (6, 6), (3, 3)]
    wide = Both(rules_for(sight={"hunter1": Sight(metric="chebyshev", radius=6)}), far)
    assert wide.observation(0) == (0, 48, 24)
    blind = Both(rules_for(sight_all=Sight(metric="chebyshev", radius=0)), far)
    assert blind.observation(0) == (0, 49, 49) and blind.observation(1) == (48, 49, 49)


def test_sight_hunters_is_every_hunter_type_whatever_its_name_and_not_the_prey():
    knight = agent("hunter4", moves=[("stop", 0, 0)], sight=("manhattan", 1), role="hunter")
    rules = rules_for(("hunter1", knight), sight_hunters=Sight(metric="chebyshev", radius=4))
    assert rules.sights[:2] == (("chebyshev", 4), ("chebyshev", 4))  # a type the preset never named too
    assert rules.sights[2] == (agent("prey").sight_metric, agent("prey").sight_radius)
    named = rules_for(sight_hunters=Sight(radius=4), sight={"hunter2": Sight(metric="manhattan", radius=2)})
    assert named.sights[:2] == (("chebyshev", 4), ("manhattan", 2))  # a name set on top of it wins


def test_prey_moves_at_random_when_it_sees_no_hunter():
    both = Both(rules_for(sight={"prey": Sight(radius=1)}), [(0, 0), (6, 6), (3, 3)])
    assert both.prey_candidates() == [FRONT, BACK, RIGHT, LEFT, STOP]


def test_random_prey_ignores_hunters():
    both = Both(rules_for(prey_policy="random"), [(4, 3), (6, 6), (3, 3)])
    assert both.prey_candidates() == [FRONT, BACK, RIGHT, LEFT, STOP]


def test_prey_moves_away_from_a_single_seen_hunter():
    sight = {"prey": Sight(radius=2)}
    assert Both(rules_for(sight=sight), [(4, 3), (0, 6), (3, 3)]).prey_candidates() == [LEFT]
    # hunter diagonally ahead-right: back and left both reach squared distance 5
    assert Both(rules_for(sight=sight), [(4, 4), (0, 6), (3, 3)]).prey_candidates() == [BACK, LEFT]


def test_prey_escape_directions_with_several_seen_hunters():
    # hunters right and left: front and back increase the distance to the nearest (1 -> 2)
    assert Both(rules_for(), [(4, 3), (2, 3), (3, 3)]).prey_candidates() == [FRONT, BACK]
    # hunter diagonal ahead-right and one on the left: only back gets away from both
    assert Both(rules_for(), [(4, 4), (2, 3), (3, 3)]).prey_candidates() == [BACK]
    # cornered: a prey that ignores walls ("stay") aims off the grid; one that chooses free cells stays
    cornered = [(1, 0), (0, 1), (0, 0)]
    assert Both(rules_for(prey_flee_blocked="stay"), cornered).prey_candidates() == [BACK, LEFT]
    assert Both(rules_for(prey_flee_blocked="choose_free"), cornered).prey_candidates() == [STOP]


def test_blocked_flee_stays_or_chooses_a_free_cell():
    positions = [(1, 3), (6, 6), (0, 3)]  # prey on the left border, hunter on its right
    stay = Both(rules_for(prey_flee_blocked="stay", sight={"prey": Sight(radius=2)}), positions)
    assert stay.prey_candidates() == [LEFT]  # flees into the wall ...
    assert stay.move_result(2, LEFT) == (0, 3)  # ... and stays
    free = Both(rules_for(prey_flee_blocked="choose_free", sight={"prey": Sight(radius=2)}), positions)
    assert free.prey_candidates() == [FRONT, BACK]


def test_reset_restores_the_start_cells():
    game = PursuitGame(rules_for())
    game.positions = [(1, 1), (2, 2), (5, 5)]
    game.reset()
    assert game.positions == [(0, 0), (6, 0), (3, 3)]
    corners = PursuitGame(rules_for(("hunter1", "hunter2", "hunter3")))
    assert corners.positions == [(0, 0), (6, 0), (0, 6), (6, 6)]
    custom = PursuitGame(rules_for(start_positions={"2v1": [(1, 1), (5, 1), (3, 5)]}))
    assert custom.positions == [(1, 1), (5, 1), (3, 5)]


def test_render_draws_the_grid_front_row_on_top():
    game = PursuitGame(rules_for(grid_size=3, start_positions={"2v1": [(0, 0), (2, 0), (1, 2)]}))
    assert game.render() == ". P .\n. . .\n1 . 2"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"hunters": ("hunter1",)}, "has 2 hunters, got 1"),
        ({"start_positions": {"2v1": [(0, 0), (0, 0), (3, 3)]}}, "share a start cell"),
        ({"start_positions": {"2v1": [(0, 0), (9, 0), (3, 3)]}}, "outside the 7x7 grid"),
        ({"start_positions": {"2v1": [(0, 0), (6, 0), (3, -1)]}}, r"start cell \(3, -1\) is outside"),
        ({"grid_size": 3, "start_positions": {"2v1": [(0, 0), (2, 0), (3, 3)]}}, "outside the 3x3 grid"),
        ({"start_positions": {"2v1": [(0, 0), (3, 3)]}}, "2 start cells for 3 agents"),
    ],
)
def test_bad_line_ups_are_config_errors(kwargs, message):
    hunters = [agent(h) for h in kwargs.pop("hunters", ("hunter1", "hunter2"))]
    with pytest.raises(ConfigError, match=message):
        build_rules(task(2), hunters, agent("prey"), GameConfig(**kwargs))


def test_a_grid_too_small_for_the_agents():
    hunters = [agent("hunter1")] * 4
    with pytest.raises(ConfigError, match="too few for 5 agents"):
        build_rules(task(4), hunters, agent("prey"), GameConfig(grid_size=2))


def test_a_prey_type_cannot_hunt():
    with pytest.raises(ConfigError, match="is a prey, used as a hunter"):
        build_rules(task(2), [agent("prey"), agent("hunter1")], agent("prey"), GameConfig())


def test_prey_flees_with_a_probability():
    positions = [(4, 3), (0, 6), (3, 3)]  # one hunter on the prey's right: fleeing means LEFT
    rules = rules_for(prey_flee_probability=0.5, sight={"prey": Sight(radius=2)})

    def action(draws):
        game = PursuitGame(rules)
        game.positions = list(positions)
        stream = iter(draws)
        return game.prey_action(lambda: next(stream))

    assert action([0.3, 0.0]) == LEFT  # 0.3 < 0.5: flees; the second draw picks among [LEFT]
    assert action([0.7, 0.0]) == FRONT  # 0.7 >= 0.5: random; the second draw picks FRONT of all five
    assert action([0.7, 0.99]) == STOP
    never = PursuitGame(rules_for(prey_flee_probability=0.0, sight={"prey": Sight(radius=2)}))
    never.positions = list(positions)
    assert never.prey_action(iter([0.0, 0.5]).__next__) == RIGHT  # random: index 2 of 5
    always = PursuitGame(rules_for(sight={"prey": Sight(radius=2)}))  # p = 1: one draw only
    always.positions = list(positions)
    assert always.prey_action(iter([0.9]).__next__) == LEFT


def test_an_unknown_sight_metric():
    blurry = agent("hunter1", sight=("hexagonal", 2))
    with pytest.raises(ConfigError, match="sight 'hexagonal' radius 2"):
        build_rules(task(2), [blurry, agent("hunter2")], agent("prey"), GameConfig())


def test_default_start_cells_that_do_not_fit_say_how_to_set_them():
    # 2x2 grid, 2v1: hunters in the bottom corners, the "centre" (0, 0) is a hunter's corner
    with pytest.raises(ConfigError, match=r"default layout on a 2x2 grid fails \(start_positions.2v1 sets"):
        build_rules(task(2), [agent("hunter1"), agent("hunter2")], agent("prey"), GameConfig(grid_size=2))
    given = GameConfig(grid_size=2, start_positions={"2v1": [(0, 0), (1, 0), (1, 1)]})
    assert build_rules(task(2), [agent("hunter1"), agent("hunter2")], agent("prey"), given).starts == (
        (0, 0),
        (1, 0),
        (1, 1),
    )

