"""benchmarks/calibrate.py's pieces (no learning here): the levels read from metrics.json, the 16 ratios
against hand-written numbers, one JSON line per recorded point, and the recorded search staying readable."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from kcf.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent
RUNS = ROOT / "benchmarks" / "calibration_runs.jsonl"
_spec = importlib.util.spec_from_file_location("calibrate", ROOT / "benchmarks" / "calibrate.py")
assert _spec is not None and _spec.loader is not None
calibrate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(calibrate)


def _estimate(*per_seed: float) -> dict:
    return {"mean": sum(per_seed) / len(per_seed), "per_seed": list(per_seed)}


def _metrics(scale: float) -> dict:
    """metrics.json entries of the four conditions whose every level is ``scale`` x the paper's (2 seeds:
    one at 0.5 x that, one at 1.5 x, so that the mean is exact)."""
    found = {}
    for condition in calibrate.CONDITIONS:
        paper = calibrate.paper_levels(condition)
        entry = {
            "seeds": [3, 4],
            "episodes": 10_000,
            "capped": {"with_transfer": [0, 1], "without_transfer": [0, 0]},
        }
        for place, key in calibrate.LEVEL_KEYS.items():
            entry[key] = _estimate(0.5 * scale * paper[place], 1.5 * scale * paper[place])
        found[condition] = entry
    return found


def test_paper_levels_follow_table_ii():
    # hand-computed from Table II: heterogeneous JS 3059.12, RJS 0.28 -> 3059.12 / 0.72 = 4248.78, x 0.28
    levels = calibrate.paper_levels("hetero")
    assert levels[("without", "first")] == pytest.approx(4248.78, abs=0.01)
    assert levels[("with", "first")] == pytest.approx(1189.66, abs=0.01)
    # DCS 602.67, RDCS 0.51 -> 602.67 / 0.49 = 1229.94; x 0.51 = 627.27
    assert levels[("without", "last")] == pytest.approx(1229.94, abs=0.01)
    assert levels[("with", "last")] == pytest.approx(627.27, abs=0.01)


def test_levels_are_read_per_seed_from_metrics():
    per_seed = calibrate.seed_levels(_metrics(1.0))
    assert len(per_seed) == 2
    first, last = per_seed[1]["self/without"]["levels"]
    assert first == pytest.approx(1.5 * 371.45) and last == pytest.approx(1.5 * 119.0)
    assert per_seed[1]["state/with"]["capped"] == 1 and per_seed[0]["state/with"]["capped"] == 0


def test_sixteen_ratios_and_the_worst_against_hand_written_numbers():
    per_seed = calibrate.seed_levels(_metrics(2.0))
    per_seed[0]["hetero/without"]["levels"][1] = 0.0  # hetero last-100 w/o: (0 + 1.5*2*1229.94)/2 = 1.5x
    rows, worst = calibrate.summarise(per_seed, episodes=10_000)
    assert len(rows) == 16 and all(row["scored"] for row in rows)
    ratios = {(row["condition"], row["arm"], row["window"]): row["ratio"] for row in rows}
    assert ratios[("self", "with", "first")] == pytest.approx(2.0)
    assert ratios[("hetero", "without", "last")] == pytest.approx(1.5)
    assert worst == pytest.approx(2.0)
    assert calibrate.spread(rows) == pytest.approx(((15 * 1.0 + 0.585**2) / 16) ** 0.5, abs=1e-3)
    assert {row["arm"]: row["capped"] for row in rows} == {"with": 1, "without": 0}  # seed 4's one


def test_a_short_run_scores_only_the_first_100_levels():
    per_seed = calibrate.seed_levels(_metrics(1.0))
    for seed in per_seed:
        seed["action/with"]["levels"][1] *= 10  # a last-100 level far off: not scored at 100 episodes
    rows, worst = calibrate.summarise(per_seed, episodes=100)
    assert [row["scored"] for row in rows] == [True, False] * 8
    assert worst == pytest.approx(1.0)


def test_a_point_is_one_json_line_that_the_table_reads(tmp_path):
    out = tmp_path / "runs.jsonl"
    per_seed = calibrate.seed_levels(_metrics(0.5))
    rows, worst = calibrate.summarise(per_seed, episodes=10_000)
    for name in ("first point", "second\npoint | x"):
        record = {"stage": "full", "candidate": name, "episodes": 10_000, "seeds": [3, 4], "worst": worst,
                  "rows": rows, "per_seed": per_seed}  # fmt: skip
        calibrate.record_line(out, record)
    lines = out.read_text(encoding="utf-8").splitlines()
    assert len(lines) == 2 and json.loads(lines[1])["candidate"] == "second\npoint | x"
    table = calibrate.markdown_table([out]).splitlines()
    assert len(table) == 4 and "| first point | full | 10000, 3,4 |" in table[2]
    assert table[3].startswith("| second point \\| x | full |")  # one line, its pipe escaped
    assert "| 93→39 / 30→32 |" in table[2]  # action: half of 187→78 first, 61→64 last (rounded)
    assert table[2].endswith("| 2.00 | 1.00 | 0/16 |")


def test_every_recorded_point_stays_readable(tmp_path):
    lines = RUNS.read_text(encoding="utf-8").splitlines()
    table = calibrate.markdown_table([RUNS]).splitlines()
    assert len(table) == len(lines) + 2
    bad = tmp_path / "bad.jsonl"
    bad.write_text(lines[0] + "\n{not json\n", encoding="utf-8")
    with pytest.raises(SystemExit, match="bad.jsonl:2: not a calibration record"):
        calibrate.markdown_table([bad])


def test_a_finished_reproduce_folder_is_scored_and_recorded(tmp_path, capsys):
    folder, out = tmp_path / "reproduce-x", tmp_path / "runs.jsonl"
    for condition, entry in _metrics(1.0).items():
        (folder / calibrate.CONDITIONS[condition]).mkdir(parents=True)
        text = json.dumps({calibrate.CONDITIONS[condition]: {**entry, "game_preset": "x"}})
        (folder / calibrate.CONDITIONS[condition] / "metrics.json").write_text(text, encoding="utf-8")
    assert calibrate.main(["--score", str(folder), "--out", str(out)]) == 0
    assert "16 of 16 levels within 1.5x" in capsys.readouterr().out
    (record,) = [json.loads(line) for line in out.read_text(encoding="utf-8").splitlines()]
    assert record["stage"] == "reproduce" and record["candidate"] == "x (kcf reproduce)"
    assert record["worst"] == pytest.approx(1.0) and record["seeds"] == [3, 4]
    (folder / "heterogeneous" / "metrics.json").unlink()
    with pytest.raises(SystemExit, match="heterogeneous/metrics.json: no metrics.json of a finished run"):
        calibrate.main(["--score", str(folder)])


def test_a_search_point_is_the_four_experiments_with_the_overrides():
    groups = calibrate.search_points(["episodes=100", "learning.q0=0.1"], ["learning.alpha=0.05,0.2"])
    assert [label for label, _ in groups] == [
        "closest-levels learning.q0=0.1 learning.alpha=0.05",
        "closest-levels learning.q0=0.1 learning.alpha=0.2",
    ]
    label, points = groups[1]
    assert list(points) == list(calibrate.CONDITIONS)
    configs = [point.loaded.config for point in points.values()]
    assert [c.name for c in configs] == list(calibrate.CONDITIONS.values())  # the names: kcf run's seeds
    assert {(c.learning.alpha, c.learning.q0, c.episodes) for c in configs} == {(0.2, 0.1, 100)}
    with pytest.raises(ConfigError, match="learning.alfa .*did you mean 'alpha'"):
        calibrate.search_points(["learning.alfa=0.2"], [])
