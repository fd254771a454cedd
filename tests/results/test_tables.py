"""The report's tables: the paper's one run against our prediction intervals, ratios three ways, the window.

Estimates are written by hand as metrics.json has them, so each expectation follows from the numbers shown.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kcf.results.metrics import MetricOptions, condition_metrics
from kcf.results.report import window_note
from kcf.results.rundata import RunData
from kcf.results.tables import levels_table, outside_summary, paper_check_table, ratios_table, table_ii


def estimate(mean: float, ci: tuple[float, float], pi: tuple[float, float], n: int = 20) -> dict:
    return {"mean": mean, "ci_low": ci[0], "ci_high": ci[1], "pi_low": pi[0], "pi_high": pi[1], "n": n}


def self_transfer(window: int = 100, n: int = 20) -> RunData:
    # The paper's self-transfer row: JS 297.16, RJS 0.20, DCS 42.84, RDCS 0.64.
    metrics = {
        "paper_row": "self_transfer",
        "window": window,
        "JS": estimate(199.0, (186.9, 211.1), (143.6, 254.4), n),  # paper above both
        "RJS": estimate(0.21, (0.18, 0.24), (0.07, 0.35), n),  # paper inside both
        "DCS": estimate(13.3, (3.1, 23.4), (-33.2, 59.8), n),  # above the CI, inside the PI
        "RDCS": estimate(0.86, (0.70, 1.02), (0.13, 1.59), n),  # below the CI, inside the PI
    }
    for key in ("early_with", "early_without", "asymptotic_with", "asymptotic_without"):
        metrics[key] = estimate(50.0, (40.0, 60.0), (10.0, 90.0), n)
    return RunData(Path("runs/self_transfer"), "self_transfer", metrics, {})


def test_the_papers_one_run_is_compared_with_our_prediction_interval() -> None:
    header, rows = paper_check_table([self_transfer()])
    assert header[1:3] == ["JS one run (ours)", "JS (paper)"]
    assert rows[0] == [
        "Self-transfer",
        "199.0 [143.6, 254.4]",
        "297.16 (above)",
        "0.21 [0.07, 0.35]",
        "0.20 (inside)",
        "13.3 [-33.2, 59.8]",
        "42.84 (inside)",
        "0.86 [0.13, 1.59]",
        "0.64 (inside)",
    ]


def test_the_outside_counts_are_given_both_ways() -> None:
    assert outside_summary([self_transfer()]) == (
        "1 of 4 paper values lie outside a 95% prediction interval for one run of ours (1 above, 0 below); "
        "3 of 4 paper values lie outside the 95% CI of our mean (2 above, 1 below)."
    )


def test_two_seeds_are_not_counted_against_the_paper() -> None:
    run = self_transfer(n=2)
    assert "No paper value is compared" in outside_summary([run])
    assert paper_check_table([run])[1][0][1] == "199.0 (n=2, no interval)"


def test_a_window_other_than_the_papers_is_said_beside_the_papers_values() -> None:
    quick = self_transfer(window=50)
    header = table_ii([quick])[0]
    assert header[1:3] == ["JS (ours, w=50)", "JS (paper, w=100)"]
    assert levels_table([quick])[0][1:3] == ["first w/o (w=50)", "paper, w=100"]
    assert paper_check_table([quick])[0][2] == "JS (paper, w=100)"
    note = window_note([quick])
    assert "first and last 50 episodes" in note and "its first and last 100" in note


def test_the_papers_window_needs_no_note() -> None:
    full = self_transfer(window=100)
    assert table_ii([full])[0][1:3] == ["JS (ours)", "JS (paper)"]
    assert window_note([full]) == ""


def test_ratios_are_shown_as_plain_geometric_and_pooled() -> None:
    # seed 1: RJS 1/2, seed 2: 9/2, seed 3: 2/2 -> plain 2.0, geometric (0.5 * 4.5 * 1)^(1/3) = 1.31,
    # pooled 12/6 = 2.0
    with_curves = [[1, 1, 5], [9, 9, 5], [2, 2, 5]]
    without_curves = [[2, 2, 5], [2, 2, 5], [2, 2, 5]]
    metrics = {
        name: value.to_json()
        for name, value in condition_metrics(with_curves, without_curves, MetricOptions(window=1)).items()
    }
    run = RunData(Path("runs/x"), "x", metrics, {})
    header, rows = ratios_table([run])
    assert header == [
        "Experiment",
        "RJS mean",
        "RJS geometric",
        "RJS pooled",
        "RDCS mean",
        "RDCS geometric",
        "RDCS pooled",
    ]
    assert (
        rows[0][1].startswith("2.00 [")
        and rows[0][2].startswith("1.31 [")
        and rows[0][3].startswith("2.00 [")
    )
    assert rows[0][4:7] == ["1.00 [1.00, 1.00]", "1.00 [1.00, 1.00]", "1.00 [1.00, 1.00]"]


def test_a_run_from_an_older_kcf_or_an_undefined_geometric_mean_reads_as_a_dash() -> None:
    old = self_transfer()
    old.metrics["RDCS_geometric"] = {
        "mean": None,
        "ci_low": None,
        "ci_high": None,
        "n": 20,
        "note": "undefined: a per-seed ratio is <= 0 or infinite",
    }
    row = ratios_table([old])[1][0]
    assert row[2:4] == ["–", "–"]  # RJS_geometric, RJS_pooled: not in an older run's metrics.json
    assert row[5] == "– (undefined: a per-seed ratio is <= 0 or infinite)"


def test_the_prediction_interval_of_a_real_estimate_reaches_the_table() -> None:
    generator = np.random.default_rng(5)
    with_curves = generator.integers(40, 80, size=(5, 20)).tolist()
    without_curves = generator.integers(100, 300, size=(5, 20)).tolist()
    metrics = {
        name: value.to_json()
        for name, value in condition_metrics(with_curves, without_curves, MetricOptions(window=4)).items()
    }
    run = RunData(Path("runs/self_transfer"), "self_transfer", metrics | {"paper_row": "self_transfer"}, {})
    js = metrics["JS"]
    cell = paper_check_table([run])[1][0][1]
    assert cell == f"{js['mean']:.1f} [{js['pi_low']:.1f}, {js['pi_high']:.1f}]"
    assert js["pi_high"] - js["mean"] > 2 * (js["ci_high"] - js["mean"])  # one run scatters more than a mean
