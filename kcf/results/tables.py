"""The report's tables: Table II beside the paper, the paper's one run against our prediction intervals, the
ratios three ways, the levels, the Taylor & Stone metrics and the set-up. Each returns ``(header, rows)`` of
plain text cells (escaped for its page by :mod:`kcf.results.report`).

The paper's values are the published Table II (one run, window 100); the mean steps per episode they imply
(first and last 100 episodes of each arm) follow from ``without = JS / (1 - RJS)``, ``with = RJS * without``
(likewise DCS, RDCS).

>>> implied_levels(PAPER_TABLE_II["self_transfer"])["early_without"]
371.45
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from kcf.results.metrics import MIN_SEEDS_FOR_INTERVAL, NON_NEGATIVE
from kcf.results.rundata import RunData
from kcf.vocabulary import PAPER_TABLE_II

PAPER_WINDOW = 100
"""The paper's metric window (episodes): Table II's first and last 100 episodes."""
PAPER_METRICS = ("JS", "RJS", "DCS", "RDCS")


def implied_levels(paper: dict[str, float]) -> dict[str, float]:
    """Mean steps per episode implied by the paper's JS/RJS (first 100) and DCS/RDCS (last 100)."""
    early_without = paper["JS"] / (1.0 - paper["RJS"])
    late_without = paper["DCS"] / (1.0 - paper["RDCS"])
    return {
        "early_without": round(early_without, 2),
        "early_with": round(paper["RJS"] * early_without, 2),
        "asymptotic_without": round(late_without, 2),
        "asymptotic_with": round(paper["RDCS"] * late_without, 2),
    }


def _number(value: float | None, digits: int) -> str:
    return "–" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def _estimate(entry: dict[str, Any] | None, digits: int, metric: str = "", bounds: str = "ci") -> str:
    """``mean [low, high]`` of a metrics.json estimate (``bounds``: ``ci`` the confidence interval, ``pi``
    the prediction interval): the interval from :data:`MIN_SEEDS_FOR_INTERVAL` values on (``mean (n=2, no
    interval)`` below), clipped at 0 for a metric in :data:`NON_NEGATIVE`; ``–`` for an estimate the run does
    not have (written by an older kcf).

    >>> _estimate({"mean": 4520.4, "ci_low": -12963.5, "ci_high": 22004.2, "n": 2}, 1, "early_with")
    '4520.4 (n=2, no interval)'
    >>> _estimate({"mean": 90.0, "ci_low": -20.0, "ci_high": 200.0, "n": 3}, 1, "early_with")
    '90.0 [0.0, 200.0]'
    >>> _estimate({"mean": 5.0, "ci_low": -2.0, "ci_high": 12.0, "n": 3}, 1, "JS")
    '5.0 [-2.0, 12.0]'
    """
    if entry is None:
        return "–"
    mean = _number(entry.get("mean"), digits)
    low, high = entry.get(f"{bounds}_low"), entry.get(f"{bounds}_high")
    if entry.get("note") and entry.get("mean") is None:
        return f"– ({entry['note']})"
    if low is None or high is None:
        return mean
    n = entry.get("n") or 0
    if n < MIN_SEEDS_FOR_INTERVAL:
        return f"{mean} (n={n}, no interval)"
    low = max(low, 0.0) if metric in NON_NEGATIVE else low
    return f"{mean} [{_number(low, digits)}, {_number(high, digits)}]"


def _digits(metric: str) -> int:
    return 2 if metric.startswith("R") or metric == "total_steps_ratio" else 1


def windows(runs: Sequence[RunData]) -> list[int]:
    """The metric windows of the runs that differ from the paper's 100 episodes (e.g. ``[50]`` for
    ``kcf reproduce --quick``); empty when every run uses the paper's window."""
    return sorted(
        {run.metrics["window"] for run in runs if run.metrics.get("window", PAPER_WINDOW) != PAPER_WINDOW}
    )


def _sides(runs: Sequence[RunData]) -> tuple[str, str]:
    """The column labels of ours and the paper's: ``ours``/``paper``, or with the windows when they differ."""
    other = windows(runs)
    if not other:
        return "ours", "paper"
    ours = "/".join(str(w) for w in sorted({run.metrics.get("window", PAPER_WINDOW) for run in runs}))
    return f"ours, w={ours}", f"paper, w={PAPER_WINDOW}"


def table_ii(runs: Sequence[RunData]) -> tuple[list[str], list[list[str]]]:
    """Rows in Table II's layout: per metric our mean [95 % CI] and the paper's value. RJS and RDCS are the
    plain means of the per-seed ratios (:func:`ratios_table` gives the geometric and pooled ones beside)."""
    ours, theirs = _sides(runs)
    header = ["Experiment"]
    for metric in PAPER_METRICS:
        header += [f"{metric} ({ours})", f"{metric} ({theirs})"]
    rows = []
    for run in runs:
        paper = PAPER_TABLE_II.get(run.paper_row or "", {})
        row = [run.title]
        for metric in PAPER_METRICS:
            row += [_estimate(run.metrics[metric], _digits(metric), metric), _number(paper.get(metric), 2)]
        rows.append(row)
    return header, rows


def _side(paper: float, low: float | None, high: float | None) -> str:
    """Where the paper's value lies against an interval: ``inside``, ``above``, ``below`` (``–``: none)."""
    if low is None or high is None:
        return "–"
    return "above" if paper > high else "below" if paper < low else "inside"


def paper_sides(runs: Sequence[RunData], bounds: str) -> list[tuple[str, str, str]]:
    """``(run title, metric, side)`` of every paper value with an interval of ours (``bounds``: ``pi`` or
    ``ci``), from :data:`MIN_SEEDS_FOR_INTERVAL` seeds on. The side is taken against the computed bounds."""
    found = []
    for run in runs:
        paper = PAPER_TABLE_II.get(run.paper_row or "")
        for metric in PAPER_METRICS if paper else ():
            entry = run.metrics[metric]
            if (entry.get("n") or 0) >= MIN_SEEDS_FOR_INTERVAL:
                side = _side(paper[metric], entry.get(f"{bounds}_low"), entry.get(f"{bounds}_high"))
                found.append((run.title, metric, side))
    return found


def paper_check_table(runs: Sequence[RunData]) -> tuple[list[str], list[list[str]]]:
    """The paper's single run against a 95 % t prediction interval for one run of ours (mean [PI])."""
    ours, theirs = _sides(runs)
    header = ["Experiment"]
    for metric in PAPER_METRICS:
        header += [f"{metric} one run ({ours})", f"{metric} ({theirs})"]
    sides = {(title, metric): side for title, metric, side in paper_sides(runs, "pi")}
    rows = []
    for run in runs:
        paper = PAPER_TABLE_II.get(run.paper_row or "", {})
        row = [run.title]
        for metric in PAPER_METRICS:
            cell = _number(paper.get(metric), 2)
            side = sides.get((run.title, metric))
            row += [
                _estimate(run.metrics[metric], _digits(metric), metric, "pi"),
                f"{cell} ({side})" if side else cell,
            ]
        rows.append(row)
    return header, rows


def outside_summary(runs: Sequence[RunData]) -> str:
    """How many of the paper's values lie outside our intervals, both ways: the prediction interval for one
    run (the fair comparison with a one-run paper) and the confidence interval of our mean."""
    parts = []
    for bounds, what in (
        ("pi", "a 95% prediction interval for one run of ours"),
        ("ci", "the 95% CI of our mean"),
    ):
        sides = [side for _, _, side in paper_sides(runs, bounds) if side != "–"]
        if not sides:
            return (
                "No paper value is compared: that needs a paper condition, 3 or more seeds and a "
                "metrics.json with prediction intervals (an older one is rewritten by "
                "`kcf run RUN_DIR/config.yaml --resume --out RUN_DIR`)."
            )
        above, below = sides.count("above"), sides.count("below")
        parts.append(
            f"{above + below} of {len(sides)} paper values lie outside {what} ({above} above, {below} below)"
        )
    return "; ".join(parts) + "."


def _ratio_cells(run: RunData, metric: str) -> list[str]:
    return [
        _estimate(run.metrics.get(key), 2, key) for key in (metric, f"{metric}_geometric", f"{metric}_pooled")
    ]


def ratios_table(runs: Sequence[RunData]) -> tuple[list[str], list[list[str]]]:
    """RJS and RDCS three ways: the plain mean of the per-seed ratios (Table II's; t interval), their
    geometric mean (log-t interval) and the pooled ratio Σ with / Σ without (delta-method interval)."""
    header = ["Experiment"]
    for metric in ("RJS", "RDCS"):
        header += [f"{metric} mean", f"{metric} geometric", f"{metric} pooled"]
    return header, [[run.title, *_ratio_cells(run, "RJS"), *_ratio_cells(run, "RDCS")] for run in runs]


def levels_table(runs: Sequence[RunData]) -> tuple[list[str], list[list[str]]]:
    """Mean steps per episode, first and last window, both arms; the paper's implied levels beside."""
    ours, theirs = _sides(runs)
    paper_label = "paper" if theirs == "paper" else theirs
    window = "" if ours == "ours" else f" ({ours.removeprefix('ours, ')})"
    header = ["Experiment"]
    for label in ("first w/o", "first with", "last w/o", "last with"):
        header += [label + window, paper_label]
    rows = []
    for run in runs:
        paper = implied_levels(PAPER_TABLE_II[run.paper_row]) if run.paper_row in PAPER_TABLE_II else {}
        row = [run.title]
        for key in ("early_without", "early_with", "asymptotic_without", "asymptotic_with"):
            row += [_estimate(run.metrics[key], 1, key), _number(paper.get(key), 0)]
        rows.append(row)
    return header, rows


def _reached(entry: dict[str, Any]) -> str:
    return f"{_estimate(entry, 0, 'time_to_threshold_with')} ({entry['n']}/{len(entry['per_seed'])} reached)"


def literature_table(runs: Sequence[RunData]) -> tuple[list[str], list[list[str]]]:
    """Taylor & Stone's metrics, the pooled ratios and the capped episodes."""
    header = [
        "Experiment",
        "total steps ratio",
        "time to threshold w/o",
        "time to threshold with",
        "threshold (steps)",
        "pooled RJS",
        "pooled RDCS",
        "capped w/o",
        "capped with",
    ]
    rows = []
    for run in runs:
        metrics = run.metrics
        capped = metrics["capped"]
        rows.append(
            [
                run.title,
                _estimate(metrics["total_steps_ratio"], 2, "total_steps_ratio"),
                _reached(metrics["time_to_threshold_without"]),
                _reached(metrics["time_to_threshold_with"]),
                _number(metrics["threshold_steps"], 1),
                _number(metrics["pooled"]["RJS"], 2),
                _number(metrics["pooled"]["RDCS"], 2),
                str(sum(capped["without_transfer"])),
                str(sum(capped["with_transfer"])),
            ]
        )
    return header, rows


def setup_table(runs: Sequence[RunData]) -> tuple[list[str], list[list[str]]]:
    header = [
        "Experiment",
        "target",
        "seeds",
        "episodes",
        "window",
        "game preset",
        "step cap",
        "run directory",
    ]
    rows = []
    for run in runs:
        target = run.config["target"]
        team = f"{target['task']} [{', '.join(target['hunters'])}]"
        rows.append(
            [
                run.title,
                team,
                str(len(run.metrics["seeds"])),
                str(run.metrics["episodes"]),
                str(run.metrics["window"]),
                str(run.metrics.get("game_preset") or "(custom)"),
                str(run.metrics["step_cap"]),
                str(run.path),
            ]
        )
    return header, rows
