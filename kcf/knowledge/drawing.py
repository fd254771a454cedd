"""The lineage of an item laid out for an SVG picture (``templates/lineage.svg`` draws it).

Columns run left to right in the direction knowledge flowed: the sources an item was derived from (and theirs)
on the left, the item, then the items derived from it on the right. Each box is an item (agent type, task,
seed, mean steps), each arrow a derivation, labelled with the mapping (its hash and its ends) and the classes
where the two agents' elements met in the ontologies. Only plain data comes out: the template escapes every
text, so nothing a pusher wrote becomes markup.

>>> from kcf.knowledge.lineage import Lineage
>>> from kcf.knowledge.select import Summary
>>> leaf = Summary("a" * 64, "hunter1", "2v1", 7, 1, 100, 40.0, 100, 1, "", ())
>>> drawing = lineage_drawing(Lineage(leaf), [], lambda step: "")
>>> [box.lines[0] for box in drawing.boxes], drawing.arrows
(['hunter1 in 2v1'], ())
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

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
