"""τ schedules (``learning.tau`` as a mapping): their values by hand and the strict checks of their keys."""

from __future__ import annotations

import numpy as np
import pytest

from kcf.config.rules import LearningConfig, validate_model
from kcf.config.schema import parse_experiment
from kcf.errors import ConfigError


def learning(tau):
    return validate_model(LearningConfig, {"tau": tau}, prefix="learning")


def test_constant_tau_stays_a_number_with_the_paper_default():
    assert LearningConfig().tau == 0.5 and learning(0.3).tau == 0.3
    assert LearningConfig().model_dump(mode="json")["tau"] == 0.5


def test_linear_schedule_by_hand():
    schedule = learning({"schedule": "linear", "start": 0.8, "end": 0.2, "episodes": 3}).tau
    # 0.8, 0.8 - 0.6/3, 0.8 - 2 * 0.6/3, then 0.2 for ever
    np.testing.assert_allclose(schedule.values(6), [0.8, 0.6, 0.4, 0.2, 0.2, 0.2], rtol=1e-12)
    assert schedule.peak == 0.8


def test_exponential_schedule_by_hand():
    schedule = learning({"schedule": "exponential", "start": 0.9, "floor": 0.05, "rate": 0.5}).tau
    np.testing.assert_allclose(schedule.values(6), [0.9, 0.45, 0.225, 0.1125, 0.05625, 0.05], rtol=1e-12)
    assert schedule.values(0).shape == (0,)


def test_schedule_round_trips_through_its_dump():
    tau = {"schedule": "exponential", "start": 0.9, "floor": 0.05, "rate": 0.999}
    dumped = learning(tau).model_dump(mode="json")
    assert dumped["tau"] == tau and LearningConfig.model_validate(dumped) == learning(tau)


@pytest.mark.parametrize(
    ("tau", "message"),
    [
        ({"schedule": "linar", "start": 0.9, "end": 0.0, "episodes": 10}, "expected one of linear"),
        ({"schedule": "linear", "start": 0.9, "end": 0.0, "episode": 10}, "did you mean 'episodes'?"),
        ({"schedule": "linear", "start": 1.2, "end": 0.0, "episodes": 10}, "start: Input should be less"),
        ({"schedule": "exponential", "start": 0.2, "floor": 0.5, "rate": 0.9}, "floor 0.5 is above"),
        ({"schedule": "exponential", "start": 0.9, "rate": 1.0}, "rate: Input should be less than 1"),
        ({"start": 0.9}, "expected one of linear"),
        (1.5, "must lie in (0, 1)"),
    ],
)
def test_bad_schedule_names_the_key(tau, message):
    with pytest.raises(ConfigError, match="^learning.tau: ") as caught:
        learning(tau)
    assert message in str(caught.value)


EXPERIMENT = """\
name: demo
source: {task: 2v1, hunters: [hunter1, hunter2]}
target: {task: 2v1, hunters: [hunter1, hunter2]}
episodes: 200
seeds: 2
transfer: [{target: 0, source: [0, 1]}]
learning:
  tau: {schedule: linear, start: 0.6, end: 0.1, episodes: 100}
"""


def test_experiment_checks_the_sum_with_the_schedule_peak():
    # two sources of one hunter at τ up to 0.6 each: Σ τ = 1.2 at episode 0, refused with the file's line
    with pytest.raises(ConfigError, match="sum to 1.2") as caught:
        parse_experiment(EXPERIMENT, file="demo.yaml")
    assert caught.value.file == "demo.yaml" and caught.value.element == "transfer.0"
    parse_experiment(EXPERIMENT.replace("start: 0.6", "start: 0.4"), file="demo.yaml")


def test_experiment_error_in_a_schedule_names_file_and_line():
    with pytest.raises(ConfigError) as caught:
        parse_experiment(EXPERIMENT.replace("end: 0.1", "ende: 0.1"), file="demo.yaml")
    assert str(caught.value).startswith("demo.yaml:8: learning.tau: ende: unknown key; did you mean 'end'?")
