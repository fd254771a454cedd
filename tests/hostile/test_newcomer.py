"""Newcomer paper cuts (issue 13, section 7): what a new user meets in the first hour.

- The README tour (and docs/experiments.md's) runs in order on a fresh clone: every command line parses as
  written, and every run ``kcf report`` reads is made by an earlier line.
- README and docs are self-contained: no link out of the clone (``../shared/CALIBRATION.md``), every
  relative link names a file (and a heading) that exists, "reading A" is explained in docs/calibration.md.
- A two-seed report shows no t interval (12.7 times the spread: ``4520.4 [-12963.5, 22004.2]`` steps) but
  ``n=2, no interval``; from three seeds on, the interval of a metric that cannot be negative is clipped at 0.
- One name and one scale for how specific a meeting class is: ``level`` (``kcf resolve``); ``kcf query``
  shows no ``specificity`` of another scale.
- ``--bind source=agt:hunter1`` binds ``?sourceAgent`` (as ``source=hunter1`` does); a typo names the near
  match and the query's variables.
"""

from __future__ import annotations

import csv
import io
import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from kcf.cli import build_parser, main
from kcf.results.metrics import MetricOptions, condition_metrics
from kcf.results.report import RunData, levels_table, literature_table, table_ii

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def tour(path: Path, opening: str) -> list[str]:
    """The ``kcf`` lines of the first fenced code block after the line starting with ``opening``."""
    text = path.read_text(encoding="utf-8")
    block = re.search(r"```(?:bash|sh)\n(.*?)```", text[text.index(opening) :], re.DOTALL)
    assert block is not None
    return [line.split("  #")[0].strip() for line in block.group(1).splitlines() if line.startswith("kcf ")]


def made_by(words: list[str]) -> list[str]:
    """The run directories a ``kcf run`` / ``kcf reproduce`` line writes."""
    options = dict(zip(words, words[1:], strict=False))
    if words[1] == "run" and "--dry-run" not in words:
        from kcf.config.schema import load_experiment

        return [options.get("--out") or f"runs/{load_experiment(ROOT / words[2]).config.name}"]
    if words[1] == "reproduce":
        return [
            options.get("--out") or "runs/reproduce-closest-levels" + ("-quick" if "--quick" in words else "")
        ]
    return []


TOURS = {
    "README": (ROOT / "README.md", "After `bash scripts/setup.sh`"),
    "docs/experiments.md": (ROOT / "docs" / "experiments.md", "# Transfer experiments"),
}


@pytest.mark.parametrize("name", sorted(TOURS))
def test_every_tour_command_parses_and_reads_only_what_an_earlier_one_made(name: str) -> None:
    lines = tour(*TOURS[name])
    assert len(lines) >= 5
    made: list[str] = []
    for line in lines:
        assert "[" not in line and "|" not in line, f"not a command as written: {line}"
        words = shlex.split(line)
        build_parser().parse_args(words[1:])  # every option exists (argparse exits on an unknown one)
        if words[1] == "report":
            runs = [word for word in words[2:] if not word.startswith("-")]
            assert set(runs) <= set(made), (
                f"{line}: {sorted(set(runs) - set(made))} is made by no earlier line"
            )
        made += made_by(words)


LINK = re.compile(r"\]\(([^)\s]+)\)")


def anchors(markdown: Path) -> set[str]:
    """The GitHub anchors of a Markdown file's headings."""
    headings = re.findall(r"^#+ (.*)$", markdown.read_text(encoding="utf-8"), re.MULTILINE)
    return {re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-") for heading in headings}


@pytest.mark.parametrize("page", DOCS, ids=lambda path: path.name)
def test_the_docs_link_only_to_what_a_clone_holds(page: Path) -> None:
    text = page.read_text(encoding="utf-8")
    assert "../shared" not in text and "CALIBRATION" not in text
    for target in LINK.findall(text):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue
        file, _, anchor = target.partition("#")
        resolved = (page.parent / file).resolve()
        assert resolved.exists(), f"{page.name}: link to {target}: no such file"
        if anchor and resolved.suffix == ".md":
            assert anchor in anchors(resolved), f"{page.name}: link to {target}: no such heading"


def test_reading_a_is_explained_in_docs_calibration() -> None:
    calibration = (ROOT / "docs" / "calibration.md").read_text(encoding="utf-8")
    assert "the-first-probe-readings-a-and-b" in anchors(ROOT / "docs" / "calibration.md")
    for reading in ("| **A**: 4-neighbourhood capture", "| **B**: 8-neighbourhood capture"):
        assert reading in calibration
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "reading A" in readme and "docs/calibration.md#the-first-probe-readings-a-and-b" in readme


# --- intervals over two seeds -------------------------------------------------------------------------------


def run_of(seeds: int) -> RunData:
    """A run whose per-seed steps vary by orders of magnitude (as 3 vs. 1 does), over ``seeds`` seeds."""
    generator = np.random.default_rng(7)
    curves = {
        arm: [generator.integers(1, 20_000, size=40) * (1 + 9 * (seed % 2)) for seed in range(seeds)]
        for arm in ("with", "without")
    }
    metrics: dict = {
        name: estimate.to_json()
        for name, estimate in condition_metrics(curves["with"], curves["without"], MetricOptions(10)).items()
    }
    metrics |= {"capped": {"with_transfer": [0], "without_transfer": [0]}, "threshold_steps": 1.0}
    metrics |= {"pooled": {"RJS": 1.0, "RDCS": 1.0}, "paper_row": None}
    return RunData(Path("runs/x"), "x", metrics, {})


def cells(run: RunData) -> list[str]:
    return [cell for build in (table_ii, levels_table, literature_table) for cell in build([run])[1][0][1:]]


def test_two_seeds_show_no_t_interval() -> None:
    run = run_of(2)
    assert run.metrics["early_with"]["ci_low"] < 0  # what the table showed: steps below zero
    shown = [cell for cell in cells(run) if "n=2" in cell]
    assert len(shown) >= 9 and all(
        cell.endswith("(n=2, no interval)") or "no interval" in cell for cell in shown
    )
    assert not any("[" in cell for cell in cells(run))


def test_from_three_seeds_a_non_negative_interval_is_clipped_at_zero() -> None:
    from kcf.results.metrics import MIN_SEEDS_FOR_INTERVAL

    assert MIN_SEEDS_FOR_INTERVAL == 3
    run = run_of(3)
    assert run.metrics["early_with"]["ci_low"] < 0
    bounded = [cell for cell in levels_table([run])[1][0][1::2]]  # every level: steps, never negative
    assert all(re.search(r"\[0\.0, ", cell) or not cell.split("[")[1].startswith("-") for cell in bounded)
    assert not any("[-" in cell for cell in bounded)
    js = table_ii([run])[1][0][1]
    assert "[" in js  # JS is a difference: its interval may be negative and is shown as computed


def test_the_report_says_why_two_seeds_show_no_interval() -> None:
    from kcf.results.report import INTRO

    assert "n=2, no interval" in INTRO and "clipped at 0" in INTRO


# --- one name and one scale: level --------------------------------------------------------------------------


def test_kcf_query_shows_no_second_scale(capsys: pytest.CaptureFixture[str], shared_kb_loader) -> None:
    for query in ("action_mapping", "state_mapping"):
        bind = (
            ["source=hunter2", "target=hunter3"]
            if query == "action_mapping"
            else ["source=2v1", "target=3v1"]
        )
        assert main(["query", query, "--bind", bind[0], "--bind", bind[1], "--csv"]) == 0
        header = next(csv.reader(io.StringIO(capsys.readouterr().out)))
        assert "specificity" not in header and "meetClass" in header
    for page in [*DOCS, *sorted((ROOT / "queries").glob("*.rq"))]:
        assert "specificity" not in page.read_text(encoding="utf-8").lower(), page.name


def test_kcf_resolve_names_the_level_of_a_defined_class(
    capsys: pytest.CaptureFixture[str], shared_kb_loader
) -> None:
    """hunter 2's lower right meets hunter 3's at act:MoveBackRight: level 4 (below MoveBack and MoveRight,
    level 3), the scale of the README's level table; the query's count would say 5."""
    assert main(["resolve", "--source", "hunter2", "--target", "hunter3", "--json"]) == 0
    import json

    rows = json.loads(capsys.readouterr().out)["action_matches"]
    row = next(r for r in rows if r["target"] == "hunter3_lower_right")
    assert row["meet_classes"] == ["MoveBackRight"] and row["level"] == 4


# --- --bind names -------------------------------------------------------------------------------------------


def test_bind_source_to_an_agent_curie_binds_the_source_agent(capsys, shared_kb_loader) -> None:
    status = main(
        ["query", "action_mapping", "--bind", "source=agt:hunter1", "--bind", "target=agt:hunter2", "--csv"]
    )
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert status == 0 and {(r["sourceAgent"], r["targetAgent"]) for r in rows} == {
        ("agt:hunter1", "agt:hunter2")
    }


@pytest.mark.parametrize(
    ("bind", "says"),
    [
        (
            "sorce=hunter1",
            "the query has no variable ?sorce and none starts with it (did you mean ?sourceAgent",
        ),
        ("SourceAgent=hunter1", "did you mean ?sourceAgent"),
        ("source=act:hunter1_front", "?sourceAgent or ?sourceAction all start with it: name one in full"),
    ],
)
def test_a_bind_name_that_fits_no_single_variable_names_the_near_match(capsys, shared_kb_loader, bind, says):
    assert main(["query", "action_mapping", "--bind", bind]) == 2
    err = capsys.readouterr().err
    assert (
        says in err
        and "it selects ?sourceAgent, ?targetAgent, ?targetAction, ?sourceAction, ?meetClass" in err
    )
    assert "several variables start with" not in err and "Traceback" not in err
