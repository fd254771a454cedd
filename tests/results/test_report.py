"""The comparison report: Table II layout with the paper's values, levels, figures, HTML."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kcf.errors import ConfigError
from kcf.experiment import load_runs
from kcf.results.plots import seed_band
from kcf.results.report import implied_levels, write_report

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_implied_levels_follow_from_the_papers_values() -> None:
    # Self-transfer: JS 297.16, RJS 0.20 -> without = 297.16 / 0.8 = 371.45, with = 0.2 * 371.45 = 74.29;
    # DCS 42.84, RDCS 0.64 -> without = 42.84 / 0.36 = 119.0, with = 0.64 * 119 = 76.16
    levels = implied_levels({"JS": 297.16, "RJS": 0.20, "DCS": 42.84, "RDCS": 0.64})
    assert levels == {
        "early_without": 371.45,
        "early_with": 74.29,
        "asymptotic_without": 119.0,
        "asymptotic_with": 76.16,
    }


@pytest.fixture(scope="module")
def two_run_report(finished_runs: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    """The report of both finished runs, named in the order they were written (not Table II's), drawn once
    for the tests that read it: its folder and the paths :func:`write_report` returned."""
    out = tmp_path_factory.mktemp("two-run-report")
    both = [finished_runs / "different_state_space", finished_runs / "self_transfer"]
    return out, write_report(load_runs(both), out)


@pytest.mark.slow  # the report's figures
def test_report_has_table_ii_with_the_papers_values_beside_ours(finished_runs: Path, two_run_report) -> None:
    out, written = two_run_report
    text = (out / "report.md").read_text()
    assert written[0] == out / "report.md"
    # the fixture's window is 10 episodes, not the paper's 100: every column says which window it is over
    header = "| Experiment | JS (ours, w=10) | JS (paper, w=100) | RJS (ours, w=10) | RJS (paper, w=100) |"
    assert header in text
    rows = [
        line
        for line in text.splitlines()
        if line.startswith("| Self-transfer") or line.startswith("| Different state space")
    ]
    table_ii_rows = rows[:2]
    assert table_ii_rows[0].startswith("| Self-transfer")  # Table II's order, whatever the argument order
    assert (
        "| 297.16 |" in table_ii_rows[0] and "| 0.20 |" in table_ii_rows[0] and "| 0.64 |" in table_ii_rows[0]
    )
    assert "| 4433.01 |" in table_ii_rows[1] and "| 1095.25 |" in table_ii_rows[1]
    ours = json.loads((finished_runs / "self_transfer" / "metrics.json").read_text())["self_transfer"]
    js = ours["JS"]
    if js["n"] >= 3:
        assert f"| {js['mean']:.1f} [{js['ci_low']:.1f}, {js['ci_high']:.1f}] |" in table_ii_rows[0]
    else:  # two seeds: a t interval 12.7 spreads wide says nothing (tests/hostile/test_newcomer.py)
        assert f"| {js['mean']:.1f} (n={js['n']}, no interval) |" in table_ii_rows[0]
    assert "| 371 |" in text  # the paper's implied first-100 level without transfer (self-transfer)
    assert "first and last 10 episodes" in text and "its first and last 100" in text  # the window note


@pytest.mark.slow  # the report's figures
def test_report_writes_readable_figures_and_html(finished_runs: Path, two_run_report) -> None:
    out, _ = two_run_report
    # the folder holding both runs names the same runs as naming each: the report of either is this one
    both = [finished_runs / "different_state_space", finished_runs / "self_transfer"]
    named = sorted(run.path for run in load_runs(both))
    assert sorted(run.path for run in load_runs([finished_runs])) == named
    for name in ("self_transfer", "different_state_space", "overview"):
        data = (out / "figures" / f"{name}.png").read_bytes()
        assert data.startswith(PNG_SIGNATURE) and len(data) > 10_000
    page = (out / "report.html").read_text()
    assert page.count("<table>") == 6 and 'src="figures/overview.png"' in page
    assert '<a href="figures/self_transfer.png">Self-transfer</a>' in page  # each condition's own figure
    assert "![overview](figures/overview.png)" in (out / "report.md").read_text()


@pytest.mark.slow  # the finished runs (learning runs)
def test_unfinished_and_foreign_directories_are_clear_errors(finished_runs: Path, tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="not a run directory"):
        write_report(load_runs([tmp_path]))
    unfinished = tmp_path / "half"
    unfinished.mkdir()
    (unfinished / "run.json").write_text("{}")
    with pytest.raises(ConfigError, match="no metrics.json") as caught:
        write_report(load_runs([unfinished]))
    assert "--resume" in (caught.value.hint or "")


def test_curves_are_arithmetic_means_with_the_spread_of_the_seeds() -> None:
    curves = np.array([[10, 10, 10], [20, 20, 20], [1000, 1000, 1000]])
    centre, low, high = seed_band(curves, smooth=1)
    assert centre == pytest.approx([343.33333] * 3)  # (10 + 20 + 1000) / 3: the level Table II averages
    assert low == pytest.approx([15.0] * 3) and high == pytest.approx([510.0] * 3)  # 25th, 75th percentile


@pytest.mark.slow  # the report's figures
def test_two_runs_of_one_condition_keep_their_own_rows_and_figures(
    finished_runs: Path, tmp_path: Path
) -> None:
    import shutil

    # e.g. the same condition under two presets: runs/reproduce-text/self_transfer, .../calibrated/...
    for preset in ("text", "calibrated"):
        shutil.copytree(finished_runs / "self_transfer", tmp_path / f"reproduce-{preset}" / "self_transfer")
    pair = [
        tmp_path / "reproduce-text" / "self_transfer",
        tmp_path / "reproduce-calibrated" / "self_transfer",
    ]
    written = write_report(load_runs(pair), tmp_path / "out")
    text = (tmp_path / "out" / "report.md").read_text()
    assert "| Self-transfer [reproduce-text] |" in text and "| Self-transfer [reproduce-calibrated] |" in text
    figures = sorted(p.name for p in written if p.suffix == ".png")
    assert figures == [
        "overview.png",
        "self_transfer-reproduce-calibrated.png",
        "self_transfer-reproduce-text.png",
    ]


@pytest.mark.slow  # the report's figures
def test_a_run_named_twice_is_reported_once(finished_runs: Path, tmp_path: Path) -> None:
    write_report(load_runs([finished_runs / "self_transfer", finished_runs / "self_transfer"]), tmp_path)
    text = (tmp_path / "report.md").read_text()
    assert text.count("| Self-transfer |") == 6  # once in each of the six tables


@pytest.mark.slow  # the finished runs (learning runs)
@pytest.mark.parametrize(
    ("damage", "expected"),
    [
        (lambda run: (run / "metrics.json").write_text("{broken"), "cannot read the run's results"),
        (lambda run: (run / "config.yaml").unlink(), "cannot read the run's results"),
        (lambda run: (run / "metrics.json").write_text('{"x": {}}'), "not what kcf run writes"),
        (
            lambda run: (run / "seeds" / "with_transfer-1.npz").unlink(),
            "with_transfer result of seed 1 is missing",
        ),
    ],
)
def test_a_damaged_run_directory_is_a_clear_error(
    finished_runs: Path, tmp_path: Path, damage, expected
) -> None:
    import shutil

    run = tmp_path / "self_transfer"
    shutil.copytree(finished_runs / "self_transfer", run)
    damage(run)
    with pytest.raises(ConfigError, match=expected) as caught:
        write_report(load_runs([run]), tmp_path / "out")
    assert "--resume" in (caught.value.hint or "")


@pytest.mark.slow  # a finished run
def test_metrics_json_names_every_intervals_method_and_keeps_the_older_keys(finished_runs: Path) -> None:
    metrics = json.loads((finished_runs / "self_transfer" / "metrics.json").read_text())["self_transfer"]
    estimates = {
        name: entry for name, entry in metrics.items() if isinstance(entry, dict) and "mean" in entry
    }
    assert {"JS", "RJS", "RJS_geometric", "RJS_pooled", "RDCS_geometric", "RDCS_pooled"} <= set(estimates)
    for name, entry in estimates.items():
        assert {"mean", "ci_low", "ci_high", "per_seed", "n"} <= set(entry), name  # what older readers read
        assert entry["interval"].endswith(" 95%"), name
    assert metrics["JS"]["interval"] == "t mean 95%" and metrics["JS"]["prediction"] == "t prediction 95%"
    assert metrics["RDCS_geometric"]["interval"] == "log-t geometric 95%"
    assert metrics["RJS_pooled"]["interval"] == "delta-method pooled 95%"
    assert metrics["RJS_pooled"]["mean"] == pytest.approx(metrics["pooled"]["RJS"])  # the older key agrees
