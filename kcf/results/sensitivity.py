"""Sensitivity figures of a sweep: each metric against the value of one swept key, with its interval band.

One figure per swept key, one panel per metric (JS, RJS, DCS, RDCS); when other keys are swept too, one
line per combination of their values. Numbers are placed on a numeric axis, other values (preset names)
side by side in the order of the sweep. Written atomically (:func:`kcf.results.plots.save_figure`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt

from kcf.results.plots import save_figure

METRIC_NAMES = ("JS", "RJS", "DCS", "RDCS")


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _value(value: float | None) -> float:
    return math.nan if value is None else float(value)


def _tick(value: Any) -> str:
    """A short tick label: a mapping (a τ schedule) by its values, ``linear 0.9 0.0 2000``."""
    return " ".join(_tick(item) for item in value.values()) if isinstance(value, dict) else str(value)


def save_sensitivity(path: Path, key: str, rows: Sequence[dict[str, Any]], keys: Sequence[str]) -> Path:
    """Write the figure of ``key`` from the sweep table ``rows`` (each: the swept ``keys`` and, per metric,
    ``NAME``, ``NAME_low``, ``NAME_high``; a missing bound leaves the band out there)."""
    others = [other for other in keys if other != key]
    values = list(dict.fromkeys(json.dumps(row[key], default=str) for row in rows))
    numeric = all(_number(row[key]) for row in rows)
    figure, axes = plt.subplots(1, len(METRIC_NAMES), figsize=(4 * len(METRIC_NAMES), 3.4))
    groups: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        label = ", ".join(f"{other}={row[other]}" for other in others)
        groups.setdefault(label, []).append(row)
    for axis, metric in zip(axes, METRIC_NAMES, strict=True):
        for label, members in groups.items():
            members = sorted(members, key=lambda r: r[key] if numeric else values.index(json.dumps(r[key])))
            x = [r[key] if numeric else values.index(json.dumps(r[key], default=str)) for r in members]
            mean = [_value(r[metric]) for r in members]
            low = [_value(r[f"{metric}_low"]) for r in members]
            high = [_value(r[f"{metric}_high"]) for r in members]
            (line,) = axis.plot(x, mean, marker="o", label=label or None)
            axis.fill_between(x, low, high, color=line.get_color(), alpha=0.2, linewidth=0)
        if not numeric:
            ticks = [_tick(json.loads(v)) for v in values]
            axis.set_xticks(range(len(values)), ticks, rotation=20, fontsize=7)
        axis.set_title(metric)
        axis.set_xlabel(key)
        axis.axhline(1.0 if metric.startswith("R") else 0.0, color="grey", linewidth=0.8, linestyle=":")
        axis.grid(alpha=0.3)
    if others:
        axes[0].legend(fontsize="small")
    figure.suptitle(f"Sensitivity to {key} (mean over seeds, interval band)")
    longest = 0 if numeric else max(len(_tick(json.loads(v))) for v in values)
    figure.subplots_adjust(**_margins(longest, 4 * len(METRIC_NAMES), 3.4))
    return save_figure(path, figure)


def _margins(longest_tick: int, width: float, height: float) -> dict[str, float]:
    """Fixed margins (matplotlib's tight_layout draws the figure once more to measure it: half the cost):
    room at the bottom for the axis label and the tick labels, rotated 20° when they are names of up to
    ``longest_tick`` characters (7 pt: ~3.9 pt a character; the last one reaches right of its tick), and at
    the top for the title."""
    span = longest_tick * 3.9 / 72  # inches
    rotated = span * math.sin(math.radians(20)) + 0.1 if longest_tick else 0.15
    reach = span * math.cos(math.radians(20)) / 2
    return {"left": 0.05, "right": 1 - (0.12 + reach) / width, "top": 1 - 0.55 / height, "wspace": 0.3,
            "bottom": (0.45 + rotated) / height}  # fmt: skip
