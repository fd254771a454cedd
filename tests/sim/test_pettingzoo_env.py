"""The PettingZoo ParallelEnv of the pursuit game."""

from __future__ import annotations

import numpy as np
import pytest

from tests.sim.sim_specs import agent, task

pytest.importorskip("pettingzoo")

from pettingzoo.test import parallel_api_test  # noqa: E402

from kcf.config.rules import GameConfig  # noqa: E402
from kcf.errors import KcfError  # noqa: E402
from kcf.sim.pettingzoo_env import PursuitParallelEnv  # noqa: E402


def make(hunters=("hunter1", "hunter2"), **game):
    types = [agent(h) for h in hunters]
    return PursuitParallelEnv(task(len(types)), types, agent("prey"), GameConfig(**game), render_mode="ansi")


def test_passes_the_pettingzoo_parallel_api_test():
    parallel_api_test(make(step_cap=50), num_cycles=300)
    parallel_api_test(make(("hunter1", "hunter2", "hunter3"), grid_size=4, step_cap=30), num_cycles=100)


def test_spaces_follow_the_task_and_agent_types():
    env = make(("hunter1", "hunter3"))
    assert env.possible_agents == ["hunter1_0", "hunter3_1"]
    assert env.action_space("hunter1_0").n == 5 and env.action_space("hunter3_1").n == 6
    np.testing.assert_array_equal(env.observation_space("hunter3_1").nvec, [49, 50, 50])


def test_reset_observes_the_start_cells():
    env = make()
    observations, infos = env.reset(seed=1)
    # hunter 1 at (0,0) (manhattan 3): hunter 2 at (6,0) not seen, prey at (3,3) not seen (distance 6)
    np.testing.assert_array_equal(observations["hunter1_0"], [0, 49, 49])
    assert infos["hunter1_0"]["state"] == 0 * 2500 + 49 * 50 + 49
    assert env.render() == "\n".join(
        [". . . . . . ."] * 3 + [". . . P . . ."] + [". . . . . . ."] * 2 + ["1 . . . . . 2"]
    )


def test_same_seed_same_episode():
    def rollout(seed):
        env = make(step_cap=40)
        env.reset(seed=seed)
        trace = []
        while env.agents:
            actions = {name: 4 for name in env.agents}  # hunters stop; only the prey moves
            observations, *_ = env.step(actions)
            trace.append(tuple(env.game.positions[-1]))
        return trace

    assert rollout(3) == rollout(3)
    assert rollout(3) != rollout(4)


def test_capture_rewards_and_terminates_every_hunter():
    # 8-neighbourhood: wherever the random prey goes (front, back) or fails to go, both hunters stay adjacent
    env = make(start_positions={"2v1": [(2, 3), (4, 3), (3, 3)]}, prey_policy="random")
    env.reset(seed=0)
    _, rewards, terminations, truncations, _ = env.step({name: 4 for name in env.agents})
    assert rewards == {"hunter1_0": 1.0, "hunter2_1": 1.0}
    assert all(terminations.values()) and not any(truncations.values())
    assert env.agents == []


def test_truncation_at_the_step_cap():
    env = make(step_cap=2)
    env.reset(seed=0)
    env.step({name: 4 for name in env.agents})
    _, _, terminations, truncations, _ = env.step({name: 4 for name in env.agents})
    assert all(truncations.values()) and not any(terminations.values())


def test_missing_actions_and_bad_render_mode():
    env = make()
    env.reset(seed=0)
    with pytest.raises(KcfError, match="no action for hunter2_1"):
        env.step({"hunter1_0": 0})
    with pytest.raises(KcfError, match="render_mode"):
        PursuitParallelEnv(task(2), [agent("hunter1"), agent("hunter2")], agent("prey"), render_mode="human")


@pytest.mark.parametrize("bad", [5, -1, 2.5, "front", None])
def test_an_action_outside_the_space_is_refused(bad):
    # hunter1 has five actions (0..4); -1 would otherwise pick "stop" through Python's negative indexing
    env = make()
    env.reset(seed=0)
    with pytest.raises(KcfError, match=r"for hunter1_0 is not one of 0\.\.4"):
        env.step({"hunter1_0": bad, "hunter2_1": 4})
    assert env.game.positions == [(0, 0), (6, 0), (3, 3)]  # nothing moved


def test_numpy_integer_actions_are_accepted_and_unknown_agents_refused():
    env = make()
    env.reset(seed=0)
    env.step({"hunter1_0": np.int64(0), "hunter2_1": np.int32(4)})  # front: (0, 0) -> (0, 1)
    assert env.game.positions[0] == (0, 1)
    with pytest.raises(KcfError, match="actions for unknown agents prey"):
        env.step({"hunter1_0": 4, "hunter2_1": 4, "prey": 0})
