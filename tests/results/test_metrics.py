"""The transfer metrics on curves built by hand (expectations worked out on paper, from eq. 15-18)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kcf.errors import ConfigError
from kcf.results.metrics import (
    MetricOptions,
    asymptotic_performance,
    condition_metrics,
    convergence_difference,
    convergence_ratio,
    jumpstart,
    jumpstart_ratio,
    mean_interval,
    moving_average,
    pooled_ratios,
    student_t_quantile,
    time_to_threshold,
    total_steps_ratio,
)

# Five episodes; the first two and the last two are the windows (w = 2).
WITH = [10, 30, 20, 8, 12]  # first two: sum 40, mean 20; last two: sum 20, mean 10
WITHOUT = [50, 70, 40, 16, 24]  # first two: sum 120, mean 60; last two: sum 40, mean 20


def test_jumpstart_is_mean_without_minus_mean_with_over_the_first_window() -> None:
    assert jumpstart(WITH, WITHOUT, window=2) == pytest.approx(60 - 20)


def test_jumpstart_ratio_is_sum_with_over_sum_without_in_the_first_window() -> None:
    assert jumpstart_ratio(WITH, WITHOUT, window=2) == pytest.approx(40 / 120)


def test_convergence_difference_and_ratio_use_the_last_window() -> None:
    assert convergence_difference(WITH, WITHOUT, window=2) == pytest.approx(20 - 10)
    assert convergence_ratio(WITH, WITHOUT, window=2) == pytest.approx(20 / 40)


def test_worse_with_transfer_gives_negative_differences_and_ratios_above_one() -> None:
    assert jumpstart(WITHOUT, WITH, window=2) == pytest.approx(-40)
    assert jumpstart_ratio(WITHOUT, WITH, window=2) == pytest.approx(3.0)


def test_constant_curves_at_the_paper_levels_give_table_ii_self_transfer() -> None:
    # Self-transfer (Table II): JS 297.16, RJS 0.20 -> without 371.45, with 74.29 steps in the first 100.
    with_curve = np.full(10_000, 74.29)
    without_curve = np.full(10_000, 371.45)
    assert jumpstart(with_curve, without_curve) == pytest.approx(297.16)
    assert jumpstart_ratio(with_curve, without_curve) == pytest.approx(0.20)


def test_default_window_is_the_papers_100_episodes() -> None:
    with_curve = np.concatenate([np.full(100, 10.0), np.full(100, 1000.0)])
    without_curve = np.full(200, 20.0)
    assert jumpstart(with_curve, without_curve) == pytest.approx(10.0)  # only the first 100 count
    assert convergence_difference(with_curve, without_curve) == pytest.approx(-980.0)  # only the last 100


@pytest.mark.parametrize(
    "call",
    [
        lambda: jumpstart(WITH, WITHOUT, window=6),
        lambda: jumpstart_ratio(WITH, WITHOUT, window=6),
        lambda: convergence_difference(WITH, WITHOUT, window=6),
        lambda: convergence_ratio(WITH, WITHOUT, window=100),
        lambda: asymptotic_performance(WITH, window=6),
        lambda: time_to_threshold(WITH, 5.0, window=6),
    ],
)
def test_a_window_longer_than_the_curve_is_a_clear_error(call) -> None:
    with pytest.raises(ConfigError, match="longer than the curve"):
        call()


def test_a_window_below_one_is_an_error() -> None:
    with pytest.raises(ConfigError, match="at least 1"):
        jumpstart(WITH, WITHOUT, window=0)


def test_asymptotic_performance_is_the_mean_of_the_last_window() -> None:
    assert asymptotic_performance(WITH, window=2) == pytest.approx(10.0)
    assert asymptotic_performance(WITHOUT, window=3) == pytest.approx((40 + 16 + 24) / 3)


def test_total_steps_ratio_is_the_area_ratio() -> None:
    assert total_steps_ratio(WITH, WITHOUT) == pytest.approx(80 / 200)
    with pytest.raises(ConfigError, match="different lengths"):
        total_steps_ratio(WITH, WITHOUT[:4])


def test_moving_average_is_trailing_and_starts_with_partial_windows() -> None:
    assert moving_average([4, 8, 0, 4], 2).tolist() == [4.0, 6.0, 4.0, 2.0]
    assert moving_average([3, 6, 9], 10).tolist() == [3.0, 4.5, 6.0]


def test_time_to_threshold_is_the_first_full_window_at_or_below_the_level() -> None:
    curve = [100, 100, 30, 10, 10, 10]
    # windows of 2 ending at episodes 2..6: 100, 65, 20, 10, 10 -> <= 20 first at episode 4
    assert time_to_threshold(curve, threshold=20.0, window=2) == 4.0
    assert time_to_threshold(curve, threshold=100.0, window=2) == 2.0
    assert math.isnan(time_to_threshold(curve, threshold=5.0, window=2))


T_TABLE = [(1, 12.706), (2, 4.303), (5, 2.571), (19, 2.093), (120, 1.980)]


@pytest.mark.parametrize(("degrees", "table"), T_TABLE)
def test_t_quantile_matches_printed_t_tables(degrees: int, table: float) -> None:
    assert student_t_quantile(0.975, degrees) == pytest.approx(table, abs=5e-4)


def test_mean_interval_is_a_student_t_interval() -> None:
    estimate = mean_interval([2.0, 4.0, 6.0])  # mean 4, sd 2, n 3, t(0.975, 2) = 4.303
    half = 4.303 * 2 / math.sqrt(3)
    assert estimate.mean == pytest.approx(4.0)
    assert estimate.ci_low == pytest.approx(4.0 - half, abs=1e-3)
    assert estimate.ci_high == pytest.approx(4.0 + half, abs=1e-3)
    assert estimate.per_seed == (2.0, 4.0, 6.0)


def test_mean_interval_with_one_seed_has_no_interval_and_nan_values_are_left_out() -> None:
    single = mean_interval([5.0])
    assert single.mean == 5.0 and math.isnan(single.ci_low) and math.isnan(single.ci_high)
    partial = mean_interval([1.0, math.nan, 3.0])
    assert partial.mean == pytest.approx(2.0) and partial.n == 2
    assert partial.to_json()["per_seed"] == [1.0, None, 3.0]


def test_condition_metrics_pair_seeds_and_average_per_seed_values() -> None:
    with_curves = [[10, 10, 10, 10], [30, 30, 30, 30]]
    without_curves = [[20, 20, 20, 20], [60, 60, 60, 60]]
    metrics = condition_metrics(with_curves, without_curves, MetricOptions(window=2))
    assert metrics["JS"].per_seed == (10.0, 30.0)
    assert metrics["JS"].mean == pytest.approx(20.0)
    assert metrics["RJS"].per_seed == (0.5, 0.5)
    assert metrics["RDCS"].mean == pytest.approx(0.5)
    assert metrics["early_without"].mean == pytest.approx(40.0)
    assert metrics["asymptotic_with"].per_seed == (10.0, 30.0)


def test_time_to_threshold_level_defaults_to_a_factor_of_the_without_transfer_asymptote() -> None:
    with_curves = [[90, 90, 50, 50], [90, 90, 70, 70]]
    without_curves = [[90, 90, 40, 40], [90, 90, 40, 40]]
    # default level: 1.5 x 40 = 60 -> "with" seed 1 reaches it at episode 4 (window 50, 50); seed 2 never
    metrics = condition_metrics(with_curves, without_curves, MetricOptions(window=2))
    assert metrics["time_to_threshold_with"].per_seed[0] == 4.0
    assert math.isnan(metrics["time_to_threshold_with"].per_seed[1])
    assert metrics["time_to_threshold_with"].n == 1
    # an explicit level replaces it: 45 steps -> only "without" gets there (episode 4, both seeds)
    explicit = condition_metrics(with_curves, without_curves, MetricOptions(window=2, threshold_steps=45))
    assert explicit["time_to_threshold_without"].per_seed == (4.0, 4.0)
    assert explicit["time_to_threshold_with"].n == 0


def test_condition_metrics_need_paired_seeds() -> None:
    with pytest.raises(ConfigError, match="same non-zero number of seeds"):
        condition_metrics([[1, 2]], [[1, 2], [3, 4]], MetricOptions(window=1))


def test_pooled_ratios_sum_over_seeds_before_dividing() -> None:
    pooled = pooled_ratios([[1, 1], [9, 9]], [[2, 2], [2, 2]], window=1)
    assert pooled["RJS"] == pytest.approx((1 + 9) / (2 + 2))  # the mean of per-seed ratios would be 2.5
