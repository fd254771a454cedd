"""Sweep overrides (:mod:`kcf.experiment.sweep`): Hydra-style parsing, and every point checked by the
experiment schema with the override named."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kcf.config.schedule import LinearTau
from kcf.errors import ConfigError
from kcf.experiment.sweep import parse_override, range_values, split_values, sweep_points
from kcf.paths import EXPERIMENT_DIR
from tests.experiment.runs import planned_jobs

SELF = EXPERIMENT_DIR / "self_transfer.yaml"


def test_values_split_at_top_level_commas_only():
    assert split_values("0.1,0.5") == ["0.1", "0.5"]
    assert split_values("{schedule: linear, start: 0.9},0.5") == ["{schedule: linear, start: 0.9}", "0.5"]
    assert parse_override("seeds=[1, 2]", multi=False).values == ([1, 2],)
    assert parse_override("learning.tau=0.1,0.5", multi=True).values == (0.1, 0.5)
    assert parse_override("game.preset=calibrated", multi=True).values == ("calibrated",)


def test_ranges_exclude_their_end_as_python_does():
    assert range_values("range(1,4)") == [1, 2, 3]
    assert range_values("range(0.1, 1.0, 0.2)") == [0.1, 0.3, 0.5, 0.7, 0.9]
    assert range_values("range(5,1,-2)") == [5, 3]
    assert range_values("0.1,0.2") is None
    with pytest.raises(ConfigError, match="step that is not 0"):
        range_values("range(0,1,0)")


@pytest.mark.parametrize("text", ["learning.tau", "=0.3", "learning..tau=0.3"])
def test_an_override_needs_a_dotted_key_and_a_value(text):
    with pytest.raises(ConfigError, match="expected key=value"):
        parse_override(text, multi=False)


def test_points_are_the_product_of_the_axes_in_order():
    axes = ["learning.tau=0.1,0.9", "game.preset=closest-levels,calibrated"]
    points = sweep_points(SELF, ["episodes=300"], axes)
    assert [p.values for p in points] == [
        {"learning.tau": 0.1, "game.preset": "closest-levels"},
        {"learning.tau": 0.1, "game.preset": "calibrated"},
        {"learning.tau": 0.9, "game.preset": "closest-levels"},
        {"learning.tau": 0.9, "game.preset": "calibrated"},
    ]
    configs = [p.loaded.config for p in points]
    assert [c.learning.tau for c in configs] == [0.1, 0.1, 0.9, 0.9]
    assert {c.episodes for c in configs} == {300}
    assert {c.name for c in configs} == {"self_transfer"}  # the name (and so the seeds) of `kcf run`
    assert configs[1].game_preset == "calibrated" and configs[1].game.rules.prey_policy == "random"
    assert len({p.label for p in points}) == 4 and points[0].label == "00-tau=0.1_preset=closest-levels"


def test_a_schedule_is_a_value_and_a_list_item_is_a_position():
    schedule = "learning.tau={schedule: linear, start: 0.9, end: 0.0, episodes: 200}"
    (point,) = sweep_points(SELF, [schedule, "transfer.1.tau=0.2"], [])
    assert point.loaded.config.learning.tau == LinearTau(schedule="linear", start=0.9, end=0.0, episodes=200)
    assert point.loaded.config.transfer[1].tau == 0.2


@pytest.mark.parametrize(
    ("singles", "multis", "message"),
    [
        (["learning.tua=0.1"], [], "learning.tua (override learning.tua=0.1): unknown key; did you mean"),
        ([], ["learning.tau=0.1,1.5"], "learning.tau (override learning.tau=1.5): τ = 1.5 must lie in"),
        (["episodes=5"], [], "window"),  # the file's window of 100 is longer than 5 episodes
        (["transfer.7.tau=0.2"], [], "no item 7 in a list of 2"),
        (["seeds.count=2"], [], "its parent is a single value"),
        (["seeds=2", "seeds=3"], [], "seeds is overridden twice"),
    ],
)
def test_a_bad_override_names_the_file_and_the_override(singles, multis, message):
    with pytest.raises(ConfigError) as caught:
        sweep_points(SELF, singles, multis)
    assert message in str(caught.value)


def test_too_many_points_are_refused_before_any_is_loaded(tmp_path: Path):
    with pytest.raises(ConfigError, match="a sweep holds at most 1,000"):
        sweep_points(SELF, [], ["seeds=range(1,40)", "episodes=range(100,140)"])


def test_a_schedule_changes_the_run_identity_and_survives_the_snapshot(tmp_path: Path, kb):
    from kcf.config.schema import load_experiment
    from kcf.experiment.plan import build_plan
    from kcf.experiment.rundir import RunDirectory, run_identity

    linear = "learning.tau={schedule: linear, start: 0.9, end: 0.0, episodes: 200}"
    slower = "learning.tau={schedule: linear, start: 0.9, end: 0.0, episodes: 400}"
    plans = [build_plan(sweep_points(SELF, [o, "episodes=300"], [])[0].loaded, kb) for o in (linear, slower)]
    constant = build_plan(sweep_points(SELF, ["learning.tau=0.9", "episodes=300"], [])[0].loaded, kb)
    assert len({run_identity(plan) for plan in [*plans, constant]}) == 3
    # the sources learn without transfer: τ does not enter their key, the points share them
    assert len({json.dumps(plan.source.description(7)) for plan in [*plans, constant]}) == 1
    RunDirectory(tmp_path / "run").prepare(plans[0])  # config.yaml holds the schedule: same identity again
    again = build_plan(load_experiment(tmp_path / "run" / "config.yaml"), kb)
    assert run_identity(again) == run_identity(plans[0]) and again.config.learning.tau.episodes == 200


def test_points_sharing_a_name_never_share_a_lane_group(kb):
    from kcf.experiment.plan import build_plan
    from kcf.experiment.runner import condition_keys, lane_groups, lane_key

    points = sweep_points(SELF, ["seeds=3", "episodes=300"], ["learning.alpha=0.1,0.2"])
    plans = [build_plan(point.loaded, kb) for point in points]
    assert condition_keys(plans) == ["self_transfer [0]", "self_transfer [1]"]

    jobs = planned_jobs(plans)  # α enters the sources: 2 x 3 of them
    groups = lane_groups(jobs, {lane_key(job): 8 for job in jobs})
    for group in groups:
        assert len({job.learning for job in group}) == 1  # one learning rule per compiled group
    assert len(groups) == 4  # the sources of each α, the without-transfer runs of each point
