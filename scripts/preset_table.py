"""One preset-comparison table (every preset × condition × metric) from finished runs' ``metrics.json``.

``python scripts/preset_table.py runs/reproduce-closest-levels runs/reproduce-calibrated runs/reproduce-text``

Each argument is a run directory or a folder holding run directories (as ``kcf reproduce`` writes them). A
row is one condition and metric, a column one preset (the paper's single run first: Table II and the levels it
implies); a cell is our mean over seeds [95 % CI], formatted as in every kcf report
(:mod:`kcf.results.tables`: an interval from 3 seeds on, clipped at 0 for a quantity that cannot be
negative). RJS and RDCS are the plain means of the per-seed ratios (Table II's); the geometric and pooled
forms follow. A run directory without a ``metrics.json`` (unfinished) is named on stderr and skipped.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

COLUMNS = {  # metrics.json key -> column title
    "JS": "JS",
    "RJS": "RJS",
    "DCS": "DCS",
    "RDCS": "RDCS",
    "RJS_geometric": "RJS geo.",
    "RJS_pooled": "RJS pooled",
    "RDCS_geometric": "RDCS geo.",
    "RDCS_pooled": "RDCS pooled",
    "early_without": "first w/o",
    "early_with": "first with",
    "asymptotic_without": "last w/o",
    "asymptotic_with": "last with",
    "total_steps_ratio": "total steps ratio",
}
PAPER_METRICS = ("JS", "RJS", "DCS", "RDCS")  # Table II gives them with 2 decimals, the levels as steps


def find_runs(paths: list[Path]) -> tuple[list[tuple[Path, dict[str, Any]]], list[Path]]:
    """``(run directory, its metrics entry)`` for every finished run under ``paths`` (in order), and the
    run directories without ``metrics.json``."""
    found, missing = [], []
    for path in paths:
        candidates = [path] if (path / "config.yaml").is_file() else sorted(
            child for child in path.iterdir() if (child / "config.yaml").is_file()
        )  # fmt: skip
        for run in candidates:
            metrics = run / "metrics.json"
            if not metrics.is_file():
                missing.append(run)
                continue
            (entry,) = json.loads(metrics.read_text(encoding="utf-8")).values()
            found.append((run, entry))
    return found, missing


def table(runs: list[tuple[Path, dict[str, Any]]]) -> str:
    """The markdown table: a row per condition (Table II's order) and metric, a column per preset (in the
    order given; a run's folder name when two runs share a preset), the paper's single run first."""
    from kcf.results.report import markdown_table
    from kcf.results.tables import _digits, _estimate, _number, implied_levels
    from kcf.vocabulary import PAPER_ROWS, PAPER_TABLE_II, PAPER_TITLES

    columns: dict[str, dict[str, dict[str, Any]]] = {}  # column -> condition -> metrics entry
    for run, entry in runs:
        condition = entry.get("paper_row") or run.name
        column = entry.get("game_preset") or "no preset"
        if condition in columns.get(column, {}):
            column = run.parent.name
        columns.setdefault(column, {})[condition] = entry
    order = {row: number for number, row in enumerate(PAPER_ROWS)}
    conditions = sorted({c for entries in columns.values() for c in entries}, key=lambda c: order.get(c, 99))
    header = ["Condition", "metric", "paper (one run)", *columns]
    rows = []
    for condition in conditions:
        table_ii = PAPER_TABLE_II.get(condition)
        paper = {**table_ii, **implied_levels(table_ii)} if table_ii else {}
        for key, name in COLUMNS.items():
            cells = [
                _estimate(entries[condition].get(key), _digits(key), key) if condition in entries else "–"
                for entries in columns.values()
            ]
            digits = 2 if key in PAPER_METRICS else 0
            shown = _number(paper[key], digits) if key in paper else ""
            rows.append([PAPER_TITLES.get(condition, condition), name, shown, *cells])
    seeds = sorted({len(entry["seeds"]) for _, entry in runs})
    note = f"Ours: mean [95 % CI] over {'/'.join(map(str, seeds))} seeds per run."
    return note + "\n\n" + markdown_table(header, rows) + "\n\n" + outside_counts(runs, columns)


def outside_counts(runs: list[tuple[Path, dict[str, Any]]], columns: dict[str, Any]) -> str:
    """Per column (preset), how many of the paper's values lie outside our intervals (the report's count:
    :func:`kcf.results.tables.outside_summary`, prediction interval for one run and CI of the mean)."""
    from kcf.results.rundata import RunData
    from kcf.results.tables import outside_summary

    lines = []
    for column, entries in columns.items():
        data = [
            RunData(run, run.name, entry, {})
            for run, entry in runs
            if any(entry is e for e in entries.values())
        ]
        lines.append(f"- {column}: {outside_summary(data)}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    paths = [Path(arg) for arg in (sys.argv[1:] if argv is None else argv)]
    if not paths:
        print(__doc__.splitlines()[2].strip("`"), file=sys.stderr)
        return 2
    for path in paths:
        if not path.is_dir():
            print(f"preset_table: {path}: not a folder", file=sys.stderr)
            return 2
    runs, missing = find_runs(paths)
    for run in missing:
        print(f"preset_table: {run}: no metrics.json (unfinished run), skipped", file=sys.stderr)
    if not runs:
        print("preset_table: no finished run found", file=sys.stderr)
        return 2
    print(table(runs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
