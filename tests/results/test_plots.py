"""Fig. 9-style figures: robust axis limits, arithmetic means with the seeds' spread, the early zoom."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.patches import Polygon, Rectangle

from kcf.results import plots
from kcf.results.plots import (
    CurvePanel,
    draw_panel,
    draw_zoom,
    plain_label,
    robust_limits,
    save_overview,
    save_panel,
)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def curves_with_a_huge_first_episode() -> dict[str, np.ndarray]:
    # 3 seeds, 200 episodes around 50-80 steps; episode 1 of seed 1 took 50 000 steps (a first, lost episode)
    generator = np.random.default_rng(2)
    without = generator.integers(60, 80, size=(3, 200))
    without[0, 0] = 50_000
    with_transfer = generator.integers(40, 60, size=(3, 200))
    return {"without_transfer": without, "with_transfer": with_transfer}


def shaded_spans(axes) -> list[tuple[float, float]]:
    """The x-extent of each axvspan (a Rectangle in matplotlib >= 3.9, a Polygon before)."""
    spans = []
    for patch in axes.patches:
        if isinstance(patch, Rectangle):
            spans.append((patch.get_x(), patch.get_x() + patch.get_width()))
        elif isinstance(patch, Polygon):
            xs = patch.get_xy()[:, 0]
            spans.append((xs.min(), xs.max()))
    return spans


def test_the_axis_fits_the_curves_not_the_first_partial_averages() -> None:
    curves = curves_with_a_huge_first_episode()
    figure, axes = plt.subplots()
    draw_panel(axes, CurvePanel("huge first episode", curves, smooth=20))
    low, high = axes.get_ylim()
    plt.close(figure)
    # Episode 1's moving average is 50 000 steps (that episode alone), episode 20's about 2 600 (50 000 / 20
    # in one seed of three): from the first full window on the mean stays below about 2 600 steps.
    assert high < 3_000 and low > 30
    assert low < 40  # the with-transfer arm (40-60 steps) is inside


def test_robust_limits_ignore_everything_before_the_start() -> None:
    low, high = robust_limits([np.array([1e6, 100.0, 10.0])], start=1)
    assert 7 < low < 10 and 100 < high < 130  # 8 % of the one decade shown either side


def test_the_main_panel_shades_the_first_and_last_metric_windows() -> None:
    curves = curves_with_a_huge_first_episode()
    figure, axes = plt.subplots()
    draw_panel(axes, CurvePanel("windows", curves, smooth=20))
    spans = shaded_spans(axes)
    plt.close(figure)
    assert (0.5, 20.5) in [(pytest.approx(a), pytest.approx(b)) for a, b in spans]
    assert any(a == pytest.approx(180.5) and b == pytest.approx(200.5) for a, b in spans)


def test_the_zoom_shows_the_first_windows_and_each_arms_level_over_the_first() -> None:
    curves = curves_with_a_huge_first_episode()
    figure, axes = plt.subplots()
    draw_zoom(axes, CurvePanel("zoom", curves, smooth=20))
    assert axes.get_xlim() == pytest.approx((0.5, 60.5))  # three windows
    assert any(a == pytest.approx(0.5) and b == pytest.approx(20.5) for a, b in shaded_spans(axes))
    levels = sorted(
        float(segment[0][1])
        for c in axes.collections
        if hasattr(c, "get_segments")
        for segment in c.get_segments()
        if len(segment) == 2 and segment[0][1] == segment[1][1]
    )
    plt.close(figure)
    expected = sorted(float(arm[:, :20].mean()) for arm in curves.values())  # what JS is the difference of
    assert levels == pytest.approx(expected)


@pytest.mark.slow  # draws and saves a figure
def test_a_panel_is_written_whole_as_a_png_and_is_its_overview(tmp_path: Path, monkeypatch) -> None:
    path = tmp_path / "figures" / "self_transfer.png"
    path.parent.mkdir()
    panel = CurvePanel("Self-transfer", curves_with_a_huge_first_episode(), smooth=20)
    save_panel(path, panel)
    assert path.read_bytes().startswith(PNG_SIGNATURE)
    assert sorted(p.name for p in path.parent.iterdir()) == ["self_transfer.png"]  # no temporary file left
    # the overview of one condition is that condition's figure: copied when drawn, else drawn as it
    monkeypatch.setattr(plots, "save_figure", lambda path, figure: pytest.fail("drawn again"))
    copied = save_overview(path.parent / "overview.png", [panel], drawn=path)
    assert copied.read_bytes() == path.read_bytes()
    assert sorted(p.name for p in path.parent.iterdir()) == ["overview.png", "self_transfer.png"]
    monkeypatch.setattr(plots, "save_panel", lambda path, drawn: (path, drawn))
    assert save_overview(path, [panel]) == (path, panel)


def drawn_text(panels: list[CurvePanel]) -> list[tuple[tuple[float, float], str, list[tuple[float, str]]]]:
    """Per axes of the overview of ``panels``, once drawn: the title's pixel position and text, and each y
    tick (major and minor, inside the view) with its label."""
    figure = plots._figure(panels, 10.0, 2.9, 100)
    figure.canvas.draw()
    drawn = []
    for axes in figure.axes:
        low, high = axes.get_ylim()
        ticks = [
            (float(tick.get_loc()), tick.label1.get_text())
            for tick in axes.yaxis.get_major_ticks() + axes.yaxis.get_minor_ticks()
            if low <= tick.get_loc() <= high
        ]
        extent = axes.title.get_window_extent()
        drawn.append(((round(extent.x0, 3), round(extent.y0, 3)), axes.title.get_text(), sorted(ticks)))
    plt.close(figure)
    return drawn


@pytest.mark.slow  # draws a two-row overview twice
def test_plain_tick_labels_and_fixed_titles_are_what_matplotlib_draws_by_itself(monkeypatch) -> None:
    # kcf's figure against the same figure with matplotlib's own log formatter (mathtext) and automatic title
    # placement: the same ticks labelled, the same numbers, the titles at the same pixels. Row (a) spans less
    # than a decade (minor ticks labelled too), row (b) four decades (only the decades labelled).
    generator = np.random.default_rng(3)
    arms = ("without_transfer", "with_transfer")
    narrow = {arm: generator.integers(40, 80, size=(2, 120)) for arm in arms}
    decaying = np.geomspace(30_000, 3, 120).astype(np.int64)
    wide = {arm: np.stack([decaying, decaying + generator.integers(0, 3, 120)]) for arm in arms}
    panels = [CurvePanel("title with $ and (a)", narrow, smooth=20), CurvePanel("wide", wide, smooth=10)]
    fast = drawn_text(panels)
    set_title = plt.Axes.set_title
    monkeypatch.setattr(plots, "_log_axis", lambda axes: axes.set_yscale("log"))
    monkeypatch.setattr(plt.Axes, "set_title", lambda self, text, y=None, **kw: set_title(self, text, **kw))
    reference = drawn_text(panels)
    labels = [[label for _, label in ticks if label] for _, _, ticks in reference]
    assert all(labels) and all(label.startswith("$") for row in labels for label in row)  # mathtext
    assert any("times" in label for label in labels[0])  # minor ticks labelled within one decade
    assert len(labels[2]) >= 4 and not any("times" in label for label in labels[2])  # only the decades
    assert fast == [
        (position, title, [(loc, plain_label(label)) for loc, label in ticks])
        for position, title, ticks in reference
    ]
    assert not any("$" in label for _, _, ticks in fast for _, label in ticks)
