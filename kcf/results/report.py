"""The comparison report: Table II with the paper's values beside ours, and Fig. 9-style learning curves.

:func:`write_report` takes runs already loaded (:class:`RunData`: ``metrics.json``, ``config.yaml`` and the
learning curves, read by :func:`kcf.experiment.load_runs`) and writes ``report.md``, ``report.html`` and
``figures/<condition>.png`` plus ``figures/overview.png``.

The tables are built in :mod:`kcf.results.tables` (Table II, the paper's one run against our prediction
intervals, the ratios three ways, the levels, Taylor & Stone, the set-up); this module lays them out as
Markdown and HTML and draws the figures (:mod:`kcf.results.plots`).

Names from the run data never reach a path or a page raw (:mod:`kcf.results.markup`): a figure's file name
is sanitised, every cell and title escaped for its page.
"""

from __future__ import annotations

import contextlib
import html
from collections.abc import Callable, Iterator, Sequence
from dataclasses import replace
from pathlib import Path

from kcf.errors import ConfigError
from kcf.fileio import atomic_write_text
from kcf.results import selection
from kcf.results.markup import OVERVIEW, html_text, markdown_text
from kcf.results.metrics import MIN_SEEDS_FOR_INTERVAL
from kcf.results.plots import CurvePanel, copy_figure, save_overview, save_panel
from kcf.results.rundata import REPORTED_KEYS, RunData
from kcf.results.tables import (
    PAPER_WINDOW,
    implied_levels,
    levels_table,
    literature_table,
    outside_summary,
    paper_check_table,
    ratios_table,
    setup_table,
    table_ii,
    windows,
)
from kcf.vocabulary import PAPER_TABLE_II

__all__ = [  # RunData, REPORTED_KEYS and the tables are imported from here by older callers
    "REPORTED_KEYS",
    "RunData",
    "implied_levels",
    "levels_table",
    "literature_table",
    "setup_table",
    "table_ii",
    "write_report",
]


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


def paper_order(runs: Sequence[RunData]) -> list[RunData]:
    """The paper's four conditions first, in Table II's order; others after, by name."""
    order = list(PAPER_TABLE_II)
    return sorted(runs, key=lambda r: (order.index(r.paper_row) if r.paper_row in order else 99, r.name))


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A GitHub-flavoured table; every cell is literal text (:func:`markdown_text`)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(markdown_text(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines)


def html_table(header: list[str], rows: list[list[str]]) -> str:
    head = "".join(f"<th>{html_text(cell)}</th>" for cell in header)
    body = "".join("<tr>" + "".join(f"<td>{html_text(c)}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _no_lead(runs: Sequence[RunData]) -> str:
    return ""


def _ratio_lead(runs: Sequence[RunData]) -> str:
    return RATIO_LEAD


RATIO_LEAD = (
    "Table II's RJS and RDCS are the plain means of the per-seed ratios (t interval). A mean of ratios is "
    "pulled up by a few seeds with large ratios; beside it, the geometric mean (t interval on the log of the "
    "ratios, defined when every ratio is > 0) and the pooled ratio (sum of the steps with transfer over the "
    "sum without, over all seeds: the ratio of the mean curves, which agrees with JS and DCS; delta-method "
    "t interval). metrics.json names each interval's method."
)
SECTIONS: tuple[tuple[str, Callable[..., tuple[list[str], list[list[str]]]], Callable[..., str]], ...] = (
    (
        "Table II: ours (mean [95% CI] over seeds; RJS, RDCS: plain mean of per-seed ratios) beside the "
        "paper's (one run)",
        table_ii,
        _no_lead,
    ),
    (
        "The paper's one run against a 95% prediction interval for one run of ours (mean [PI])",
        paper_check_table,
        outside_summary,
    ),
    ("RJS and RDCS three ways: plain mean, geometric mean, pooled ratio", ratios_table, _ratio_lead),
    (
        "Mean steps per episode (first / last window) beside the levels the paper's values imply",
        levels_table,
        _no_lead,
    ),
    ("Taylor & Stone (2009) metrics, pooled ratios, capped episodes", literature_table, _no_lead),
    ("Set-up", setup_table, _no_lead),
)


def window_note(runs: Sequence[RunData]) -> str:
    """A warning when our metric window is not the paper's 100 episodes (``kcf reproduce --quick``: 50)."""
    other = windows(runs)
    if not other:
        return ""
    shown = ", ".join(str(w) for w in other)
    return (
        f"Window: these runs' metrics are over the first and last {shown} episodes (kcf reproduce --quick "
        f"uses 50); the paper's values are over its first and last {PAPER_WINDOW}. Jumpstarts and levels "
        "over a different window are different quantities (the columns say w=...): compare signs, not sizes."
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


DrawnFigures = dict[tuple[Path, str, int, float], Path]
"""Condition figures already drawn in this process: (run directory, title, window, confidence) -> its PNG."""


def write_figures(
    runs: Sequence[RunData],
    out: Path,
    on_write: Callable[[Path], None] | None = None,
    drawn: DrawnFigures | None = None,
) -> list[Path]:
    """One PNG per condition and the overview, each written atomically; returns the paths (overview last).
    The overview of one condition is a copy of its figure (the same figure, drawn once). With ``drawn``, a
    condition figure found there (the same run, title, window and confidence) is copied, not drawn again,
    and each one drawn is added (``kcf reproduce``: each condition's report, then the comparison)."""
    panels = []
    paths = []
    for run in runs:
        window, confidence = run.metrics["window"], run.metrics["confidence"]
        panel = CurvePanel(run.title, run.curves, smooth=window, confidence=confidence)
        panels.append(panel)
        path = out / "figures" / f"{run.figure_name}.png"
        key = (run.path.resolve(), run.title, window, confidence)
        earlier = drawn.get(key) if drawn is not None else None
        with _writing(path, on_write):
            paths.append(copy_figure(earlier, path) if earlier else save_panel(path, panel))
        if drawn is not None:
            drawn.setdefault(key, path)
    path = out / "figures" / f"{OVERVIEW}.png"
    with _writing(path, on_write):
        paths.append(save_overview(path, panels, drawn=paths[0] if len(paths) == 1 else None))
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
    "RJS/RDCS < 1 and JS/DCS > 0 mean transfer helped. The paper reports one run per condition, so its "
    "values are also set against a 95% t prediction interval for one run of ours (second table), which is "
    "wider than the interval of our mean by sqrt(n+1)."
)


def report_pages(runs: Sequence[RunData], figures: Sequence[str]) -> tuple[str, str]:
    """The Markdown and the HTML report; ``figures`` are the figures' paths relative to the report."""
    markdown = ["# kcf transfer report", "", INTRO, ""]
    body = [f"<h1>kcf transfer report</h1><p>{html.escape(INTRO)}</p>"]
    note = window_note(runs)
    if note:
        markdown += [f"**{note}**", ""]
        body.append(f"<p><strong>{html.escape(note)}</strong></p>")
    selected = any(run.selected for run in runs)
    chosen = [(selection.TITLE, selection.selection_table, _no_lead)] if selected else []
    for title, build, lead in (*SECTIONS, *chosen):
        header, rows = build(runs)
        text = lead(runs)
        markdown += [f"## {title}", "", *([text, ""] if text else []), markdown_table(header, rows), ""]
        body.append(f"<h2>{html.escape(title)}</h2>")
        body.append((f"<p>{html.escape(text)}</p>" if text else "") + html_table(header, rows))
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
    return "\n".join(markdown) + "\n", html_page("kcf report", body)


def html_page(title: str, body: Sequence[str]) -> str:
    """A whole HTML page: ``title`` (escaped here) and the ``body`` fragments (already escaped)."""
    style = "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 6px;font-size:13px}"
    page = f"<!doctype html><html><head><meta charset='utf-8'><title>{html_text(title)}</title>"
    return page + f"<style>{style}</style></head><body>" + "".join(body) + "</body></html>\n"


def write_report(
    loaded: Sequence[RunData],
    out: str | Path | None = None,
    *,
    on_write: Callable[[Path], None] | None = None,
    drawn: DrawnFigures | None = None,
) -> list[Path]:
    """Write ``report.md``, ``report.html`` and the figures for the given runs into ``out``.

    The runs are loaded beforehand (:func:`kcf.experiment.load_runs`); ``out`` defaults to
    :func:`default_report_dir`. ``on_write`` is told each path before its file is written (a run
    directory records it in its manifest); ``drawn``: see :func:`write_figures`. Returns the paths written.

    Raises:
        ConfigError: a file cannot be written (a read-only folder, a full disk); it names the file.
    """
    runs = tag_repeated_conditions(paper_order(loaded))
    out = Path(out) if out is not None else default_report_dir(runs)
    figures = write_figures(runs, out, on_write, drawn)
    markdown, page = report_pages(runs, [figure.relative_to(out).as_posix() for figure in figures])
    for name, text in (("report.md", markdown), ("report.html", page)):
        with _writing(out / name, on_write):
            atomic_write_text(out / name, text)
    return [out / "report.md", out / "report.html", *figures]
