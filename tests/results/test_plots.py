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
def test_a_panel_is_written_whole_as_a_png(tmp_path: Path) -> None:
    path = tmp_path / "figures" / "self_transfer.png"
    path.parent.mkdir()
    save_panel(path, CurvePanel("Self-transfer", curves_with_a_huge_first_episode(), smooth=20))
    assert path.read_bytes().startswith(PNG_SIGNATURE)
    assert sorted(p.name for p in path.parent.iterdir()) == ["self_transfer.png"]  # no temporary file left


@pytest.mark.slow  # draws and saves two figures
def test_the_overview_of_one_condition_is_its_own_figure_drawn_once(tmp_path: Path, monkeypatch) -> None:
    panel = CurvePanel("Self-transfer", curves_with_a_huge_first_episode(), smooth=20)
    drawn = save_panel(tmp_path / "self_transfer.png", panel).read_bytes()
    assert save_overview(tmp_path / "drawn.png", [panel]).read_bytes() == drawn  # drawn: the same bytes
    monkeypatch.setattr(plots, "save_figure", lambda path, figure: pytest.fail("drawn again"))
    copied = save_overview(tmp_path / "overview.png", [panel], drawn=tmp_path / "self_transfer.png")
    assert copied.read_bytes() == drawn


def drawn_text(panel: CurvePanel) -> list[tuple[tuple[float, float], str, list[tuple[float, str]]]]:
    """Per axes of ``panel``'s figure, once drawn: the title's pixel position and text, and each y tick
    (major and minor, inside the view) with its label."""
    figure = plots._figure([panel], 9.0, 3.6, 110)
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


@pytest.mark.parametrize("levels", [(40, 80), (3, 50_000)], ids=["one decade", "four decades"])
def test_plain_tick_labels_and_fixed_titles_are_what_matplotlib_draws_by_itself(levels, monkeypatch) -> None:
    # kcf's panel against the same panel with matplotlib's own log formatter (mathtext) and automatic title
    # placement: the same ticks labelled, the same numbers, the titles at the same pixels.
    generator = np.random.default_rng(3)
    curves = {
        arm: generator.integers(*levels, size=(2, 120)) for arm in ("without_transfer", "with_transfer")
    }
    panel = CurvePanel("title with $ and (a)", curves, smooth=20)
    fast = drawn_text(panel)
    set_title = plt.Axes.set_title
    monkeypatch.setattr(plots, "_log_axis", lambda axes: axes.set_yscale("log"))
    monkeypatch.setattr(plt.Axes, "set_title", lambda self, text, y=None, **kw: set_title(self, text, **kw))
    reference = drawn_text(panel)
    labels = [label for _, _, ticks in reference for _, label in ticks if label]
    assert labels and all(label.startswith("$") for label in labels)  # matplotlib's own are mathtext
    assert levels[1] < 100 or any("10^" in label and "times" not in label for label in labels)
    assert levels[1] > 100 or any("times" in label for label in labels)  # minor ticks labelled in one decade
    assert fast == [
        (position, title, [(loc, plain_label(label)) for loc, label in ticks])
        for position, title, ticks in reference
    ]
    assert not any("$" in label for _, _, ticks in fast for _, label in ticks)
