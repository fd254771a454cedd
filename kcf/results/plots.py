"""Learning-curve figures in the style of the paper's Fig. 9 (matplotlib, Agg backend: no display needed).

Each condition gets two panels side by side:

- the whole run: per arm (without transfer, with transfer) the arithmetic mean over seeds of the per-seed
  trailing moving averages (``w`` episodes, the metric window), so the curves' levels over the first and last
  window are the levels Table II's JS and DCS are differences of; a band for the spread across seeds (their
  25th to 75th percentile, per episode); the first and last metric windows shaded. The steps axis (log) is
  fitted to the mean curves and bands from the first full window on, so the first episodes' partial averages
  (one episode, one seed) do not pad it;
- an early-episode zoom (the first ``3 w`` episodes, which are 1 % of a 10 000-episode run): the same mean
  over a ``w/10``-episode average, with the first window shaded and each arm's mean level over it drawn (the
  two levels whose difference is JS).

A PNG is written like every other file kcf writes: into a temporary file beside it, then moved into place
(:func:`kcf.fileio.atomic_write`), so a failed write (a full disk) leaves the previous figure whole. Margins
are fixed (no ``tight_layout``: it lays the figure out again at every save and costs more than the drawing).
The log axes' tick labels are plain text with Unicode superscripts (``10²``, ``2×10³``: the ticks and numbers
of matplotlib's own log formatter, without its mathtext, whose parsing and layout were a fifth of a panel's
cost), and each title sits at the top of its axes (matplotlib's automatic title placement measures every tick
label again only to find that the axis at the bottom cannot reach it).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import LogFormatterSciNotation  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from kcf.fileio import atomic_write  # noqa: E402
from kcf.results.metrics import moving_average  # noqa: E402

ARM_STYLE = {
    "without_transfer": {"color": "#1f77b4", "label": "without transfer"},
    "with_transfer": {"color": "#d62728", "label": "with transfer"},
}
SPREAD = (25.0, 75.0)
"""The band: these percentiles of the per-seed curves, per episode (the spread across seeds)."""
ZOOM_WINDOWS = 3
"""The zoom panel shows the first ``ZOOM_WINDOWS`` metric windows."""
WINDOW_SHADE = {"color": "#999999", "alpha": 0.12, "linewidth": 0}
_SUPERSCRIPT = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")
_MATHTEXT_LABEL = re.compile(
    r"^\$\\mathdefault\{(?:(?P<coeff>[^\\^{}]+)\\times)?(?P<base>\d+)\^\{(?P<exp>-?\d+)\}\}\$$"
)


def plain_label(label: str) -> str:
    r"""A mathtext tick label of matplotlib's log formatter as plain text, the same number; any other label
    unchanged.

    >>> plain_label(r"$\mathdefault{10^{3}}$"), plain_label(r"$\mathdefault{2\times10^{-1}}$")
    ('10³', '2×10⁻¹')
    >>> plain_label("")
    ''
    """
    match = _MATHTEXT_LABEL.match(label)
    if match is None:
        return label
    coeff = f"{match['coeff']}×" if match["coeff"] else ""
    return f"{coeff}{match['base']}{match['exp'].translate(_SUPERSCRIPT)}"


class PlainLogFormatter(LogFormatterSciNotation):
    """matplotlib's log-axis tick labels (which ticks are labelled and their values) as plain text."""

    def __call__(self, x: float, pos: int | None = None) -> str:
        return plain_label(super().__call__(x, pos))


def _log_axis(axes: Axes) -> None:
    axes.set_yscale("log")
    axes.yaxis.set_major_formatter(PlainLogFormatter())
    axes.yaxis.set_minor_formatter(PlainLogFormatter(labelOnlyBase=False))


@dataclass(frozen=True)
class CurvePanel:
    """The curves of one condition: per arm an array ``(n_seeds, episodes)`` of steps; ``smooth`` is the
    metric window (the moving average of the main panel and the shaded windows)."""

    title: str
    curves: dict[str, NDArray[np.int64]]
    smooth: int = 100
    confidence: float = 0.95


def seed_band(
    curves: NDArray[np.int64], smooth: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Per episode: the arithmetic mean over seeds of the per-seed moving averages, and the spread of those
    averages across seeds (the :data:`SPREAD` percentiles).

    >>> mean, low, high = seed_band(np.array([[10, 10], [20, 20], [30, 30], [40, 40], [50, 50]]), 1)
    >>> mean.tolist(), low.tolist(), high.tolist()
    ([30.0, 30.0], [20.0, 20.0], [40.0, 40.0])
    """
    averaged = np.stack([moving_average(row, smooth) for row in np.atleast_2d(curves)])
    low, high = np.percentile(averaged, SPREAD, axis=0)
    return averaged.mean(axis=0), low, high


def robust_limits(series: Sequence[NDArray[np.float64]], start: int) -> tuple[float, float]:
    """Log-axis limits that fit ``series`` from index ``start`` on (the first full window), with a margin of
    8 % of the decades shown; at least one step and, for a flat curve, a factor of 1.5 either way."""
    values = np.concatenate([np.asarray(s, dtype=np.float64)[start:] for s in series])
    values = values[np.isfinite(values)]
    low, high = (
        (float(np.maximum(values.min(), 1.0)), float(np.maximum(values.max(), 1.0)))
        if values.size
        else (1, 10)
    )
    span = np.log10(high) - np.log10(low)
    margin = 0.08 * span if span > 0 else np.log10(1.5)
    return 10 ** (np.log10(low) - margin), 10 ** (np.log10(high) + margin)


def _arms(panel: CurvePanel) -> list[str]:
    return [arm for arm in ("without_transfer", "with_transfer") if arm in panel.curves]


def _window(panel: CurvePanel) -> int:
    episodes = min(panel.curves[arm].shape[-1] for arm in _arms(panel)) if _arms(panel) else 1
    return max(1, min(panel.smooth, episodes))


def draw_panel(axes: Axes, panel: CurvePanel, *, legend: bool = True) -> None:
    """The whole run of one condition's two arms into ``axes`` (means, spread bands, shaded windows)."""
    window = _window(panel)
    fitted = []
    for arm in _arms(panel):
        mean, low, high = seed_band(panel.curves[arm], window)
        episodes = np.arange(1, mean.size + 1)
        style = ARM_STYLE[arm]
        axes.plot(episodes, mean, color=style["color"], linewidth=1.2, label=style["label"])
        axes.fill_between(episodes, low, high, color=style["color"], alpha=0.2, linewidth=0)
        fitted += [mean, low, high]
    _log_axis(axes)
    if fitted:
        total = fitted[0].size
        axes.axvspan(0.5, window + 0.5, **WINDOW_SHADE)
        axes.axvspan(total - window + 0.5, total + 0.5, **WINDOW_SHADE)
        axes.set_ylim(*robust_limits(fitted, window - 1))
        axes.set_xlim(1, total)
    axes.set_xlabel("episode")
    axes.set_ylabel("steps per episode")
    axes.set_title(panel.title.replace("$", r"\$"), fontsize=10, y=1.0)  # a title is text, never mathtext
    axes.grid(True, which="major", alpha=0.3)
    if legend:
        axes.legend(fontsize=8, loc="upper right")


def draw_zoom(axes: Axes, panel: CurvePanel) -> None:
    """The first :data:`ZOOM_WINDOWS` windows: a light moving average, the first window shaded, and each
    arm's mean level over that window (the levels whose difference is JS) as a dashed line."""
    window = _window(panel)
    fitted = []
    for arm in _arms(panel):
        curves = np.atleast_2d(panel.curves[arm])
        shown = min(curves.shape[-1], ZOOM_WINDOWS * window)
        mean, low, high = seed_band(curves[:, :shown], max(1, window // 10))
        episodes = np.arange(1, shown + 1)
        color = ARM_STYLE[arm]["color"]
        axes.plot(episodes, mean, color=color, linewidth=1.0)
        axes.fill_between(episodes, low, high, color=color, alpha=0.2, linewidth=0)
        level = float(curves[:, :window].mean())
        axes.hlines(level, 0.5, window + 0.5, colors=color, linestyles="dashed", linewidth=1.0)
        fitted += [mean, low, high, np.array([level])]
    _log_axis(axes)
    if fitted:
        axes.axvspan(0.5, window + 0.5, **WINDOW_SHADE)
        axes.set_ylim(*robust_limits(fitted, 0))
        axes.set_xlim(0.5, fitted[0].size + 0.5)
    axes.set_xlabel("episode (zoom)")
    axes.set_title(f"first {ZOOM_WINDOWS * window} episodes", fontsize=9, y=1.0)
    axes.grid(True, which="major", alpha=0.3)


def _caption(panels: Sequence[CurvePanel]) -> str:
    seeds = sorted({next(iter(p.curves.values())).shape[0] for p in panels})
    smooth = sorted({p.smooth for p in panels})
    return (
        f"mean over {', '.join(map(str, seeds))} seeds of the per-seed moving averages over "
        f"{', '.join(map(str, smooth))} episodes (the metric window); band: 25th-75th percentile of the "
        "seeds\nshaded: the first and last metric windows; right: the first windows, dashed: each arm's mean "
        "over the first window"
    )


def _draw_rows(figure: Figure, panels: Sequence[CurvePanel], grid: NDArray[np.object_]) -> None:
    for number, panel in enumerate(panels):
        label = f"({chr(ord('a') + number)}) " if len(panels) > 1 else ""
        titled = CurvePanel(f"{label}{panel.title}", panel.curves, panel.smooth, panel.confidence)
        draw_panel(grid[number, 0], titled, legend=number == 0)
        draw_zoom(grid[number, 1], titled)


def _figure(panels: Sequence[CurvePanel], width: float, row_height: float, dpi: int) -> Figure:
    """One row per condition (whole run | zoom), fixed margins (no re-layout at save time)."""
    rows = max(1, len(panels))
    height = row_height * rows + 0.5
    figure, grid = plt.subplots(
        rows, 2, figsize=(width, height), dpi=dpi, squeeze=False, gridspec_kw={"width_ratios": [3, 1]}
    )
    figure.subplots_adjust(
        left=0.08,
        right=0.98,
        bottom=0.35 / height + 0.45 / height,
        top=1 - 0.35 / height,
        wspace=0.18,
        hspace=0.9 / row_height,
    )
    _draw_rows(figure, panels, grid)
    figure.text(0.5, 0.08 / height, _caption(panels), ha="center", va="bottom", fontsize=7, color="#555555")
    return figure


def save_panel(path: Path, panel: CurvePanel) -> Path:
    """One condition in its own PNG (whole run and zoom)."""
    return save_figure(path, _figure([panel], 9.0, 3.6, 110))


def save_overview(path: Path, panels: Sequence[CurvePanel], *, drawn: Path | None = None) -> Path:
    """All conditions, one row each, labelled (a), (b), ...; the overview of one condition is that
    condition's own figure, so ``drawn`` (the PNG :func:`save_panel` wrote of that one panel) is copied
    instead of drawing it again."""
    if len(panels) == 1:
        return save_panel(path, panels[0]) if drawn is None else copy_figure(drawn, path)
    return save_figure(path, _figure(panels, 10.0, 2.9, 100))


def copy_figure(drawn: Path, path: Path) -> Path:
    """The PNG ``drawn`` written again as ``path``, atomically (a figure already drawn is not drawn twice)."""
    data = drawn.read_bytes()
    atomic_write(path, lambda stream: stream.write(data), binary=True)
    return path


def save_figure(path: Path, figure: Figure) -> Path:
    """Write ``figure`` as a PNG atomically, then close it (also when the write fails: OSError)."""
    try:
        atomic_write(path, lambda stream: figure.savefig(stream, format="png"), binary=True)
    finally:
        plt.close(figure)
    return path
