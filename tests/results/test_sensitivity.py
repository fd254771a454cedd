"""The sweep's sensitivity figures: fixed margins (no tight_layout pass) that still hold every label."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from matplotlib.figure import Figure

from kcf.results import sensitivity

SCHEDULE = {"schedule": "exponential", "start": 0.85, "floor": 0.05, "rate": 0.9995}


def shown_tick_labels(axes: Any) -> list[Any]:
    """The tick labels matplotlib draws: those of ticks within the axis's view (it makes others it hides)."""
    labels = []
    for axis in (axes.xaxis, axes.yaxis):
        low, high = sorted(axis.get_view_interval())
        tolerance = (high - low) * 1e-9
        labels += [
            tick.label1
            for tick in axis.get_major_ticks()
            if low - tolerance <= tick.get_loc() <= high + tolerance and tick.label1.get_text()
        ]
    return labels


def rows_of(values: list[Any]) -> list[dict[str, Any]]:
    rows = []
    for value in values:
        for alpha in (0.1, 0.2):
            row: dict[str, Any] = {"learning.tau": value, "learning.alpha": alpha}
            for metric in sensitivity.METRIC_NAMES:
                row |= {metric: -1234.5, f"{metric}_low": -99999.0, f"{metric}_high": 2.5}
            rows.append(row)
    return rows


@pytest.mark.slow  # two figures drawn: ~1 s
@pytest.mark.parametrize(
    "values", [[0.2, 0.5, 0.8], [SCHEDULE, 0.5, "closest-levels"]], ids=["numbers", "names"]
)
def test_every_label_of_a_sensitivity_figure_is_inside_it(values, tmp_path: Path, monkeypatch) -> None:
    drawn: list[Figure] = []
    monkeypatch.setattr(sensitivity, "save_figure", lambda path, figure: drawn.append(figure) or path)
    sensitivity.save_sensitivity(
        tmp_path / "s.png", "learning.tau", rows_of(values), ["learning.tau", "learning.alpha"]
    )
    (figure,) = drawn
    renderer = figure.canvas.get_renderer()
    figure.draw(renderer)
    inside = figure.bbox
    texts = [text for axes in figure.axes for text in shown_tick_labels(axes)]
    texts += [axes.xaxis.label for axes in figure.axes] + [axes.title for axes in figure.axes]
    texts += [figure._suptitle]  # type: ignore[list-item]
    assert len(texts) > 30
    for text in texts:
        if text.get_text() and text.get_visible():
            box = text.get_window_extent(renderer)
            assert (
                inside.x0 <= box.x0 and box.x1 <= inside.x1 and inside.y0 <= box.y0 and box.y1 <= inside.y1
            ), text.get_text()
    boxes = [  # no label of one panel runs into a label of another
        (number, text.get_window_extent(renderer))
        for number, axes in enumerate(figure.axes)
        for text in shown_tick_labels(axes)
    ]
    for number, box in boxes:
        assert not any(other != number and box.overlaps(against) for other, against in boxes)
