"""The lineage of co-created knowledge, shown: as an indented tree, as Graphviz DOT text, or as a PNG.

The PNG is drawn with matplotlib (already kcf's plotting library), so no system package is needed; the DOT
text is written by kcf itself and renders with Graphviz where it is installed (``dot -Tsvg lineage.dot``).
Every node is an item (agent type, task, seed, mean steps); every edge a derivation, labelled with the
mapping (the ``prov:Plan``) that carried the knowledge from the source to the item.

>>> from kcf.knowledge.select import Summary
>>> leaf = Summary("a" * 64, "hunter1", "2v1", 7, 1, 100, 40.0, 100, 1, "", ())
>>> print(format_tree(Lineage(leaf)))
aaaaaaaaaaaa hunter1 in 2v1 (seed 1, mean 40.0 steps over the last 100 episodes)
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from kcf.errors import KnowledgeError
from kcf.fileio import atomic_write, atomic_write_text
from kcf.knowledge.item import Derivation
from kcf.knowledge.select import Summary

SHORT = 12
"""Characters of an id or a hash shown in a tree or a drawing."""


@dataclass(frozen=True)
class Lineage:
    """An item and the items it was derived from, each with the mapping (plan) used."""

    item: Summary
    sources: tuple[tuple[Derivation, Lineage], ...] = field(default=())

    def as_json(self) -> dict[str, Any]:
        return {
            "item": self.item.as_json(),
            "sources": [{"mapping": asdict(step), **source.as_json()} for step, source in self.sources],
        }


def lineage_steps(rows: Iterable[dict[str, Any]]) -> dict[str, dict[str, Derivation]]:
    """The rows of ``queries/lineage_steps.rq`` (variable -> term) as derived item -> source item -> step."""
    steps: dict[str, dict[str, Derivation]] = {}
    for row in rows:
        value = {name: term.value for name, term in row.items()}
        source = value["source"].rpartition(":")[2]
        steps.setdefault(value["derived"].rpartition(":")[2], {})[source] = Derivation(
            source,
            value["mapping"],
            value["sourceAgent"],
            value["targetAgent"],
            value["sourceTask"],
            value["targetTask"],
        )
    return steps


def tree(
    item_id: str,
    by_id: dict[str, Summary],
    steps: dict[str, dict[str, Derivation]],
    depth: int = 64,
    max_nodes: int = 10_000,
) -> Lineage:
    """The derivation tree of ``item_id`` from every step of its lineage read at once (``steps``: derived
    item -> source item -> derivation, :func:`lineage_steps`): each item's sources in the listing's order
    (``by_id``), ``depth`` levels at most.

    Raises:
        KnowledgeError: the tree has more than ``max_nodes`` nodes.
    """
    budget = [max_nodes]

    def grow(node: str, left: int) -> Lineage:
        budget[0] -= 1
        if budget[0] < 0:
            raise KnowledgeError("the derivation tree is too large to show", element=item_id)
        summary = by_id[node]
        plans = steps.get(node, {})
        if left <= 0 or not summary.derived_from:
            return Lineage(summary)
        sources = [source for source in summary.derived_from if source in by_id and source in plans]
        return Lineage(summary, tuple((plans[source], grow(source, left - 1)) for source in sources))

    return grow(item_id, depth)


def _node_text(item: Summary) -> str:
    return (
        f"{item.id[:SHORT]} {item.agent} in {item.task} (seed {item.seed}, "
        f"mean {item.mean_steps_last_100:.1f} steps over the last 100 episodes)"
    )


def _edge_text(step: Derivation) -> str:
    return (
        f"mapping {step.mapping[:SHORT]}: {step.source_agent} -> {step.target_agent}, "
        f"{step.source_task} -> {step.target_task}"
    )


def format_tree(lineage: Lineage) -> str:
    """The derivation tree as indented text: each item, then (one level in) the items it was derived from,
    each under the line naming the mapping that carried its knowledge."""
    lines: list[str] = []
    todo: list[tuple[Lineage | Derivation, int]] = [(lineage, 0)]
    while todo:
        node, depth = todo.pop()
        if isinstance(node, Derivation):
            lines.append("    " * depth + "  <- " + _edge_text(node))
            continue
        lines.append("    " * depth + _node_text(node.item))
        for step, source in reversed(node.sources):
            todo += [(source, depth + 1), (step, depth)]
    return "\n".join(lines)


def edges(lineage: Lineage) -> list[tuple[Summary, Summary, Derivation]]:
    """Every (item, source, derivation) of the tree, each once."""
    found: dict[tuple[Summary, Summary, Derivation], None] = {}
    todo = [lineage]
    while todo:
        node = todo.pop()
        for step, source in node.sources:
            found.setdefault((node.item, source.item, step))
            todo.append(source)
    return list(found)


def nodes(lineage: Lineage) -> list[Summary]:
    """Every item of the tree, each once, the root first."""
    found = {lineage.item: None}
    for _, source, _ in edges(lineage):
        found.setdefault(source)
    return list(found)


def to_dot(lineage: Lineage) -> str:
    """Graphviz DOT text: items as boxes, derivations as edges from source to item (JSON-quoted labels: a
    newline becomes DOT's ``\\n``)."""
    lines = ["digraph lineage {", "  rankdir=LR;", "  node [shape=box, fontname=Helvetica];"]
    for item in nodes(lineage):
        label = f"{item.agent} in {item.task}\nseed {item.seed}, {item.mean_steps_last_100:.1f} steps"
        lines.append(f"  {json.dumps(item.id[:SHORT])} [label={json.dumps(label)}];")
    for item, source, step in edges(lineage):
        label = f"{step.mapping[:SHORT]}\n{step.source_agent}->{step.target_agent}"
        lines.append(
            f"  {json.dumps(source.id[:SHORT])} -> {json.dumps(item.id[:SHORT])} [label={json.dumps(label)}];"
        )
    return "\n".join([*lines, "}"]) + "\n"


def layout(lineage: Lineage) -> dict[str, tuple[int, int]]:
    """Where each item is drawn: (column, row), the sources' columns left of the items derived from them."""
    depth: dict[str, int] = {lineage.item.id: 0}
    for item, source, _ in edges(lineage):
        depth[source.id] = max(depth.get(source.id, 0), depth[item.id] + 1)
    columns: dict[int, list[Summary]] = {}
    for item in nodes(lineage):
        columns.setdefault(depth[item.id], []).append(item)
    deepest = max(columns)
    return {
        item.id: (deepest - level, row) for level, items in columns.items() for row, item in enumerate(items)
    }


def write_png(lineage: Lineage, path: Path) -> None:
    """Draw the tree with matplotlib: sources on the left, the item on the right, mappings on the edges."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    place = {key: (column, -row) for key, (column, row) in layout(lineage).items()}
    deepest = max(column for column, _ in place.values())
    rows = max(-row for _, row in place.values()) + 1
    figure, axes = plt.subplots(figsize=(3.2 * (deepest + 1), 1.4 * rows + 1))
    for item, source, step in edges(lineage):
        (x0, y0), (x1, y1) = place[source.id], place[item.id]
        axes.annotate("", xy=(x1 - 0.28, y1), xytext=(x0 + 0.28, y0), arrowprops={"arrowstyle": "->"})
        axes.text(
            (x0 + x1) / 2,
            (y0 + y1) / 2 + 0.12,
            f"{step.source_agent}->{step.target_agent}\n{step.mapping[:SHORT]}",
            ha="center",
            fontsize=7,
            color="dimgray",
        )
    for item in nodes(lineage):
        x, y = place[item.id]
        axes.text(
            x,
            y,
            f"{item.agent} in {item.task}\n{item.id[:SHORT]}\n{item.mean_steps_last_100:.1f} steps",
            ha="center",
            va="center",
            fontsize=8,
            bbox={"boxstyle": "round", "facecolor": "white"},
        )
    axes.set_xlim(-0.6, deepest + 0.6)
    axes.set_ylim(-rows + 0.4, 0.6)
    axes.axis("off")
    figure.tight_layout()
    atomic_write(path, lambda stream: figure.savefig(stream, format="png", dpi=120), binary=True)
    plt.close(figure)


def write_dot(lineage: Lineage, path: Path) -> None:
    atomic_write_text(path, to_dot(lineage))
