"""The interval methods, checked against scipy.stats (t quantiles, t intervals) and recomputed independently.

scipy is a test-only dependency (the dev extra); kcf computes its t quantiles itself.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from kcf.results.intervals import (
    geometric_interval,
    mean_interval,
    method_name,
    pooled_interval,
    student_t_quantile,
)
from kcf.results.metrics import MetricOptions, condition_metrics

stats = pytest.importorskip("scipy.stats")

SAMPLES = {
    "three": [2.0, 4.0, 6.0],
    "skewed ratios": [0.4, 0.55, 0.7, 1.9, 3.1, 0.8, 0.95],
    "twenty seeds": np.random.default_rng(11).lognormal(0.0, 0.6, size=20).tolist(),
}


@pytest.mark.parametrize("degrees", [1, 2, 3, 4, 7, 19, 30, 99, 500])
@pytest.mark.parametrize("probability", [0.6, 0.9, 0.95, 0.975, 0.995, 0.025])
def test_t_quantiles_agree_with_scipy(degrees: int, probability: float) -> None:
    assert student_t_quantile(probability, degrees) == pytest.approx(
        stats.t.ppf(probability, degrees), rel=1e-9
    )


@pytest.mark.parametrize("confidence", [0.9, 0.95, 0.99])
@pytest.mark.parametrize("name", list(SAMPLES))
def test_confidence_interval_of_the_mean_is_scipys_t_interval(name: str, confidence: float) -> None:
    values = np.array(SAMPLES[name])
    low, high = stats.t.interval(confidence, values.size - 1, loc=values.mean(), scale=stats.sem(values))
    estimate = mean_interval(values.tolist(), confidence)
    assert (estimate.ci_low, estimate.ci_high) == pytest.approx((low, high), rel=1e-9)
    assert estimate.interval == f"t mean {confidence * 100:g}%"


@pytest.mark.parametrize("name", list(SAMPLES))
def test_prediction_interval_for_one_run_is_wider_by_sqrt_of_n_plus_one(name: str) -> None:
    values = np.array(SAMPLES[name])
    n = values.size
    # a new run x: (x - mean) / (s * sqrt(1 + 1/n)) follows t with n - 1 degrees of freedom
    scale = values.std(ddof=1) * math.sqrt(1 + 1 / n)
    low, high = stats.t.interval(0.95, n - 1, loc=values.mean(), scale=scale)
    estimate = mean_interval(values.tolist())
    assert (estimate.pi_low, estimate.pi_high) == pytest.approx((low, high), rel=1e-9)
    assert estimate.prediction == "t prediction 95%"
    width_ratio = (estimate.pi_high - estimate.pi_low) / (estimate.ci_high - estimate.ci_low)
    assert width_ratio == pytest.approx(math.sqrt(n + 1))


@pytest.mark.parametrize("name", list(SAMPLES))
def test_geometric_interval_is_scipys_gmean_with_a_t_interval_on_the_logs(name: str) -> None:
    ratios = np.array(SAMPLES[name])
    logs = np.log(ratios)
    low, high = stats.t.interval(0.95, logs.size - 1, loc=logs.mean(), scale=stats.sem(logs))
    estimate = geometric_interval(ratios.tolist())
    assert estimate.mean == pytest.approx(stats.gmean(ratios), rel=1e-12)
    assert (estimate.ci_low, estimate.ci_high) == pytest.approx((math.exp(low), math.exp(high)), rel=1e-9)
    assert estimate.interval == "log-t geometric 95%" and estimate.prediction == "log-t prediction 95%"
    assert estimate.per_seed == tuple(ratios.tolist())


def test_geometric_mean_is_below_the_plain_mean_of_skewed_ratios_and_scale_symmetric() -> None:
    skewed = SAMPLES["skewed ratios"]
    assert geometric_interval(skewed).mean < mean_interval(skewed).mean
    assert geometric_interval([0.5, 2.0, 4.0, 0.25]).mean == pytest.approx(1.0)  # 2 and 1/2 cancel
    assert geometric_interval([3.0]).mean == pytest.approx(3.0) and math.isnan(
        geometric_interval([3.0]).ci_low
    )


@pytest.mark.parametrize("bad", [0.0, -0.2, math.inf])
def test_geometric_mean_needs_every_ratio_positive_and_says_so(bad: float) -> None:
    estimate = geometric_interval([0.5, bad, 0.8])
    assert math.isnan(estimate.mean) and math.isnan(estimate.ci_low)
    assert "<= 0" in estimate.note and estimate.to_json()["mean"] is None
    assert estimate.to_json()["note"] == estimate.note


def test_pooled_ratio_interval_is_the_delta_method_computed_independently() -> None:
    with_sums = np.array([40.0, 55.0, 30.0, 90.0, 62.0])
    without_sums = np.array([100.0, 80.0, 90.0, 120.0, 70.0])
    ratio = with_sums.sum() / without_sums.sum()
    # first-order Taylor expansion of mean(y)/mean(x): Var ~ (var y - 2R cov + R^2 var x) / (n mean(x)^2)
    covariance = np.cov(with_sums, without_sums, ddof=1)
    variance = covariance[0, 0] - 2 * ratio * covariance[0, 1] + ratio**2 * covariance[1, 1]
    standard_error = math.sqrt(variance / (with_sums.size * without_sums.mean() ** 2))
    half = stats.t.ppf(0.975, with_sums.size - 1) * standard_error
    estimate = pooled_interval(with_sums.tolist(), without_sums.tolist())
    assert estimate.mean == pytest.approx(ratio)
    assert (estimate.ci_low, estimate.ci_high) == pytest.approx((ratio - half, ratio + half), rel=1e-9)
    assert estimate.interval == "delta-method pooled 95%" and estimate.prediction == ""
    assert estimate.to_json()["prediction"] is None


def test_pooled_ratio_without_steps_is_undefined_not_a_crash() -> None:
    estimate = pooled_interval([1.0, 2.0], [0.0, 0.0])
    assert math.isnan(estimate.mean) and "no steps" in estimate.note


def test_condition_metrics_report_each_ratio_three_ways_with_their_methods() -> None:
    # seed 1: RJS 1/2; seed 2: RJS 9/2 -> plain mean 2.5, geometric sqrt(0.5 * 4.5) = 1.5, pooled 10/4 = 2.5
    with_curves = [[1, 1, 1], [9, 9, 9]]
    without_curves = [[2, 2, 2], [2, 2, 2]]
    metrics = condition_metrics(with_curves, without_curves, MetricOptions(window=1))
    assert metrics["RJS"].mean == pytest.approx(2.5)
    assert metrics["RJS_geometric"].mean == pytest.approx(1.5)
    assert metrics["RJS_pooled"].mean == pytest.approx(2.5)
    assert metrics["RDCS_geometric"].mean == pytest.approx(1.5)
    methods = {name: estimate.to_json()["interval"] for name, estimate in metrics.items()}
    assert methods["JS"] == "t mean 95%" and methods["RJS_geometric"] == "log-t geometric 95%"
    assert methods["RDCS_pooled"] == "delta-method pooled 95%"
    assert all(methods.values())  # every figure in metrics.json names its interval


def test_older_keys_stay_in_the_json() -> None:
    data = mean_interval([1.0, 2.0, 4.0]).to_json()
    assert {"mean", "ci_low", "ci_high", "per_seed", "n"} <= set(data)
    assert method_name("t prediction", 0.975) == "t prediction 97.5%"
