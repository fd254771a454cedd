"""The comparison report: Table II with the paper's values beside ours, and Fig. 9-style learning curves.

:func:`write_report` takes runs already loaded (:class:`RunData`: ``metrics.json``, ``config.yaml`` and the
learning curves, read by :func:`kcf.experiment.load_runs`) and writes ``report.md``, ``report.html`` and
``figures/<condition>.png`` plus ``figures/overview.png``.

The paper's values are the published Table II; the mean steps per episode they imply (first and last
100 episodes of each arm) follow from ``without = JS / (1 - RJS)``, ``with = RJS * without`` (likewise DCS,
RDCS) and are shown beside our measured levels.

Names from the run data never reach a path or a page raw (:mod:`kcf.results.markup`): a figure's file name
is sanitised, every cell and title escaped for its page.

>>> implied_levels(PAPER_TABLE_II["self_transfer"])["early_without"]
371.45
"""

from __future__ import annotations

import contextlib
import html
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kcf.errors import ConfigError
from kcf.fileio import atomic_write_text
from kcf.results import selection
from kcf.results.markup import OVERVIEW, figure_stem, html_text, markdown_text, plain_text
from kcf.results.metrics import MIN_SEEDS_FOR_INTERVAL, NON_NEGATIVE
from kcf.results.plots import CurvePanel, save_overview, save_panel
from kcf.vocabulary import PAPER_TABLE_II, PAPER_TITLES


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


@dataclass(frozen=True)
class RunData:
    """What the report needs from one run directory."""

    path: Path
    name: str
    metrics: dict[str, Any]
    config: dict[str, Any]
    curves: dict[str, NDArray[np.int64]] = field(default_factory=dict)
    """Per arm (``with``, ``without``), a ``(n_seeds, episodes)`` array of steps per episode."""

    @property
    def paper_row(self) -> str | None:
        return self.metrics.get("paper_row")

    tag: str = ""
    """Set when several runs of one condition are reported together (their directories' parent)."""
    selected: dict[str, Any] | None = None
    """``selected_source.json``: the source knowledge chosen from the repository, and why."""

    @property
    def title(self) -> str:
        title = plain_text(PAPER_TITLES.get(self.paper_row or "", self.name))
        return f"{title} [{self.tag}]" if self.tag else title

    @property
    def figure_name(self) -> str:
        """The file name of this run's figure, without ``.png`` (:func:`figure_stem`)."""
        return figure_stem(f"{self.name}-{self.tag}" if self.tag else self.name)


def tag_repeated_conditions(runs: Sequence[RunData]) -> list[RunData]:
    """Runs of the same condition (e.g. two presets) get distinct titles and figure files.

    The tag is the run directory's parent name (``reproduce-text``), or its position when that repeats too.
    """
    names = [run.name for run in runs]
    tagged = []
    for number, run in enumerate(runs):
        if names.count(run.name) == 1:
            tagged.append(run)
            continue
        parents = [other.path.resolve().parent.name for other in runs if other.name == run.name]
        parent = run.path.resolve().parent.name
        tag = parent if parents.count(parent) == 1 and parent else str(number + 1)
        tagged.append(replace(run, tag="".join(c if c.isalnum() or c in "._-" else "_" for c in tag)))
    return tagged


REPORTED_KEYS = frozenset(
    {
        "JS",
        "RJS",
        "DCS",
        "RDCS",
        "early_with",
        "early_without",
        "asymptotic_with",
        "asymptotic_without",
        "total_steps_ratio",
        "time_to_threshold_with",
        "time_to_threshold_without",
        "pooled",
        "capped",
        "threshold_steps",
        "seeds",
        "episodes",
        "window",
        "confidence",
        "step_cap",
    }
)
"""The metrics.json keys the report reads."""


def paper_order(runs: Sequence[RunData]) -> list[RunData]:
    """The paper's four conditions first, in Table II's order; others after, by name."""
    order = list(PAPER_TABLE_II)
    return sorted(runs, key=lambda r: (order.index(r.paper_row) if r.paper_row in order else 99, r.name))


def _number(value: float | None, digits: int) -> str:
    return "–" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def _estimate(entry: dict[str, Any], digits: int, metric: str = "") -> str:
    """``mean [low, high]`` of a metrics.json estimate: the interval from :data:`MIN_SEEDS_FOR_INTERVAL`
    values on (``mean (n=2, no interval)`` below), clipped at 0 for a metric in :data:`NON_NEGATIVE`.

    >>> _estimate({"mean": 4520.4, "ci_low": -12963.5, "ci_high": 22004.2, "n": 2}, 1, "early_with")
    '4520.4 (n=2, no interval)'
    >>> _estimate({"mean": 90.0, "ci_low": -20.0, "ci_high": 200.0, "n": 3}, 1, "early_with")
    '90.0 [0.0, 200.0]'
    >>> _estimate({"mean": 5.0, "ci_low": -2.0, "ci_high": 12.0, "n": 3}, 1, "JS")
    '5.0 [-2.0, 12.0]'
    """
    mean = _number(entry.get("mean"), digits)
    if entry.get("ci_low") is None or entry.get("ci_high") is None:
        return mean
    n = entry.get("n") or 0
    if n < MIN_SEEDS_FOR_INTERVAL:
        return f"{mean} (n={n}, no interval)"
    low = max(entry["ci_low"], 0.0) if metric in NON_NEGATIVE else entry["ci_low"]
    return f"{mean} [{_number(low, digits)}, {_number(entry['ci_high'], digits)}]"


def _digits(metric: str) -> int:
    return 2 if metric.startswith("R") or metric == "total_steps_ratio" else 1


def table_ii(runs: Sequence[RunData]) -> tuple[list[str], list[list[str]]]:
    """Rows in Table II's layout: per metric our mean [95 % CI] and the paper's value."""
    header = ["Experiment"]
    for metric in ("JS", "RJS", "DCS", "RDCS"):
        header += [f"{metric} (ours)", f"{metric} (paper)"]
    rows = []
    for run in runs:
        paper = PAPER_TABLE_II.get(run.paper_row or "", {})
        row = [run.title]
        for metric in ("JS", "RJS", "DCS", "RDCS"):
            row += [_estimate(run.metrics[metric], _digits(metric), metric), _number(paper.get(metric), 2)]
        rows.append(row)
    return header, rows


def levels_table(runs: Sequence[RunData]) -> tuple[list[str], list[list[str]]]:
    """Mean steps per episode, first and last window, both arms; the paper's implied levels beside."""
    header = [
        "Experiment",
        "first w/o",
        "paper",
        "first with",
        "paper",
        "last w/o",
        "paper",
        "last with",
        "paper",
    ]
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


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A GitHub-flavoured table; every cell is literal text (:func:`markdown_text`)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(markdown_text(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def html_table(header: list[str], rows: list[list[str]]) -> str:
    head = "".join(f"<th>{html_text(cell)}</th>" for cell in header)
    body = "".join("<tr>" + "".join(f"<td>{html_text(c)}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


SECTIONS = (
    ("Table II: ours (mean [95% CI] over seeds) beside the paper's (one run)", table_ii),
    ("Mean steps per episode (first / last window) beside the levels the paper's values imply", levels_table),
    ("Taylor & Stone (2009) metrics, pooled ratios, capped episodes", literature_table),
    ("Set-up", setup_table),
)


@contextlib.contextmanager
def _writing(path: Path, on_write: Callable[[Path], None] | None) -> Iterator[None]:
    """Tell ``on_write`` (a run directory's manifest) of ``path``, then write it; OSError -> ConfigError."""
    if on_write is not None:
        on_write(path)
    try:
        yield
    except OSError as err:
        message = f"cannot write the report: {err.strerror or err}"
        raise ConfigError(message, file=str(path), hint="choose a folder you can write with --out") from None


def write_figures(
    runs: Sequence[RunData], out: Path, on_write: Callable[[Path], None] | None = None
) -> list[Path]:
    """One PNG per condition and the overview, each written atomically; returns the paths (overview last)."""
    panels = []
    paths = []
    for run in runs:
        panel = CurvePanel(
            run.title, run.curves, smooth=run.metrics["window"], confidence=run.metrics["confidence"]
        )
        panels.append(panel)
        path = out / "figures" / f"{run.figure_name}.png"
        with _writing(path, on_write):
            paths.append(save_panel(path, panel))
    path = out / "figures" / f"{OVERVIEW}.png"
    with _writing(path, on_write):
        paths.append(save_overview(path, panels))
    return paths


def default_report_dir(runs: Sequence[RunData]) -> Path:
    """Where a report goes when no folder is named: the run directory (one) or the runs' common parent."""
    parents = {run.path.resolve().parent for run in runs}
    return runs[0].path if len(runs) == 1 else (parents.pop() if len(parents) == 1 else Path.cwd())


INTRO = (
    "Paper: Table II of the KCF/HTL paper (one run per condition). Ours: every metric per seed, mean "
    "and Student-t confidence interval over seeds (the level the experiment sets, 95% by default), shown "
    f"from {MIN_SEEDS_FOR_INTERVAL} seeds on: with two the t factor is 12.7 and the interval says only that "
    "two seeds are too few (n=2, no interval). Intervals of steps, ratios and episodes, which cannot be "
    "negative, are clipped at 0. Steps per episode: lower is better; "
    "RJS/RDCS < 1 and JS/DCS > 0 mean transfer helped."
)


def report_pages(runs: Sequence[RunData], figures: Sequence[str]) -> tuple[str, str]:
    """The Markdown and the HTML report; ``figures`` are the figures' paths relative to the report."""
    markdown = ["# kcf transfer report", "", INTRO, ""]
    body = [f"<h1>kcf transfer report</h1><p>{html.escape(INTRO)}</p>"]
    chosen = ((selection.TITLE, selection.selection_table),) if any(run.selected for run in runs) else ()
    for title, build in (*SECTIONS, *chosen):
        header, rows = build(runs)
        markdown += [f"## {title}", "", markdown_table(header, rows), ""]
        body.append(f"<h2>{html.escape(title)}</h2>{html_table(header, rows)}")
    markdown += ["## Learning curves", "", f"![overview]({figures[-1]})", ""]
    markdown += [f"- [{markdown_text(run.title)}]({path})" for run, path in zip(runs, figures, strict=False)]
    body.append(f'<h2>Learning curves</h2><img src="{figures[-1]}" alt="overview" style="max-width:100%">')
    body.append(
        "<ul>"
        + "".join(
            f'<li><a href="{html.escape(path)}">{html_text(run.title)}</a></li>'
            for run, path in zip(runs, figures, strict=False)
        )
        + "</ul>"
    )
    style = "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 6px;font-size:13px}"
    page = f"<!doctype html><html><head><meta charset='utf-8'><title>kcf report</title><style>{style}</style>"
    page += "</head><body>" + "".join(body) + "</body></html>\n"
    return "\n".join(markdown) + "\n", page


def write_report(
    loaded: Sequence[RunData],
    out: str | Path | None = None,
    *,
    on_write: Callable[[Path], None] | None = None,
) -> list[Path]:
    """Write ``report.md``, ``report.html`` and the figures for the given runs into ``out``.

    The runs are loaded beforehand (:func:`kcf.experiment.load_runs`); ``out`` defaults to
    :func:`default_report_dir`. ``on_write`` is told each path before its file is written (a run
    directory records it in its manifest). Returns the paths written.

    Raises:
        ConfigError: a file cannot be written (a read-only folder, a full disk); it names the file.
    """
    runs = tag_repeated_conditions(paper_order(loaded))
    out = Path(out) if out is not None else default_report_dir(runs)
    figures = write_figures(runs, out, on_write)
    markdown, page = report_pages(runs, [figure.relative_to(out).as_posix() for figure in figures])
    for name, text in (("report.md", markdown), ("report.html", page)):
        with _writing(out / name, on_write):
            atomic_write_text(out / name, text)
    return [out / "report.md", out / "report.html", *figures]
