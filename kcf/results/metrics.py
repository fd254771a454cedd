"""Transfer metrics on learning curves (steps per episode; fewer steps is better): pure numpy functions.

The paper's four (Sec. V, eq. 15-18), computed per seed on the paired curves ``with`` (with transfer) and
``without`` (without transfer) of one seed, over a window of ``w`` episodes (the paper: w = 100):

- jumpstart ``JS  = mean(without[:w]) - mean(with[:w])``   (eq. 15; > 0 means transfer helped early)
- ``RJS = sum(with[:w]) / sum(without[:w])``              (eq. 16; < 1 means transfer helped early)
- ``DCS = mean(without[-w:]) - mean(with[-w:])``           (eq. 17; > 0 means transfer ends better)
- ``RDCS = sum(with[-w:]) / sum(without[-w:])``           (eq. 18)

Beside them, the transfer metrics of Taylor & Stone (2009, JMLR 10, Sec. 2.1), written for step counts:
asymptotic performance (mean steps over the last ``w`` episodes of each arm), the total-steps ratio
(area under the curve, ``sum(with) / sum(without)``) and time to threshold (the first episode at which the
moving average of width ``w`` is at or below a threshold number of steps).

Every statistic is reported per seed and as a mean with a two-sided Student t confidence interval over seeds
and a t prediction interval for one run (:mod:`kcf.results.intervals`); the ratios RJS and RDCS also as a
geometric mean (log-t interval) and as a pooled ratio (delta-method interval): ``RJS_geometric``,
``RJS_pooled``, ``RDCS_geometric``, ``RDCS_pooled``.

>>> with_t = [1.0, 2.0, 3.0, 4.0]
>>> without = [3.0, 6.0, 3.0, 8.0]
>>> jumpstart(with_t, without, window=2)
3.0
>>> jumpstart_ratio(with_t, without, window=2)
0.3333333333333333
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from kcf.errors import ConfigError
from kcf.results.intervals import (
    Estimate,
    geometric_interval,
    mean_interval,
    pooled_interval,
    student_t_quantile,
)

__all__ = [
    "Estimate",
    "mean_interval",
    "student_t_quantile",
]  # from kcf.results.intervals, still importable here


def _curve(curve: ArrayLike, window: int, name: str) -> NDArray[np.float64]:
    """``curve`` as a 1-D float array, checked to hold at least ``window`` episodes."""
    values = np.asarray(curve, dtype=np.float64)
    if values.ndim != 1:
        raise ConfigError(f"a learning curve must be 1-D, got shape {values.shape}", element=name)
    if window < 1:
        raise ConfigError(f"the window must be at least 1 episode, got {window}", element="window")
    if window > values.size:
        raise ConfigError(
            f"the window ({window} episodes) is longer than the curve ({values.size} episodes)",
            element="window",
            hint="lower `window` or raise `episodes` so that episodes >= window",
        )
    return values


def _first(curve: ArrayLike, window: int, name: str) -> NDArray[np.float64]:
    return _curve(curve, window, name)[:window]


def _last(curve: ArrayLike, window: int, name: str) -> NDArray[np.float64]:
    return _curve(curve, window, name)[-window:]


def jumpstart(with_transfer: ArrayLike, without_transfer: ArrayLike, window: int = 100) -> float:
    """JS (eq. 15): mean steps without transfer minus mean steps with transfer over the first ``window``."""
    without = _first(without_transfer, window, "without_transfer")
    return float(without.mean() - _first(with_transfer, window, "with_transfer").mean())


def jumpstart_ratio(with_transfer: ArrayLike, without_transfer: ArrayLike, window: int = 100) -> float:
    """RJS (eq. 16): total steps with transfer over total steps without, first ``window`` episodes."""
    without = _first(without_transfer, window, "without_transfer")
    return float(_first(with_transfer, window, "with_transfer").sum() / without.sum())


def convergence_difference(with_transfer: ArrayLike, without_transfer: ArrayLike, window: int = 100) -> float:
    """DCS (eq. 17): mean steps without minus mean steps with transfer over the last ``window`` episodes."""
    without = _last(without_transfer, window, "without_transfer")
    return float(without.mean() - _last(with_transfer, window, "with_transfer").mean())


def convergence_ratio(with_transfer: ArrayLike, without_transfer: ArrayLike, window: int = 100) -> float:
    """RDCS (eq. 18): total steps with transfer over total steps without, last ``window`` episodes."""
    without = _last(without_transfer, window, "without_transfer")
    return float(_last(with_transfer, window, "with_transfer").sum() / without.sum())


def asymptotic_performance(curve: ArrayLike, window: int = 100) -> float:
    """Taylor & Stone's asymptotic performance: mean steps per episode over the last ``window`` episodes."""
    return float(_last(curve, window, "curve").mean())


def total_steps_ratio(with_transfer: ArrayLike, without_transfer: ArrayLike) -> float:
    """Taylor & Stone's total reward (area under the curve) for step counts: ``sum(with) / sum(without)``.

    < 1 means transfer saved steps over the whole learning run.
    """
    with_values = _curve(with_transfer, 1, "with_transfer")
    without_values = _curve(without_transfer, 1, "without_transfer")
    if with_values.size != without_values.size:
        raise ConfigError(
            f"curves of different lengths ({with_values.size} and {without_values.size} episodes)",
            element="curves",
        )
    return float(with_values.sum() / without_values.sum())


def moving_average(curve: ArrayLike, window: int) -> NDArray[np.float64]:
    """Trailing moving average: element ``i`` is the mean of episodes ``max(0, i-window+1) .. i``.

    >>> moving_average([2, 4, 6, 8], 2).tolist()
    [2.0, 3.0, 5.0, 7.0]
    """
    values = _curve(curve, 1, "curve")
    if window < 1:
        raise ConfigError(f"the smoothing window must be at least 1, got {window}", element="window")
    sums = np.cumsum(values)
    shifted = np.zeros_like(sums)
    if window < values.size:
        shifted[window:] = sums[:-window]
    counts = np.minimum(np.arange(1, values.size + 1), window)
    return (sums - shifted) / counts


def time_to_threshold(curve: ArrayLike, threshold: float, window: int = 100) -> float:
    """First episode (1-based) at which the moving average over ``window`` episodes is <= ``threshold``.

    Only full windows count (an episode before ``window`` cannot qualify). NaN if the curve never gets there.

    >>> time_to_threshold([9, 9, 3, 1, 1], threshold=2.0, window=2)
    4.0
    >>> time_to_threshold([9, 9], threshold=2.0, window=2)
    nan
    """
    averages = moving_average(_curve(curve, window, "curve"), window)[window - 1 :]
    reached = np.flatnonzero(averages <= threshold)
    return float(reached[0] + window) if reached.size else math.nan


MIN_SEEDS_FOR_INTERVAL = 3
"""Fewest seeds whose t interval the report shows. With two, the 97.5 % t quantile is 12.7 and the interval
of a mean of steps spans far below zero (``4520.4 [-12963.5, 22004.2]``): it says only that two seeds are too
few, so the report writes ``n=2, no interval`` instead (metrics.json keeps the computed bounds)."""
NON_NEGATIVE = frozenset(
    {
        "early_with",
        "early_without",
        "RJS",
        "RDCS",
        "RJS_geometric",
        "RDCS_geometric",
        "RJS_pooled",
        "RDCS_pooled",
        "asymptotic_with",
        "asymptotic_without",
        "total_steps_ratio",
        "time_to_threshold_with",
        "time_to_threshold_without",
    }
)
"""The metrics that cannot be negative (steps, ratios of steps, episodes): a symmetric t interval of one is
clipped at 0 where it is shown. JS and DCS are differences and may be negative."""


@dataclass(frozen=True)
class MetricOptions:
    """How the metrics are computed (see ``metrics:`` in docs/experiments.md)."""

    window: int = 100
    confidence: float = 0.95
    threshold_steps: float | None = None
    threshold_factor: float = 1.5


def threshold_for(without_curves: Sequence[ArrayLike], options: MetricOptions) -> float:
    """The time-to-threshold level: ``threshold_steps`` if set, else ``threshold_factor`` times the
    without-transfer arm's asymptotic level pooled over seeds (one level per condition, for both arms)."""
    if options.threshold_steps is not None:
        return float(options.threshold_steps)
    levels = [asymptotic_performance(curve, options.window) for curve in without_curves]
    return options.threshold_factor * float(np.mean(levels))


def condition_metrics(
    with_curves: Sequence[ArrayLike],
    without_curves: Sequence[ArrayLike],
    options: MetricOptions | None = None,
) -> dict[str, Estimate]:
    """Every metric of one condition from its paired per-seed curves (seed ``i`` of both lists together).

    Returns the mean steps of the first ``window`` episodes of each arm (``early_with``, ``early_without``),
    the paper's ``JS``, ``RJS``, ``DCS``, ``RDCS`` and Taylor & Stone's ``asymptotic_with``,
    ``asymptotic_without``, ``total_steps_ratio``, ``time_to_threshold_with``, ``time_to_threshold_without``.
    """
    options = options or MetricOptions()
    if len(with_curves) != len(without_curves) or not with_curves:
        raise ConfigError(
            "need the same non-zero number of seeds in both arms, "
            f"got {len(with_curves)} and {len(without_curves)}",
            element="seeds",
        )
    window = options.window
    level = threshold_for(without_curves, options)
    pairs = list(zip(with_curves, without_curves, strict=True))
    columns = {
        "early_with": [float(_first(w, window, "with_transfer").mean()) for w, _ in pairs],
        "early_without": [float(_first(wo, window, "without_transfer").mean()) for _, wo in pairs],
        "JS": [jumpstart(w, wo, window) for w, wo in pairs],
        "RJS": [jumpstart_ratio(w, wo, window) for w, wo in pairs],
        "DCS": [convergence_difference(w, wo, window) for w, wo in pairs],
        "RDCS": [convergence_ratio(w, wo, window) for w, wo in pairs],
        "asymptotic_with": [asymptotic_performance(w, window) for w, _ in pairs],
        "asymptotic_without": [asymptotic_performance(wo, window) for _, wo in pairs],
        "total_steps_ratio": [total_steps_ratio(w, wo) for w, wo in pairs],
        "time_to_threshold_with": [time_to_threshold(w, level, window) for w, _ in pairs],
        "time_to_threshold_without": [time_to_threshold(wo, level, window) for _, wo in pairs],
    }
    estimates = {name: mean_interval(values, options.confidence) for name, values in columns.items()}
    return estimates | ratio_estimates(with_curves, without_curves, options)


def ratio_estimates(
    with_curves: Sequence[ArrayLike], without_curves: Sequence[ArrayLike], options: MetricOptions
) -> dict[str, Estimate]:
    """RJS and RDCS two more ways: ``<name>_geometric`` (geometric mean of the per-seed ratios, log-t
    interval) and ``<name>_pooled`` (ratio of the summed window steps, delta-method interval)."""
    window = options.window
    sums = {
        "RJS": (
            [float(_first(c, window, "with_transfer").sum()) for c in with_curves],
            [float(_first(c, window, "without_transfer").sum()) for c in without_curves],
        ),
        "RDCS": (
            [float(_last(c, window, "with_transfer").sum()) for c in with_curves],
            [float(_last(c, window, "without_transfer").sum()) for c in without_curves],
        ),
    }
    found: dict[str, Estimate] = {}
    for name, (with_sums, without_sums) in sums.items():
        ratios = [w / wo if wo else math.nan for w, wo in zip(with_sums, without_sums, strict=True)]
        found[f"{name}_geometric"] = geometric_interval(ratios, options.confidence)
        found[f"{name}_pooled"] = pooled_interval(with_sums, without_sums, options.confidence)
    return found


def pooled_ratios(
    with_curves: Sequence[ArrayLike], without_curves: Sequence[ArrayLike], window: int = 100
) -> dict[str, float]:
    """RJS and RDCS of the seed-averaged curves (``sum over seeds and window``), as one would read them off
    an averaged learning curve; beside the mean of per-seed ratios, which a single bad seed can dominate."""
    first_with = sum(float(_first(c, window, "with_transfer").sum()) for c in with_curves)
    first_without = sum(float(_first(c, window, "without_transfer").sum()) for c in without_curves)
    last_with = sum(float(_last(c, window, "with_transfer").sum()) for c in with_curves)
    last_without = sum(float(_last(c, window, "without_transfer").sum()) for c in without_curves)
    return {"RJS": first_with / first_without, "RDCS": last_with / last_without}
