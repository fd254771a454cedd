"""Ontology designs ranked by the transfer they give: one experiment run on each ontology folder.

Each variant is a point of a sweep over the ``ontology`` key (:mod:`kcf.experiment.sweep`): the same
experiment, the same seeds, another ontology folder. The variants are ranked by jumpstart (JS, higher
first), ties broken by the total-steps ratio (with ÷ without transfer, lower first), and the report shows
beside the ranking the mapping entries that differ between the variants, read from each run's
``plan.json``: "flat maps hunter2's hunter2_upper_right to {hunter1_front, hunter1_back, ...}".
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from kcf.errors import ConfigError
from kcf.experiment.sweep import (
    METRICS,
    Override,
    SweepPoint,
    build_points,
    interval_cell,
    parse_override,
    point_row,
)

RANKED = ("JS", "total_steps_ratio", *METRICS[1:])
"""The figures of the ranking table (JS first: the ranking key)."""
PAIRED = "JS_vs_first"
"""The column of each variant's jumpstart minus the first variant's, seed by seed (the seeds are shared)."""
SHOWN = (*RANKED, PAIRED)


def variant_points(path: Path, variants: list[Path], singles: list[str]) -> list[SweepPoint]:
    """One point per ontology folder (named by the folder), every experiment checked before any runs."""
    if len(variants) < 2:
        raise ConfigError(
            "give two or more ontology folders to compare (--ontology FOLDER, --git REV)",
            element="--ontology",
        )
    for folder in variants:
        if not folder.is_dir():
            raise ConfigError(f"no ontology folder {folder}", element="--ontology")
    names = [folder.resolve().name for folder in variants]
    if len(set(names)) != len(names):
        names = [f"{name}-{number}" for number, name in enumerate(names)]
    axis = Override("ontology", tuple(str(folder.resolve()) for folder in variants), "--ontology")
    single = [parse_override(text, multi=False) for text in singles]
    return build_points(path, single, [axis], names)


def ranking(points: list[SweepPoint], paths: list[Path]) -> list[dict[str, Any]]:
    """The variants' rows (:func:`point_row` with the total-steps ratio), best first."""
    rows = [point_row(p, path, RANKED) for p, path in zip(points, paths, strict=True)]
    first = _per_seed_jumpstart(paths[0])
    for row, point, path in zip(rows, points, paths, strict=True):
        row["variant"] = point.label.split("-", 1)[1]
        row |= paired_difference(_per_seed_jumpstart(path), first, row["confidence"])

    def key(row: dict[str, Any]) -> tuple[float, float]:
        js, total = row["JS"], row["total_steps_ratio"]
        return (-js if js is not None else math.inf, total if total is not None else math.inf)

    return sorted(rows, key=key)


def _per_seed_jumpstart(run_dir: Path) -> list[float]:
    (entry,) = json.loads((run_dir / "metrics.json").read_text(encoding="utf-8")).values()
    return [math.nan if value is None else value for value in entry["JS"].get("per_seed", [])]


def paired_difference(values: list[float], first: list[float], confidence: float) -> dict[str, Any]:
    """:data:`PAIRED` and its interval: the mean of the seed-by-seed differences (Student t; the variants
    share their seeds, so this is tighter than comparing two intervals). None without per-seed values.

    >>> paired_difference([3.0, 5.0, 7.0], [1.0, 2.0, 3.0], 0.95)["JS_vs_first"]
    3.0
    """
    from kcf.results.intervals import mean_interval

    if not values or len(values) != len(first):
        return {PAIRED: None, f"{PAIRED}_low": None, f"{PAIRED}_high": None}
    estimate = mean_interval([a - b for a, b in zip(values, first, strict=True)], confidence)
    bounds = [None if math.isnan(v) else v for v in (estimate.mean, estimate.ci_low, estimate.ci_high)]
    return dict(zip((PAIRED, f"{PAIRED}_low", f"{PAIRED}_high"), bounds, strict=True))


def _entries(plan: dict[str, Any]) -> dict[tuple[str, str, str], tuple[str, ...]]:
    """Every mapping row of a run's plan: (direction, kind, target element) -> its source elements."""
    entries = {}
    for direction in plan["directions"]:
        mapping = direction["mapping"]
        where = f"{mapping['target_agent']} <- {mapping['source_agent']}"
        for kind in ("actions", "slots"):
            for row in mapping[kind]:
                entries[(where, kind, row["target"])] = tuple(row["sources"])
    return entries


def mapping_differences(names: list[str], paths: list[Path]) -> list[str]:
    """One sentence per mapping entry whose sources differ between the variants (empty: none differ)."""
    plans = [json.loads((path / "plan.json").read_text(encoding="utf-8")) for path in paths]
    tables = [_entries(plan) for plan in plans]
    lines = []
    for entry in sorted(set().union(*tables)):
        seen = [table.get(entry) for table in tables]
        if len(set(seen)) < 2:
            continue
        where, _, target = entry
        parts = [
            f"{name} maps it to {{{', '.join(sources)}}}" if sources else f"{name} leaves it unmapped"
            if sources is not None else f"{name} has no such entry"
            for name, sources in zip(names, seen, strict=True)
        ]
        lines.append(f"{where}, {target}: " + "; ".join(parts))
    return lines


def ranking_table(rows: list[dict[str, Any]]) -> tuple[list[str], list[list[str]]]:
    """The ranking's header and rows (rank, ontology, then mean [low, high] per figure), plain text."""
    header = ["rank", "ontology", *SHOWN]
    body = [
        [str(rank), row["variant"]] + [interval_cell(row, metric) for metric in SHOWN]
        for rank, row in enumerate(rows, start=1)
    ]
    return header, body


def ranking_note(rows: list[dict[str, Any]]) -> str:
    """How the variants are ranked, and over how many seeds."""
    return (
        "Ranked by jumpstart (JS, higher first), then the total-steps ratio (lower first); mean over "
        f"{rows[0]['seeds']} seeds [confidence interval of the mean]. {PAIRED}: JS minus the first "
        "variant's JS, seed by seed (the variants share their seeds), with the interval of that mean."
    )


NO_DIFFERENCE = "No mapping entry differs between the variants."


def evaluate_markdown(name: str, rows: list[dict[str, Any]], differences: list[str]) -> str:
    """``evaluate.md``: the ranking (mean [interval] per figure) and the differing mapping entries."""
    from kcf.results.markup import markdown_text
    from kcf.results.report import markdown_table

    lines = [f"# Ontology designs ranked by transfer: {markdown_text(name)}", "", ranking_note(rows), ""]
    lines += [markdown_table(*ranking_table(rows)), "", "## Mapping entries that differ", ""]
    lines += [f"- {markdown_text(line)}" for line in differences] or [NO_DIFFERENCE]
    return "\n".join(lines) + "\n"


def evaluate_html(name: str, rows: list[dict[str, Any]], differences: list[str]) -> str:
    """``evaluate.html``: the same ranking and differing entries as :func:`evaluate_markdown`, every text
    escaped for HTML (the report's page and table helpers)."""
    from kcf.results.markup import html_text
    from kcf.results.report import html_page, html_table

    title = f"Ontology designs ranked by transfer: {name}"
    body = [f"<h1>{html_text(title)}</h1>", f"<p>{html_text(ranking_note(rows))}</p>"]
    body += [html_table(*ranking_table(rows)), "<h2>Mapping entries that differ</h2>"]
    items = "".join(f"<li>{html_text(line)}</li>" for line in differences)
    body.append(f"<ul>{items}</ul>" if differences else f"<p>{html_text(NO_DIFFERENCE)}</p>")
    return html_page(title, body)
