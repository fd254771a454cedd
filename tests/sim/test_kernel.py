"""The compiled kernel against the pure-Python reference and against numbers computed by hand."""

from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from kcf.config.rules import GameConfig, LearningConfig
from kcf.sim import CheckedSource, HunterSetup, TransferSource, kernel, learn
from kcf.sim.packing import pack_transfer
from kcf.sim.reference import blend_values, boltzmann_choice, reference_learn
from kcf.sim.rng import PySplitMix64, new_state, next_u64, next_uniform
from tests.sim.sim_specs import COMBOS_3V1_TO_2V1, H1_TO_H2, agent, identity_mapping, mapping, task

# H2 -> H3 by the brief: long_front->{upper_right, upper_left}, long_right->{upper_right, lower_right},
# lower_right->{lower_right}, lower_left->{lower_left}, long_left->{lower_left, upper_left}, stop->{stop}
H2_TO_H3 = [[0, 3], [0, 1], [1], [2], [2, 3], [4]]


def test_splitmix64_known_values_and_python_twin():
    # SplitMix64 seeded with 0: the published first outputs
    state = new_state(0)
    assert [int(next_u64(state)) for _ in range(3)] == [
        0xE220A8397B1DCDAF,
        0x6E789E6AA1B965F4,
        0x06C45D188009454F,
    ]
    twin = PySplitMix64(12345)
    state = new_state(12345)
    assert [next_uniform(state) for _ in range(100)] == [twin.uniform() for _ in range(100)]


def assert_same(a, b):
    np.testing.assert_array_equal(a.steps, b.steps)
    assert a.capped == b.capped and a.agent_steps == b.agent_steps
    for left, right in zip(a.q_tables, b.q_tables, strict=True):
        assert left.dtype == right.dtype == np.float32
        np.testing.assert_array_equal(left, right)  # bit for bit (no NaN here)


GAMES = {  # 5x5 grids keep the pure-Python side fast; one paper-size 7x7 run
    "calibrated_7x7": (GameConfig.preset("calibrated"), 80),
    "calibrated": (GameConfig.preset("calibrated", grid_size=5), 300),
    "text": (GameConfig.preset("text", grid_size=5), 300),
    "flee_free_each_move": (
        GameConfig(grid_size=5, prey_flee_blocked="choose_free", capture_check="after_each_move"),
        300,
    ),
    "capped": (GameConfig(grid_size=5, step_cap=40), 300),
    "flee_sometimes": (GameConfig(grid_size=5, prey_flee_probability=0.6), 300),
}
SLOW_GAMES = {"calibrated_7x7", "calibrated", "flee_sometimes"}  # more than a second of pure Python each


@pytest.mark.parametrize(
    "name",
    [pytest.param(n, marks=pytest.mark.slow) if n in SLOW_GAMES else n for n in sorted(GAMES)],
)
def test_kernel_equals_reference_2v1(name):
    game, episodes = GAMES[name]
    hunters = [HunterSetup(agent("hunter1")), HunterSetup(agent("hunter3"))]
    args = (task(2), hunters, agent("prey"), game, LearningConfig(), episodes, 7)
    assert_same(learn(*args), reference_learn(*args))


SMALL = GameConfig.preset("calibrated", grid_size=5)


@pytest.fixture(scope="module")
def source_2v1():
    hunters = [HunterSetup(agent("hunter1")), HunterSetup(agent("hunter2"))]
    return learn(task(2), hunters, agent("prey"), SMALL, LearningConfig(), 300, 1)


@pytest.mark.slow  # the pure-Python reference, 300 episodes twice
@pytest.mark.parametrize("aggregation", ["mean", "max"])
def test_kernel_equals_reference_with_transfer(source_2v1, aggregation):
    h1, h2 = source_2v1.q_tables
    hunters = [
        HunterSetup(
            agent("hunter2"),
            (
                TransferSource(h1, mapping("hunter1", "hunter2", H1_TO_H2), 0.3),
                TransferSource(h2, identity_mapping("hunter2"), 0.4),
            ),
        ),
        HunterSetup(agent("hunter3"), (TransferSource(h2, mapping("hunter2", "hunter3", H2_TO_H3)),)),
    ]
    learning = LearningConfig(aggregation=aggregation)
    args = (task(2), hunters, agent("prey"), SMALL, learning, 300, 3)
    assert_same(learn(*args), reference_learn(*args))


@pytest.mark.parametrize("with_transfer", [False, pytest.param(True, marks=pytest.mark.slow)])
def test_kernel_equals_reference_3v1_small_grid(with_transfer):
    game = GameConfig(grid_size=4, adjacency=8, prey_policy="random")
    source = None
    if with_transfer:
        pair = [HunterSetup(agent("hunter1")), HunterSetup(agent("hunter2"))]
        source = learn(task(2), pair, agent("prey"), game, LearningConfig(), 100, 2).q_tables

    def setup(name, index):
        if source is None:
            return HunterSetup(agent(name))
        chi_a = [[a] for a in range(5)] if name == "hunter1" else H1_TO_H2 if name == "hunter2" else None
        chi = mapping("hunter1", name, chi_a, "2v1", "3v1", COMBOS_3V1_TO_2V1)
        return HunterSetup(agent(name), (TransferSource(source[0], chi),))

    hunters = [setup("hunter1", 0), setup("hunter2", 1), setup("hunter1", 2)]
    args = (task(3), hunters, agent("prey"), game, LearningConfig(), 200, 11)
    assert_same(learn(*args), reference_learn(*args))


def test_boltzmann_probabilities_by_hand():
    # values 0.5 and 0.5 + T ln 3: p = 1/4 and 3/4 (eq. 3)
    values = [0.5, 0.5 + 0.01 * math.log(3.0)]
    assert boltzmann_choice(values, 0.01, 0.2499) == 0
    assert boltzmann_choice(values, 0.01, 0.2501) == 1
    # large values (exp(Q/T) = exp(100000) would overflow): still p = 1/(1+e), e/(1+e)
    big = [1000.0, 1000.01]
    assert boltzmann_choice(big, 0.01, 1 / (1 + math.e) - 1e-9) == 0
    assert boltzmann_choice(big, 0.01, 1 / (1 + math.e) + 1e-9) == 1
    counts = np.zeros(2)
    state, weights = new_state(5), np.zeros(2)
    for _ in range(40_000):
        counts[kernel.boltzmann(np.array(values), 2, 1 / 0.01, state, weights)] += 1
    assert abs(counts[0] / 40_000 - 0.25) < 0.01  # 4.6 standard deviations
    # the compiled selection on the large values: p(first) = 1/(1+e) = 0.269 (a naive exp gives inf/inf = NaN)
    counts = np.zeros(2)
    for _ in range(40_000):
        counts[kernel.boltzmann(np.array(big), 2, 1 / 0.01, state, weights)] += 1
    assert abs(counts[0] / 40_000 - 1 / (1 + math.e)) < 0.01


@pytest.mark.parametrize(
    ("values", "expected"),
    [
        ([0.0] * 5, [0.2] * 5),  # all default
        ([0.3, 0.3, 0.3, 0.3, 0.3, 0.3], [1 / 6] * 6),
        ([0.5, 0.1, 0.5, 0.2, 0.1], [0.5, 0.0, 0.5, 0.0, 0.0]),  # exp(-30) and below: never in 100 000
    ],
)
def test_ties_are_uniform(values, expected):
    draws = 100_000
    state, weights = new_state(2024), np.zeros(len(values))
    counts = np.zeros(len(values))
    for _ in range(draws):
        counts[kernel.boltzmann(np.array(values), len(values), 1 / 0.01, state, weights)] += 1
    frequencies = counts / draws
    # sd of a frequency near 0.2 is 0.0013; 0.008 is six of them, far below any systematic bias worth a bug
    np.testing.assert_allclose(frequencies, expected, atol=0.008)
    chi_square = sum(
        (c - draws * p) ** 2 / (draws * p) for c, p in zip(counts, expected, strict=True) if p > 0
    )
    assert chi_square < 30.0


def toy_transfer(aggregation="mean", tau=0.5):
    """A 2x2 grid 2v1 source table for hunter 1 with one hand-filled row, mapped onto hunter 2."""
    n_cells = 4
    table = np.zeros((n_cells * 5 * 5, 5), dtype=np.float32)
    observation = (1, 4, 3)  # self at cell 1, other hunter not seen, prey at cell 3
    table[1 * 25 + 4 * 5 + 3] = [0.2, 0.4, 0.6, 0.8, 1.0]  # front, back, right, left, stop
    source = CheckedSource(table, mapping("hunter1", "hunter2", H1_TO_H2), tau, aggregation == "max")
    return source, observation, n_cells


@pytest.mark.parametrize(
    ("aggregation", "expected"),
    [
        # Q_j = 0.5 * 0.1 + 0.5 * mean(...): upper_right {front, right}, lower_right {back, right},
        # lower_left {back, left}, upper_left {front, left}, stop {stop}
        ("mean", [0.05 + 0.5 * 0.4, 0.05 + 0.5 * 0.5, 0.05 + 0.5 * 0.6, 0.05 + 0.5 * 0.5, 0.05 + 0.5 * 1.0]),
        ("max", [0.05 + 0.5 * 0.6, 0.05 + 0.5 * 0.6, 0.05 + 0.5 * 0.8, 0.05 + 0.5 * 0.8, 0.05 + 0.5 * 1.0]),
    ],
)
def test_eq8_on_a_toy_table(aggregation, expected):
    source, observation, n_cells = toy_transfer(aggregation)
    target = [0.1] * 5
    np.testing.assert_allclose(blend_values(target, observation, [source], n_cells), expected, rtol=1e-6)
    packed = pack_transfer([[source]], 5)
    q = np.full(5, 0.1, dtype=np.float32)
    out, bases = np.zeros(5), np.zeros(4, dtype=np.int64)
    kernel.blend(packed, 0, 0, 5, np.array(observation, dtype=np.int64), q, n_cells, out, bases, 0)
    np.testing.assert_allclose(out, expected, rtol=1e-6)
    np.testing.assert_array_equal(out, blend_values([float(v) for v in q], observation, [source], n_cells))


def test_eq8_unmapped_action_and_state_combos():
    n_cells = 4
    table = np.zeros((n_cells * 25, 5), dtype=np.float32)
    # target 3v1 observation: self 0, hunter A at cell 2, hunter B not seen, prey at cell 3
    table[0 * 25 + 2 * 5 + 3, 0] = 0.8  # combo 1: second hunter = A
    table[0 * 25 + 4 * 5 + 3, 0] = 0.4  # combo 2: second hunter = B (not seen)
    chi = mapping("hunter1", "hunter1", [[0], [], [2], [3], [4]], "2v1", "3v1", COMBOS_3V1_TO_2V1)
    source = CheckedSource(table, chi, 0.5, False)
    got = blend_values([0.2] * 5, (0, 2, 4, 3), [source], n_cells)
    assert got[0] == pytest.approx(0.1 + 0.5 * (0.5 * 0.8 + 0.5 * 0.4))
    assert got[1] == pytest.approx(0.2)  # no source action: Q_j = Q_t
    assert got[2] == pytest.approx(0.1)


def test_q_update_by_hand_at_capture():
    # Only "stop": the hunters stand adjacent to the prey and capture it at the end of every first round.
    stop = [("stop", 0, 0)]
    hunters = [HunterSetup(agent("hunter1", stop)), HunterSetup(agent("hunter2", stop))]
    game = GameConfig(start_positions={"2v1": [(2, 3), (4, 3), (3, 3)]})
    result = learn(task(2), hunters, agent("prey", stop), game, LearningConfig(), 3, 0)
    np.testing.assert_array_equal(result.steps, [1, 1, 1])
    # Q <- Q + 0.1 (1 - Q) three times: 0.1, 0.19, 0.271
    state = 2 * 7 + 3  # hunter 1 at (2, 3) sees hunter 2 at (4, 3) and the prey at (3, 3) (manhattan 3)
    row = (state * 50 + (4 * 7 + 3)) * 50 + (3 * 7 + 3)
    assert result.q_tables[0][row, 0] == pytest.approx(0.271, abs=1e-6)
    assert np.count_nonzero(result.q_tables[0]) == 1


def test_q_update_by_hand_without_reward():
    # Nobody moves, nobody is captured: Q(s, stop) <- Q + 0.1 (0.99 Q - Q), twice per capped 3-step episode.
    stop = [("stop", 0, 0)]
    hunters = [HunterSetup(agent("hunter1", stop)), HunterSetup(agent("hunter2", stop))]
    learning = LearningConfig(q0=0.5)
    result = learn(task(2), hunters, agent("prey", stop), GameConfig(step_cap=3), learning, 1, 0)
    assert result.capped == 1 and result.steps[0] == 3
    first = 0.5 + 0.1 * (0.99 * 0.5 - 0.5)  # 0.4995
    second = first + 0.1 * (0.99 * first - first)  # 0.4990005
    touched = result.q_tables[0][result.q_tables[0] != np.float32(0.5)]
    np.testing.assert_allclose(touched, [second], rtol=1e-6)


def _run_seed(seed):
    hunters = [HunterSetup(agent("hunter1")), HunterSetup(agent("hunter2"))]
    result = learn(
        task(2), hunters, agent("prey"), GameConfig.preset("calibrated"), LearningConfig(), 200, seed
    )
    return result.steps, [t.copy() for t in result.q_tables]


def test_same_seed_same_result_alone_and_in_parallel():
    alone = _run_seed(42)
    again = _run_seed(42)
    np.testing.assert_array_equal(alone[0], again[0])
    with ProcessPoolExecutor(2) as pool:
        parallel = list(pool.map(_run_seed, [42, 42, 43]))
    for steps, tables in parallel[:2]:
        np.testing.assert_array_equal(steps, alone[0])
        for left, right in zip(tables, alone[1], strict=True):
            np.testing.assert_array_equal(left, right)
    assert not np.array_equal(parallel[2][0], alone[0])


@pytest.mark.slow  # the pure-Python reference
def test_kernel_equals_reference_when_continuing_from_initial_tables(source_2v1):
    hunters = [
        HunterSetup(agent("hunter1"), initial_q=source_2v1.q_tables[0]),
        HunterSetup(
            agent("hunter2"),
            (TransferSource(source_2v1.q_tables[0], mapping("hunter1", "hunter2", H1_TO_H2)),),
            initial_q=source_2v1.q_tables[1],
        ),
    ]
    args = (task(2), hunters, agent("prey"), SMALL, LearningConfig(), 200, 4)
    kernel_result, reference_result = learn(*args), reference_learn(*args)
    assert_same(kernel_result, reference_result)
    assert not np.array_equal(kernel_result.q_tables[0], source_2v1.q_tables[0])  # it went on learning ...
    assert source_2v1.q_tables[0].any()  # ... on a copy


def test_eq8_takes_the_tau_of_the_episode():
    # a schedule 0.9 -> 0.2: episode 1 weighs the toy row by 0.2 and the target's own value by 0.8
    source, observation, n_cells = toy_transfer()
    scheduled = CheckedSource(source.q_table, source.mapping, 0.9, False, np.array([0.9, 0.2]))
    q = np.full(5, 0.1, dtype=np.float32)
    packed, out, bases = pack_transfer([[scheduled]], 5), np.zeros(5), np.zeros(4, dtype=np.int64)
    expected = {0: [0.1 * 0.1 + 0.9 * v for v in (0.4, 0.5, 0.6, 0.5, 1.0)],
                1: [0.8 * 0.1 + 0.2 * v for v in (0.4, 0.5, 0.6, 0.5, 1.0)]}  # fmt: skip
    for episode, values in expected.items():
        kernel.blend(packed, 0, 0, 5, np.array(observation, dtype=np.int64), q, n_cells, out, bases, episode)
        np.testing.assert_allclose(out, values, rtol=1e-6)
        reference = blend_values([float(v) for v in q], observation, [scheduled], n_cells, episode)
        np.testing.assert_array_equal(out, reference)


@pytest.mark.slow  # the pure-Python reference, 120 episodes of two blending hunters per schedule
@pytest.mark.parametrize(
    "tau",
    [  # each schedule reaches its end value (linear: episode 60; exponential: ~episode 69) well before 120
        {"schedule": "linear", "start": 0.9, "end": 0.05, "episodes": 60},
        {"schedule": "exponential", "start": 0.8, "floor": 0.1, "rate": 0.97},
    ],
)
def test_kernel_equals_reference_with_a_tau_schedule(source_2v1, tau):
    h1, h2 = source_2v1.q_tables
    hunters = [
        HunterSetup(agent("hunter1"), (TransferSource(h1, identity_mapping("hunter1")),)),
        # a source with its own constant τ beside a scheduled one: 0.05 + peak 0.9 < 1
        HunterSetup(
            agent("hunter2"),
            (
                TransferSource(h1, mapping("hunter1", "hunter2", H1_TO_H2), 0.05),
                TransferSource(h2, identity_mapping("hunter2")),
            ),
        ),
    ]
    learning = LearningConfig.model_validate({"tau": tau})
    args = (task(2), hunters, agent("prey"), SMALL, learning, 120, 5)
    scheduled = learn(*args)
    assert_same(scheduled, reference_learn(*args))
    constant = learn(*args[:4], LearningConfig(tau=0.5), 120, 5)
    assert not np.array_equal(scheduled.steps, constant.steps)  # the schedule is used, not the default
