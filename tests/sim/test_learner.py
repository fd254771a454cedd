"""The learning API (kcf.sim.learner): results users rely on, learning progress, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from kcf.config.rules import GameConfig, LearningConfig
from kcf.errors import ConfigError, KnowledgeError, MappingError, UnknownNameError
from kcf.experiment import simulate
from kcf.sim import HunterSetup, TransferSource, learn
from tests.sim.sim_specs import COMBOS_3V1_TO_2V1, H1_TO_H2, agent, identity_mapping, mapping, task

CALIBRATED = GameConfig.preset("calibrated")


def pair(*sources_per_hunter, names=("hunter1", "hunter2")):
    sources = list(sources_per_hunter) + [()] * (len(names) - len(sources_per_hunter))
    return [HunterSetup(agent(name), tuple(s)) for name, s in zip(names, sources, strict=True)]


def test_result_shapes_and_counts():
    result = learn(
        task(2), pair(names=("hunter1", "hunter3")), agent("prey"), CALIBRATED, LearningConfig(), 50, 0
    )
    assert result.steps.shape == (50,) and result.steps.dtype == np.int64
    assert (result.steps >= 1).all()
    assert [t.shape for t in result.q_tables] == [(49 * 50 * 50, 5), (49 * 50 * 50, 6)]
    assert all(t.dtype == np.float32 for t in result.q_tables)
    # capture checked at the end of the round: every step is one turn of each hunter
    assert result.agent_steps == 2 * int(result.steps.sum())
    assert result.capped == 0 and result.elapsed_s > 0


def test_capped_episodes_are_counted():
    result = learn(task(2), pair(), agent("prey"), GameConfig(step_cap=5), LearningConfig(), 30, 0)
    assert result.steps.max() <= 5
    assert result.capped == int((result.steps == 5).sum()) > 0


def test_learning_shortens_episodes_on_2v1():
    result = learn(task(2), pair(), agent("prey"), CALIBRATED, LearningConfig(), 2000, 0)
    first, last = result.steps[:200].mean(), result.steps[-200:].mean()
    # random hunters need about 300 steps here; after 2000 episodes the hunters are well below that
    assert last < 0.75 * first, (first, last)


def test_self_transfer_helps_at_the_start():
    source = learn(task(2), pair(), agent("prey"), CALIBRATED, LearningConfig(), 2000, 0).q_tables
    plain = learn(task(2), pair(), agent("prey"), CALIBRATED, LearningConfig(), 200, 5)
    hunters = pair(
        [TransferSource(source[0], identity_mapping("hunter1"))],
        [TransferSource(source[1], identity_mapping("hunter2"))],
    )
    reused = learn(task(2), hunters, agent("prey"), CALIBRATED, LearningConfig(), 200, 5)
    assert reused.steps.mean() < 0.75 * plain.steps.mean()


def test_the_source_table_is_not_modified():
    source = learn(task(2), pair(), agent("prey"), CALIBRATED, LearningConfig(), 100, 0).q_tables[0]
    before = source.copy()
    learn(
        task(2),
        pair([TransferSource(source, identity_mapping("hunter1"))]),
        agent("prey"),
        CALIBRATED,
        LearningConfig(),
        100,
        1,
    )
    np.testing.assert_array_equal(source, before)


def zeros(n_slots=3, n_actions=5, n=7):
    cells = n * n
    return np.zeros((cells * (cells + 1) ** (n_slots - 1), n_actions), dtype=np.float32)


@pytest.mark.parametrize("tau", [0.0, 1.0, -0.2, 1.5])
def test_tau_outside_the_open_unit_interval(tau):
    hunters = pair([TransferSource(zeros(), identity_mapping("hunter1"), tau)])
    with pytest.raises(ConfigError, match="must lie in"):
        learn(task(2), hunters, agent("prey"), CALIBRATED, LearningConfig(), 1, 0)


def test_taus_of_several_sources_must_sum_below_one():
    sources = [TransferSource(zeros(), identity_mapping("hunter1"), 0.5)] * 2
    with pytest.raises(ConfigError, match="sum to 1"):
        learn(task(2), pair(sources), agent("prey"), CALIBRATED, LearningConfig(), 1, 0)


def test_a_source_table_of_the_wrong_shape():
    hunters = pair([TransferSource(zeros(n=5), identity_mapping("hunter1"))])
    with pytest.raises(KnowledgeError, match=r"shape \(16900, 5\); the mapping needs \(122500, >= 5\)"):
        learn(task(2), hunters, agent("prey"), CALIBRATED, LearningConfig(), 1, 0)
    few_actions = pair([TransferSource(zeros(n_actions=3), identity_mapping("hunter1"))])
    with pytest.raises(KnowledgeError, match="hunter1"):
        learn(task(2), few_actions, agent("prey"), CALIBRATED, LearningConfig(), 1, 0)


def test_a_mapping_for_another_agent_or_task():
    wrong_agent = pair([TransferSource(zeros(), mapping("hunter1", "hunter2", H1_TO_H2))])
    with pytest.raises(MappingError, match="targets hunter2/2v1, not hunter1/2v1"):
        learn(task(2), wrong_agent, agent("prey"), CALIBRATED, LearningConfig(), 1, 0)
    chi = mapping("hunter1", "hunter1", [[a] for a in range(5)], "2v1", "3v1", COMBOS_3V1_TO_2V1)
    wrong_task = pair([TransferSource(zeros(), chi)])
    with pytest.raises(MappingError, match="not hunter1/2v1"):
        learn(task(2), wrong_task, agent("prey"), CALIBRATED, LearningConfig(), 1, 0)


def test_a_3v1_mapping_onto_a_2v1_source_runs():
    chi = mapping("hunter1", "hunter1", [[a] for a in range(5)], "2v1", "3v1", COMBOS_3V1_TO_2V1)
    game = GameConfig.preset("calibrated", grid_size=4)
    hunters = [
        HunterSetup(agent("hunter1"), (TransferSource(zeros(n=4), chi),)),
        HunterSetup(agent("hunter2")),
        HunterSetup(agent("hunter3")),
    ]
    result = learn(task(3), hunters, agent("prey"), game, LearningConfig(), 20, 0)
    assert result.steps.shape == (20,)


def test_a_resolved_3v1_mapping_acts_like_the_briefs_state_combos(kb):
    # χ_S 3v1 -> 2v1 by the brief: combos [[0, 1, 3], [0, 2, 3]], weights 1/2 each; χ_A h1 -> h1 identity
    game = GameConfig.preset("calibrated", grid_size=4)
    source = learn(task(2), pair(), agent("prey"), game, LearningConfig(), 100, 0).q_tables[0]
    trio = ("hunter1", "hunter2", "hunter3")

    def run(agents, the_task, chi):
        hunters = [HunterSetup(agents[0], (TransferSource(source, chi),)), *map(HunterSetup, agents[1:])]
        return learn(the_task, hunters, agent("prey"), game, LearningConfig(), 60, 2)

    resolved_chi = kb.resolve("hunter1", "hunter1", "2v1", "3v1")
    resolved = run([kb.agent(n) for n in trio], kb.task("3v1"), resolved_chi)
    chi = mapping("hunter1", "hunter1", [[a] for a in range(5)], "2v1", "3v1", COMBOS_3V1_TO_2V1)
    by_hand = run([agent(n) for n in trio], task(3), chi)
    np.testing.assert_array_equal(resolved.steps, by_hand.steps)
    np.testing.assert_array_equal(resolved.q_tables[0], by_hand.q_tables[0])


def test_simulate_from_names(kb):
    result = simulate(task="2v1", hunters=("hunter1", "hunter2"), episodes=30, seed=3, game=CALIBRATED, kb=kb)
    again = learn(
        kb.task("2v1"),
        [HunterSetup(kb.agent("hunter1")), HunterSetup(kb.agent("hunter2"))],
        kb.agent("prey"),
        CALIBRATED,
        LearningConfig(),
        30,
        3,
    )
    np.testing.assert_array_equal(result.steps, again.steps)


def test_the_ontology_agents_behave_like_the_hand_made_ones(kb):
    from_ontology = simulate(
        task="3v1",
        hunters=("hunter1", "hunter2", "hunter3"),
        episodes=20,
        seed=9,
        game=GameConfig.preset("calibrated", grid_size=4),
        kb=kb,
    )
    by_hand = learn(
        task(3),
        pair(names=("hunter1", "hunter2", "hunter3")),
        agent("prey"),
        GameConfig.preset("calibrated", grid_size=4),
        LearningConfig(),
        20,
        9,
    )
    np.testing.assert_array_equal(from_ontology.steps, by_hand.steps)


def test_transfer_with_a_resolved_mapping(kb):
    source = simulate(episodes=200, seed=1, game=CALIBRATED, kb=kb).q_tables
    chi = kb.resolve("hunter1", "hunter2", "2v1", "2v1")
    hunters = [
        HunterSetup(kb.agent("hunter2"), (TransferSource(source[0], chi),)),
        HunterSetup(kb.agent("hunter3")),
    ]
    result = learn(kb.task("2v1"), hunters, kb.agent("prey"), CALIBRATED, LearningConfig(), 100, 0)
    # the resolved χ must act exactly like the brief's h1 -> h2 table written by hand (sim_specs.H1_TO_H2)
    by_hand = [
        HunterSetup(agent("hunter2"), (TransferSource(source[0], mapping("hunter1", "hunter2", H1_TO_H2)),)),
        HunterSetup(agent("hunter3")),
    ]
    expected = learn(task(2), by_hand, agent("prey"), CALIBRATED, LearningConfig(), 100, 0)
    np.testing.assert_array_equal(result.steps, expected.steps)
    np.testing.assert_array_equal(result.q_tables[0], expected.q_tables[0])


@pytest.mark.parametrize(
    ("kwargs", "name"), [({"hunters": ("hunter1", "hunter9")}, "hunter9"), ({"task": "5v1"}, "5v1")]
)
def test_unknown_names(kb, kwargs, name):
    with pytest.raises(UnknownNameError, match=name):
        simulate(episodes=1, kb=kb, **kwargs)


def test_wrong_number_of_hunters_for_the_task(kb):
    with pytest.raises(ConfigError, match="has 3 hunters, got 2"):
        simulate(task="3v1", hunters=("hunter1", "hunter2"), episodes=1, kb=kb)


def test_continuing_from_learned_tables():
    first = learn(task(2), pair(), agent("prey"), CALIBRATED, LearningConfig(), 2000, 0)
    again = [
        HunterSetup(agent(name), initial_q=table)
        for name, table in zip(("hunter1", "hunter2"), first.q_tables, strict=True)
    ]
    continued = learn(task(2), again, agent("prey"), CALIBRATED, LearningConfig(), 200, 1)
    fresh = learn(task(2), pair(), agent("prey"), CALIBRATED, LearningConfig(), 200, 1)
    assert continued.steps.mean() < 0.75 * fresh.steps.mean()
    wrong = [HunterSetup(agent("hunter1"), initial_q=first.q_tables[1][:, :4]), HunterSetup(agent("hunter2"))]
    with pytest.raises(KnowledgeError, match=r"initial Q-table has shape \(122500, 4\)"):
        learn(task(2), wrong, agent("prey"), CALIBRATED, LearningConfig(), 1, 0)


def test_tables_too_large_for_the_machine():
    game = GameConfig(grid_size=40)  # 3v1: 1600 * 1601**3 states * 5 actions * 4 bytes = 131 TB
    hunters = pair(names=("hunter1", "hunter2", "hunter3"))
    with pytest.raises(ConfigError, match="Q-tables of task 3v1 on a 40x40 grid need"):
        learn(task(3), hunters, agent("prey"), game, LearningConfig(), 1, 0)


@pytest.mark.parametrize("tau", [float("nan"), "0.3", None])
def test_tau_must_be_a_number_in_the_open_unit_interval(tau):
    # None means "LearningConfig.tau" and is valid; a NaN or a string is refused before any learning
    hunters = pair([TransferSource(zeros(), identity_mapping("hunter1"), tau)])
    if tau is None:
        assert learn(task(2), hunters, agent("prey"), CALIBRATED, LearningConfig(), 1, 0).steps.shape == (1,)
        return
    with pytest.raises(ConfigError, match="must lie in"):
        learn(task(2), hunters, agent("prey"), CALIBRATED, LearningConfig(), 1, 0)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_source_and_initial_tables_with_nan_or_infinity_are_refused(bad):
    # NaN in eq. 3 would make every weight NaN and freeze the hunter on action 0: refuse the table instead
    spoiled = zeros()
    spoiled[17, 3] = bad
    with pytest.raises(KnowledgeError, match=r"source Q-table of hunter1 holds 1 value\(s\)"):
        learn(task(2), pair([TransferSource(spoiled, identity_mapping("hunter1"))]), agent("prey"),
              CALIBRATED, LearningConfig(), 1, 0)  # fmt: skip
    continued = [HunterSetup(agent("hunter1"), initial_q=spoiled), HunterSetup(agent("hunter2"))]
    with pytest.raises(KnowledgeError, match=r"initial Q-table holds 1 value\(s\)"):
        learn(task(2), continued, agent("prey"), CALIBRATED, LearningConfig(), 1, 0)


@pytest.mark.parametrize(
    ("learning", "message"),
    [
        ({"q0": float("nan")}, "q0 = nan must be a finite number"),
        ({"q0": 1e39}, r"q0 = 1e\+39 must be a finite number"),  # beyond float32: the table would be inf
        ({"reward": float("inf")}, "reward = inf must be a finite number"),
        ({"temperature": float("inf")}, "temperature = inf"),
    ],
)
def test_learning_parameters_must_be_finite(learning, message):
    with pytest.raises(ConfigError, match=message):
        learn(task(2), pair(), agent("prey"), CALIBRATED, LearningConfig(**learning), 1, 0)


@pytest.mark.parametrize("episodes", [2.5, "10", True, -1])
def test_episodes_must_be_a_whole_number(episodes):
    with pytest.raises(ConfigError, match="episodes must be a whole number >= 0"):
        learn(task(2), pair(), agent("prey"), CALIBRATED, LearningConfig(), episodes, 0)
    assert learn(task(2), pair(), agent("prey"), CALIBRATED, LearningConfig(), np.int64(2), 0).steps.size == 2


def test_simulate_with_one_string_for_the_hunters(kb):
    # a plain string would be read letter by letter ("unknown agent type 'h'")
    with pytest.raises(ConfigError, match="hunters must be a list of names, not the string 'hunter1'"):
        simulate(hunters="hunter1", episodes=1, kb=kb)


def test_a_step_cap_of_one():
    # From the corners and the centre no capture is possible in one round: every episode is capped after one
    # step, each hunter acts once, and since a capped episode's last pairs are dropped nothing is learned.
    result = learn(task(2), pair(), agent("prey"), GameConfig(step_cap=1), LearningConfig(), 25, 0)
    np.testing.assert_array_equal(result.steps, np.ones(25))
    assert result.capped == 25 and result.agent_steps == 50
    assert not any(table.any() for table in result.q_tables)


@pytest.mark.usefixtures("shared_kb_loader")  # simulate() loads the shipped ontologies: the session's
def test_simulate_refuses_a_misspelled_agent_in_sight_and_an_unknown_task_in_start_positions():
    """A sight override for "huntr3" would be ignored silently: an error names the key and the near match."""
    from kcf.config.rules import GameConfig
    from kcf.errors import ConfigError

    expected = r"game\.sight\.huntr3: unknown agent type; did you mean 'hunter3'\?"
    with pytest.raises(ConfigError, match=expected):
        simulate(episodes=1, game=GameConfig(sight={"huntr3": {"radius": 2}}))
    with pytest.raises(ConfigError, match=r"game\.start_positions\.2vs1: unknown task"):
        simulate(episodes=1, game=GameConfig(start_positions={"2vs1": [(0, 0), (6, 0), (3, 3)]}))
