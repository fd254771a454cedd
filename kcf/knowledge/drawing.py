"""The lineage of an item, and its learning curve, laid out for SVG pictures (``templates/lineage.svg`` and
``templates/curve.svg`` draw them).

Columns run left to right in the direction knowledge flowed: the sources an item was derived from (and theirs)
on the left, the item, then the items derived from it on the right. Each box is an item (agent type, task,
seed, mean steps), each arrow a derivation, labelled with the mapping (its hash and its ends) and the classes
where the two agents' elements met in the ontologies. Only plain data comes out: the template escapes every
text, so nothing a pusher wrote becomes markup. The learning curve is a polyline, one vertex per stored
point (at the middle episode of its bin), episodes across and steps to capture up from 0, with round ticks.

>>> from kcf.knowledge.lineage import Lineage
>>> from kcf.knowledge.select import Summary
>>> leaf = Summary("a" * 64, "hunter1", "2v1", 7, 1, 100, 40.0, 100, 1, "", ())
>>> drawing = lineage_drawing(Lineage(leaf), [], lambda step: "")
>>> [box.lines[0] for box in drawing.boxes], drawing.arrows
(['hunter1 in 2v1'], ())
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from kcf.knowledge.curve import Curve
from kcf.knowledge.item import Derivation
from kcf.knowledge.lineage import SHORT, Lineage, edges, layout, nodes
from kcf.knowledge.select import Summary

BOX_WIDTH, BOX_HEIGHT = 180, 58
COLUMN_STEP, ROW_STEP = 180 + 190, 58 + 30
MARGIN = 12
LABEL_CHARACTERS = 30
"""An arrow's label line is cut to this many characters (the tooltip and the table show it whole)."""


@dataclass(frozen=True)
class Box:
    """An item: its top-left corner, the lines written in it, its page and whether it is the page's item."""

    x: int
    y: int
    lines: tuple[str, ...]
    item_id: str
    current: bool


@dataclass(frozen=True)
class Arrow:
    """A derivation from ``source`` to ``target``: its ends, its label's lines and full text."""

    source: str
    target: str
    x1: int
    y1: int
    x2: int
    y2: int
    lines: tuple[str, ...]
    title: str


@dataclass(frozen=True)
class Drawing:
    width: int
    height: int
    boxes: tuple[Box, ...]
    arrows: tuple[Arrow, ...]


def _box_lines(item: Summary) -> tuple[str, ...]:
    return (
        f"{item.agent} in {item.task}",
        f"{item.id[:SHORT]} (seed {item.seed})",
        f"{item.mean_steps_last_100:.1f} steps",
    )


def _cut(text: str) -> str:
    return text if len(text) <= LABEL_CHARACTERS else text[: LABEL_CHARACTERS - 1] + "\u2026"


def edge_text(step: Derivation, meets: str) -> tuple[str, ...]:
    """The label of an arrow: the mapping, its ends and the meeting classes."""
    return (
        f"mapping {step.mapping[:SHORT]}",
        f"{step.source_agent} \u2192 {step.target_agent}, {step.source_task} \u2192 {step.target_task}",
        f"meets: {meets}" if meets else "meets: (unknown)",
    )


def _arrow(
    source: Summary,
    target: Summary,
    step: Derivation,
    corner: Callable[[str], tuple[int, int]],
    meets: Callable[[Derivation], str],
) -> Arrow:
    """The arrow from the right side of the source's box to the left side of the target's."""
    (x1, y1), (x2, y2) = corner(source.id), corner(target.id)
    label = edge_text(step, meets(step))
    middle = BOX_HEIGHT // 2
    lines = tuple(_cut(line) for line in label)
    return Arrow(source.id, target.id, x1 + BOX_WIDTH, y1 + middle, x2, y2 + middle, lines, "; ".join(label))


def lineage_drawing(
    lineage: Lineage,
    derived: Sequence[tuple[Summary, Derivation]],
    meets: Callable[[Derivation], str],
) -> Drawing:
    """The picture of ``lineage`` (the page's item and its sources) and of the items ``derived`` from it.

    Args:
        lineage: the item's derivation tree.
        derived: the items derived from it, each with the derivation (the mapping) that names it.
        meets: the meeting classes of a derivation's mapping, as text.
    """
    places = layout(lineage)
    last = max(column for column, _ in places.values())
    for row, (child, _) in enumerate(derived):
        places.setdefault(child.id, (last + 1, row))
    links = [(source, item, step) for item, source, step in edges(lineage)]
    links += [(lineage.item, child, step) for child, step in derived]
    items = [*nodes(lineage), *(child for child, _ in derived)]

    def corner(item_id: str) -> tuple[int, int]:
        column, row = places[item_id]
        return MARGIN + column * COLUMN_STEP, MARGIN + row * ROW_STEP

    boxes = []
    for item in dict.fromkeys(items):
        x, y = corner(item.id)
        boxes.append(Box(x, y, _box_lines(item), item.id, item.id == lineage.item.id))
    arrows = [_arrow(source, target, step, corner, meets) for source, target, step in links]
    columns = max(column for column, _ in places.values()) + 1
    rows = max(row for _, row in places.values()) + 1
    return Drawing(
        2 * MARGIN + (columns - 1) * COLUMN_STEP + BOX_WIDTH,
        2 * MARGIN + (rows - 1) * ROW_STEP + BOX_HEIGHT,
        tuple(boxes),
        tuple(arrows),
    )


CURVE_WIDTH, CURVE_HEIGHT = 520, 280
CURVE_LEFT, CURVE_RIGHT, CURVE_TOP, CURVE_BOTTOM = 66, 16, 34, 48
"""The learning curve's picture (``templates/curve.svg``), in viewBox units; it scales to the page's width."""


@dataclass(frozen=True)
class Tick:
    """An axis mark: its position along the axis (viewBox units) and its label."""

    at: float
    label: str


@dataclass(frozen=True)
class CurveDrawing:
    """A learning curve as an SVG polyline (``points``: ``x,y`` pairs) in its plot box, with axis ticks."""

    points: str
    x_ticks: tuple[Tick, ...]
    y_ticks: tuple[Tick, ...]
    title: str
    width, height = CURVE_WIDTH, CURVE_HEIGHT  # the picture and its plot box (class constants, not fields)
    left, top = CURVE_LEFT, CURVE_TOP
    right, bottom = CURVE_WIDTH - CURVE_RIGHT, CURVE_HEIGHT - CURVE_BOTTOM


def ticks(high: float, most: int = 6) -> list[float]:
    """Round axis marks from 0 to at least ``high``: steps of 1, 2 or 5 times a power of ten.

    >>> ticks(47), ticks(300)
    ([0, 10, 20, 30, 40, 50], [0, 50, 100, 150, 200, 250, 300])
    >>> ticks(1), ticks(0) == ticks(1)
    ([0.0, 0.2, 0.4, 0.6, 0.8, 1.0], True)
    """
    high = max(high, 1)
    power = 10 ** math.floor(math.log10(high / most))
    step = next(n * power for n in (1, 2, 5, 10) if high / (n * power) <= most)
    count = math.ceil(high / step - 1e-9)
    return [n * step if isinstance(step, int) else round(n * step, 12) for n in range(count + 1)]


def _mark(value: float) -> str:
    return f"{value:,.0f}" if value == int(value) else f"{value:g}"


def curve_drawing(curve: Curve, item_id: str) -> CurveDrawing:
    """The picture of an item's learning curve: episodes across, steps to capture up (from 0)."""
    x_marks = ticks(curve.episodes)
    y_marks = ticks(float(curve.steps.max()) if len(curve.steps) else 1.0)
    box_right, box_bottom = CURVE_WIDTH - CURVE_RIGHT, CURVE_HEIGHT - CURVE_BOTTOM

    def x(episode: Any) -> Any:  # a number or an array of them
        return CURVE_LEFT + (box_right - CURVE_LEFT) * episode / x_marks[-1]

    def y(steps: Any) -> Any:
        return box_bottom - (box_bottom - CURVE_TOP) * steps / y_marks[-1]

    pairs = zip(x(curve.episodes_at()).tolist(), y(curve.steps).tolist(), strict=True)
    points = " ".join(f"{across:.1f},{up:.1f}" for across, up in pairs)
    per_point = "each episode" if curve.bin == 1 else f"the mean of each {curve.bin} episodes"
    title = (
        f"Learning curve of item {item_id[:SHORT]}: steps to capture per episode over {curve.episodes} "
        f"episodes ({len(curve.steps)} points, {per_point}), from {curve.steps[0]:.1f} steps at first "
        f"to {curve.steps[-1]:.1f} at the end"
    )
    return CurveDrawing(
        points,
        tuple(Tick(x(mark), _mark(mark)) for mark in x_marks),
        tuple(Tick(y(mark), _mark(mark)) for mark in y_marks),
        title,
    )
