"""Interleaved learning runs (kcf.sim.learner.learn_lanes): every lane is bit for bit the run alone."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from kcf.config.rules import GameConfig, LearningConfig
from kcf.errors import ConfigError
from kcf.sim import HunterSetup, TransferSource, learn
from kcf.sim.learner import LearningRun, learn_lanes
from tests.sim.sim_specs import COMBOS_3V1_TO_2V1, H1_TO_H2, agent, identity_mapping, mapping, task

GAME = GameConfig(grid_size=4, adjacency=8, prey_policy="random")
EACH_MOVE = GameConfig(grid_size=4, capture_check="after_each_move", step_cap=30)


def assert_same(lane, alone):
    np.testing.assert_array_equal(lane.steps, alone.steps)
    assert lane.capped == alone.capped and lane.agent_steps == alone.agent_steps
    for left, right in zip(lane.q_tables, alone.q_tables, strict=True):
        np.testing.assert_array_equal(left, right)


@pytest.fixture(scope="module")
def source_2v1():
    pair = [HunterSetup(agent("hunter1")), HunterSetup(agent("hunter2"))]
    return learn(task(2), pair, agent("prey"), GAME, LearningConfig(), 60, 2).q_tables


def runs_2v1(n_lanes, source, game=GAME):
    """Lanes of one 2v1 condition: both arms (self-transfer or none), different seeds and lengths."""
    h1, h2 = source
    with_transfer = (
        HunterSetup(agent("hunter1"), (TransferSource(h1, identity_mapping("hunter1")),)),
        HunterSetup(agent("hunter2"), (TransferSource(h1, mapping("hunter1", "hunter2", H1_TO_H2)),)),
    )
    without = (HunterSetup(agent("hunter1")), HunterSetup(agent("hunter2")))
    return [
        LearningRun(task(2), with_transfer if i % 2 else without, agent("prey"), game, LearningConfig(),
                    (7, 30, 0, 19)[i % 4] + i, 100 + i)  # fmt: skip
        for i in range(n_lanes)
    ]


def runs_3v1(n_lanes, source):
    """3v1 lanes, with transfer from the 2v1 source (two state combos) on odd lanes."""
    def setup(name, transfer):
        if not transfer:
            return HunterSetup(agent(name))
        chi_a = [[a] for a in range(5)] if name == "hunter1" else H1_TO_H2
        chi = mapping("hunter1", name, chi_a, "2v1", "3v1", COMBOS_3V1_TO_2V1)
        return HunterSetup(agent(name), (TransferSource(source[0], chi, 0.4),))

    names = ("hunter1", "hunter2", "hunter1")
    return [
        LearningRun(task(3), tuple(setup(n, i % 2 == 1) for n in names), agent("prey"), GAME,
                    LearningConfig(), (5, 12, 3)[i % 3], 7 * i)  # fmt: skip
        for i in range(n_lanes)
    ]


def alone(run):
    return learn(run.task, run.hunters, run.prey, run.game, run.learning, run.episodes, run.seed)


@pytest.mark.parametrize("n_lanes", [1, 2, 3, 8])
@pytest.mark.parametrize("make", [runs_2v1, runs_3v1], ids=["2v1", "3v1"])
def test_every_lane_is_the_run_alone(source_2v1, make, n_lanes):
    runs = make(n_lanes, source_2v1)
    results = learn_lanes(runs)
    assert len(results) == n_lanes
    for run, result in zip(runs, results, strict=True):
        assert_same(result, alone(run))


def test_lanes_capture_after_each_move_and_hit_the_cap(source_2v1):
    runs = runs_2v1(3, source_2v1, EACH_MOVE)
    results = learn_lanes(runs)
    for run, result in zip(runs, results, strict=True):
        assert_same(result, alone(run))
    assert sum(result.capped for result in results) > 0  # some episodes end at the step cap


def test_a_lane_order_does_not_change_a_lane(source_2v1):
    runs = runs_2v1(3, source_2v1)
    forward, backward = learn_lanes(runs), learn_lanes(runs[::-1])[::-1]
    for left, right in zip(forward, backward, strict=True):
        assert_same(left, right)


def test_elapsed_time_is_shared_by_agent_steps(source_2v1):
    results = learn_lanes(runs_2v1(2, source_2v1))
    first, second = results
    assert first.elapsed_s * second.agent_steps == pytest.approx(second.elapsed_s * first.agent_steps)
    assert learn_lanes([]) == []


def test_lanes_must_share_the_rules(source_2v1):
    runs = runs_2v1(2, source_2v1)
    other = dataclasses.replace(runs[1], game=EACH_MOVE)
    with pytest.raises(ConfigError, match=r"runs\[1\] has other rules"):
        learn_lanes([runs[0], other])


def test_lanes_that_do_not_fit_together_are_refused_before_allocating(monkeypatch, source_2v1):
    from kcf.sim import memory

    runs = runs_2v1(2, source_2v1)
    one_run = 4 * 2 * task(2).n_states(4) * 5  # float32 tables of one 2v1 run on 4x4
    room = memory.Memory(available=memory.MARGIN_MIN_BYTES + int(1.5 * one_run), source="a test")
    monkeypatch.setattr(memory, "available_memory", lambda: room)
    alone(runs[0])  # one run fits ...
    with pytest.raises(ConfigError, match=r"2 runs interleaved\) need"):
        learn_lanes(runs)  # ... two do not


def test_lanes_with_a_tau_schedule_equal_the_runs_alone(source_2v1):
    # lanes of different lengths (the schedule arrays padded to the longest) and arms (with and without)
    tau = {"schedule": "linear", "start": 0.9, "end": 0.1, "episodes": 20}
    schedule = LearningConfig.model_validate({"tau": tau})
    runs = [dataclasses.replace(run, learning=schedule) for run in runs_2v1(4, source_2v1)]
    for lane, run in zip(learn_lanes(runs), runs, strict=True):
        alone = learn(run.task, run.hunters, run.prey, run.game, run.learning, run.episodes, run.seed)
        assert_same(lane, alone)
