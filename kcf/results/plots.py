"""Learning-curve figures in the style of the paper's Fig. 9 (matplotlib, Agg backend: no display needed).

Each panel shows the steps per episode of both arms (without transfer, with transfer): per seed a trailing
moving average, then the geometric mean over seeds with a confidence band (Student t over seeds on the log
of the steps, per episode), on a logarithmic steps axis (the curves span orders of magnitude in 3 vs. 1).

A PNG is written like every other file kcf writes: into a temporary file beside it, then moved into place
(:func:`kcf.fileio.atomic_write`), so a failed write (a full disk) leaves the previous figure whole.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from kcf.fileio import atomic_write  # noqa: E402
from kcf.results.metrics import moving_average, student_t_quantile  # noqa: E402

ARM_STYLE = {
    "without_transfer": {"color": "#1f77b4", "label": "without transfer"},
    "with_transfer": {"color": "#d62728", "label": "with transfer"},
}


@dataclass(frozen=True)
class CurvePanel:
    """The curves of one condition: per arm an array ``(n_seeds, episodes)`` of steps."""

    title: str
    curves: dict[str, NDArray[np.int64]]
    smooth: int = 100
    confidence: float = 0.95


def smoothed_band(
    curves: NDArray[np.int64], smooth: int, confidence: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Per episode: the geometric mean over seeds of the per-seed moving averages, and its confidence band.

    The band is a Student t interval on ``log(steps)`` (a multiplicative band): it stays positive and
    symmetric on the log axis, where an arithmetic interval over a few seeds would dive below one step.
    """
    averaged = np.log(
        np.maximum(np.stack([moving_average(row, smooth) for row in np.atleast_2d(curves)]), 1.0)
    )
    centre = averaged.mean(axis=0)
    if averaged.shape[0] < 2:
        return np.exp(centre), np.exp(centre), np.exp(centre)
    half = student_t_quantile(0.5 + confidence / 2, averaged.shape[0] - 1) * averaged.std(axis=0, ddof=1)
    half /= np.sqrt(averaged.shape[0])
    return np.exp(centre), np.exp(centre - half), np.exp(centre + half)


def seed_range(curves: NDArray[np.int64], smooth: int) -> tuple[float, float]:
    """Lowest and highest per-seed moving average (the steps axis shows this range, not the band's)."""
    averaged = np.stack([moving_average(row, smooth) for row in np.atleast_2d(curves)])
    return float(np.maximum(averaged.min(), 1.0)), float(np.maximum(averaged.max(), 1.0))


def draw_panel(axes: Axes, panel: CurvePanel, *, legend: bool = True) -> None:
    """Draw one condition's two arms into ``axes``.

    The steps axis spans the per-seed moving averages (with a margin): with few seeds the t band is very
    wide (t = 12.7 for two seeds) and would otherwise squash the curves into a thin line.
    """
    ranges = []
    for arm in ("without_transfer", "with_transfer"):
        if arm not in panel.curves:
            continue
        curves = panel.curves[arm]
        smooth = max(1, min(panel.smooth, curves.shape[-1]))
        mean, low, high = smoothed_band(curves, smooth, panel.confidence)
        episodes = np.arange(1, mean.size + 1)
        style = ARM_STYLE[arm]
        axes.plot(episodes, mean, color=style["color"], linewidth=1.2, label=style["label"])
        axes.fill_between(episodes, low, high, color=style["color"], alpha=0.2, linewidth=0)
        ranges.append(seed_range(curves, smooth))
    axes.set_yscale("log")
    if ranges:
        axes.set_ylim(min(low for low, _ in ranges) / 1.5, max(high for _, high in ranges) * 1.5)
    axes.set_xlabel("episode")
    axes.set_ylabel("steps per episode")
    axes.set_title(panel.title.replace("$", r"\$"), fontsize=10)  # a title is text, never mathtext
    axes.grid(True, which="major", alpha=0.3)
    if legend:
        axes.legend(fontsize=8, loc="upper right")


def _caption(panels: Sequence[CurvePanel]) -> str:
    seeds = sorted({next(iter(p.curves.values())).shape[0] for p in panels})
    smooth = sorted({p.smooth for p in panels})
    level = int(round(panels[0].confidence * 100))
    return (
        f"moving average over {', '.join(map(str, smooth))} episodes; geometric mean over "
        f"{', '.join(map(str, seeds))} seeds with {level}% confidence band (t interval on log steps)"
    )


def save_panel(path: Path, panel: CurvePanel) -> Path:
    """One condition in its own PNG."""
    figure, axes = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    draw_panel(axes, panel)
    figure.text(0.5, 0.005, _caption([panel]), ha="center", va="bottom", fontsize=7, color="#555555")
    figure.tight_layout(rect=(0, 0.03, 1, 1))
    return save_figure(path, figure)


def save_overview(path: Path, panels: Sequence[CurvePanel]) -> Path:
    """All conditions in a grid of two columns (2 x 2 for the paper's four), labelled (a), (b), ..."""
    rows = max(1, (len(panels) + 1) // 2)
    columns = 2 if len(panels) > 1 else 1
    figure, grid = plt.subplots(rows, columns, figsize=(6.0 * columns, 4.0 * rows), dpi=110, squeeze=False)
    for number, axes in enumerate(grid.flat):
        if number >= len(panels):
            axes.set_visible(False)
            continue
        panel = panels[number]
        titled = CurvePanel(
            f"({chr(ord('a') + number)}) {panel.title}", panel.curves, panel.smooth, panel.confidence
        )
        draw_panel(axes, titled, legend=number == 0)
    figure.text(0.5, 0.005, _caption(panels), ha="center", va="bottom", fontsize=8, color="#555555")
    figure.tight_layout(rect=(0, 0.02, 1, 1))
    return save_figure(path, figure)


def save_figure(path: Path, figure: Figure) -> Path:
    """Write ``figure`` as a PNG atomically, then close it (also when the write fails: OSError)."""
    try:
        atomic_write(path, lambda stream: figure.savefig(stream, format="png"), binary=True)
    finally:
        plt.close(figure)
    return path
