"""Intervals over seeds: what kcf reports around each metric, and how (the method is recorded beside it).

Every metric is computed per seed (:mod:`kcf.results.metrics`); over the seeds kcf reports

- the mean with a Student t confidence interval ``mean ± t(1-α/2, n-1)·s/√n`` (``"t mean 95%"``): where the
  mean of many runs lies;
- a Student t prediction interval ``mean ± t(1-α/2, n-1)·s·√(1+1/n)`` (``"t prediction 95%"``): where *one*
  further run lies. The paper reports one run per condition, so its values are compared with this interval,
  not with the interval of our mean (which shrinks as seeds are added, while one run's scatter does not);
- for a ratio (RJS, RDCS): the geometric mean ``exp(mean(log r))`` with a t interval on ``log r``
  (``"log-t geometric 95%"``; defined only when every per-seed ratio is > 0), and the pooled ratio
  ``Σ with / Σ without`` with a delta-method interval (``"delta-method pooled 95%"``).

The t quantiles are computed here (no scipy at run time) and checked against scipy.stats in the tests.

>>> e = mean_interval([1.0, 2.0, 3.0])
>>> round(e.pi_low, 4), round(e.pi_high, 4)   # 2 ± 4.3027 · 1 · √(4/3)
(-2.9683, 6.9683)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray


def _incomplete_beta(a: float, b: float, x: float) -> float:
    """Regularised incomplete beta function I_x(a, b) by its continued fraction (modified Lentz)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    if x > (a + 1.0) / (a + b + 2.0):
        return 1.0 - _incomplete_beta(b, a, 1.0 - x)
    log_front = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    fraction = d
    for m in range(1, 300):
        for numerator in (
            m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1)),
        ):
            d = 1.0 + numerator * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + numerator / c
            c = c if abs(c) > tiny else tiny
            fraction *= c * d
        if abs(c * d - 1.0) < 1e-15:
            break
    return math.exp(log_front) * fraction / a


def student_t_cdf(value: float, degrees: float) -> float:
    """Cumulative distribution function of Student's t with ``degrees`` degrees of freedom."""
    tail = 0.5 * _incomplete_beta(degrees / 2.0, 0.5, degrees / (degrees + value * value))
    return 1.0 - tail if value >= 0 else tail


def student_t_quantile(probability: float, degrees: float) -> float:
    """Inverse of :func:`student_t_cdf` (bisection to 1e-12), e.g. the 97.5 % point for a 95 % interval.

    >>> round(student_t_quantile(0.975, 19), 3)   # t tables: 2.093
    2.093
    >>> round(student_t_quantile(0.975, 1), 3)    # t tables: 12.706
    12.706
    """
    if not 0.0 < probability < 1.0:
        raise ValueError(f"probability must be in (0, 1), got {probability}")
    low, high = -1.0, 1.0
    while student_t_cdf(low, degrees) > probability:
        low *= 2.0
    while student_t_cdf(high, degrees) < probability:
        high *= 2.0
    while high - low > 1e-12 * max(1.0, abs(high)):
        middle = 0.5 * (low + high)
        if student_t_cdf(middle, degrees) < probability:
            low = middle
        else:
            high = middle
    return 0.5 * (low + high)


def method_name(kind: str, confidence: float) -> str:
    """The label metrics.json records for an interval.

    >>> method_name("t mean", 0.95), method_name("t prediction", 0.9)
    ('t mean 95%', 't prediction 90%')
    """
    return f"{kind} {confidence * 100:g}%"


NAN = math.nan


@dataclass(frozen=True)
class Estimate:
    """A statistic over seeds: the estimate, its confidence interval, a prediction interval for one more run
    and the per-seed values, with the name of each interval's method.

    Intervals are NaN with fewer than two finite values; NaN per-seed values (a threshold never reached) are
    left out and counted in ``n``. ``note`` says why an estimate is undefined (e.g. a ratio <= 0).
    """

    mean: float
    ci_low: float
    ci_high: float
    per_seed: tuple[float, ...]
    n: int
    interval: str = ""
    """How ``ci_low``/``ci_high`` were computed (:func:`method_name`)."""
    pi_low: float = NAN
    pi_high: float = NAN
    prediction: str = ""
    """How ``pi_low``/``pi_high`` were computed; empty when there is no prediction interval."""
    note: str = ""

    def to_json(self) -> dict[str, object]:
        """JSON-ready dict; NaN becomes ``null``. ``mean, ci_low, ci_high, per_seed, n`` are the keys older
        kcf versions wrote; ``interval``, ``pi_low``, ``pi_high``, ``prediction`` (and ``note``) are new."""

        def clean(value: float) -> float | None:
            return None if math.isnan(value) else value

        data: dict[str, object] = {
            "mean": clean(self.mean),
            "ci_low": clean(self.ci_low),
            "ci_high": clean(self.ci_high),
            "per_seed": [clean(v) for v in self.per_seed],
            "n": self.n,
            "interval": self.interval,
            "pi_low": clean(self.pi_low),
            "pi_high": clean(self.pi_high),
            "prediction": self.prediction or None,
        }
        return data | ({"note": self.note} if self.note else {})


def _finite(values: Sequence[float]) -> tuple[tuple[float, ...], NDArray[np.float64]]:
    per_seed = tuple(float(v) for v in values)
    return per_seed, np.array([v for v in per_seed if not math.isnan(v)], dtype=np.float64)


def _t_factor(confidence: float, n: int) -> float:
    return student_t_quantile(0.5 + confidence / 2.0, n - 1)


def mean_interval(values: Sequence[float], confidence: float = 0.95) -> Estimate:
    """Mean over seeds with a Student t confidence interval ``mean ± t·s/√n`` and a t prediction interval
    for one more run ``mean ± t·s·√(1+1/n)``.

    >>> e = mean_interval([1.0, 2.0, 3.0])
    >>> e.mean, round(e.ci_low, 4), round(e.ci_high, 4), e.interval   # s 1, t(0.975, 2) = 4.3027
    (2.0, -0.4841, 4.4841, 't mean 95%')
    """
    per_seed, finite = _finite(values)
    labels = {
        "interval": method_name("t mean", confidence),
        "prediction": method_name("t prediction", confidence),
    }
    if finite.size == 0:
        return Estimate(NAN, NAN, NAN, per_seed, 0, **labels)
    mean = float(finite.mean())
    if finite.size < 2:
        return Estimate(mean, NAN, NAN, per_seed, 1, **labels)
    spread = _t_factor(confidence, finite.size) * float(finite.std(ddof=1))
    half, predicted = spread / math.sqrt(finite.size), spread * math.sqrt(1.0 + 1.0 / finite.size)
    bounds = {"pi_low": mean - predicted, "pi_high": mean + predicted}
    return Estimate(mean, mean - half, mean + half, per_seed, int(finite.size), **bounds, **labels)


def geometric_interval(ratios: Sequence[float], confidence: float = 0.95) -> Estimate:
    """Geometric mean of per-seed ratios with a t interval on their logarithms (confidence and prediction),
    transformed back: ``exp(m ± t·s/√n)``, ``exp(m ± t·s·√(1+1/n))`` with ``m``, ``s`` the mean and sd of
    ``log r``. Scale-symmetric (ratios 2 and 0.5 average to 1) and positive.

    Needs every finite ratio to be > 0 (and finite): otherwise the estimate is NaN with a ``note``.

    >>> e = geometric_interval([0.5, 2.0])
    >>> e.mean, e.interval
    (1.0, 'log-t geometric 95%')
    >>> geometric_interval([0.5, 0.0]).note
    'undefined: a per-seed ratio is <= 0 or infinite'
    """
    per_seed, finite = _finite(ratios)
    labels = {
        "interval": method_name("log-t geometric", confidence),
        "prediction": method_name("log-t prediction", confidence),
    }
    if finite.size and not (np.isfinite(finite).all() and (finite > 0).all()):
        note = "undefined: a per-seed ratio is <= 0 or infinite"
        return Estimate(NAN, NAN, NAN, per_seed, int(finite.size), note=note, **labels)
    on_log = mean_interval(np.log(finite).tolist(), confidence)
    return replace(
        on_log,
        mean=math.exp(on_log.mean) if finite.size else NAN,
        ci_low=math.exp(on_log.ci_low),
        ci_high=math.exp(on_log.ci_high),
        pi_low=math.exp(on_log.pi_low),
        pi_high=math.exp(on_log.pi_high),
        per_seed=per_seed,
        **labels,
    )


def pooled_interval(
    numerators: Sequence[float], denominators: Sequence[float], confidence: float = 0.95
) -> Estimate:
    """The pooled ratio ``R = Σ y / Σ x`` (seed ``i``: ``y_i`` with transfer, ``x_i`` without, e.g. the steps
    of a window) with a delta-method t interval: ``R ± t(1-α/2, n-1)·s_d / (√n·x̄)``, where
    ``s_d`` is the sd of the residuals ``d_i = y_i − R·x_i`` (the classical ratio-estimator variance).

    The pooled ratio is what one reads off the arithmetic-mean curves (the ratio of the mean levels), so it
    agrees with JS and DCS, which are differences of those levels. No prediction interval: one run's ratio
    is a per-seed ratio (see :func:`mean_interval` and :func:`geometric_interval` for those).

    >>> e = pooled_interval([1.0, 9.0], [2.0, 2.0])
    >>> e.mean, e.interval
    (2.5, 'delta-method pooled 95%')
    """
    y = np.asarray(numerators, dtype=np.float64)
    x = np.asarray(denominators, dtype=np.float64)
    per_seed = tuple(float(v) for v in np.divide(y, x, out=np.full_like(y, NAN), where=x != 0))
    label = method_name("delta-method pooled", confidence)
    if y.size == 0 or x.sum() <= 0:
        note = "undefined: no steps in the without-transfer window" if y.size else ""
        return Estimate(NAN, NAN, NAN, per_seed, int(y.size), interval=label, note=note)
    ratio = float(y.sum() / x.sum())
    if y.size < 2:
        return Estimate(ratio, NAN, NAN, per_seed, 1, interval=label)
    residuals = y - ratio * x
    standard_error = float(residuals.std(ddof=1)) / (math.sqrt(y.size) * float(x.mean()))
    half = _t_factor(confidence, y.size) * standard_error
    return Estimate(ratio, ratio - half, ratio + half, per_seed, int(y.size), interval=label)
