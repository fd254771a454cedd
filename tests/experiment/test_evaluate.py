"""``kcf.experiment.evaluate``: variants as sweep points, their ranking, the mapping entries that differ."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kcf.errors import ConfigError
from kcf.experiment.evaluate import (
    evaluate_html,
    evaluate_markdown,
    mapping_differences,
    paired_difference,
    ranking,
    variant_points,
)
from kcf.paths import EXPERIMENT_DIR, ONTOLOGY_DIR

SELF = EXPERIMENT_DIR / "self_transfer.yaml"


def plan_with(tmp_path: Path, name: str, upper_right: list[str]) -> Path:
    """A run folder whose plan.json maps hunter2's upper right to ``upper_right``."""
    actions = [
        {"target": "hunter2_upper_right", "sources": upper_right},
        {"target": "hunter2_stop", "sources": ["hunter1_stop"]},
    ]
    mapping = {"target_agent": "hunter2", "source_agent": "hunter1", "actions": actions, "slots": []}
    folder = tmp_path / name
    folder.mkdir()
    (folder / "plan.json").write_text(json.dumps({"directions": [{"mapping": mapping}]}))
    return folder


def test_the_differing_entries_name_each_variant_and_its_sources(tmp_path: Path):
    paths = [
        plan_with(tmp_path, "a", ["hunter1_front", "hunter1_right"]),
        plan_with(tmp_path, "b", ["hunter1_front"]),
        plan_with(tmp_path, "c", []),
    ]
    assert mapping_differences(["shipped", "flat", "bare"], paths) == [
        "hunter2 <- hunter1, hunter2_upper_right: shipped maps it to {hunter1_front, hunter1_right}; "
        "flat maps it to {hunter1_front}; bare leaves it unmapped"
    ]
    assert mapping_differences(["shipped", "again"], paths[:1] * 2) == []


def metrics(tmp_path: Path, name: str, js: float, total: float) -> Path:
    folder = tmp_path / name
    folder.mkdir()
    estimate = {"mean": js, "ci_low": js - 1, "ci_high": js + 1}
    entry = {m: estimate for m in ("JS", "RJS", "DCS", "RDCS")}
    entry["total_steps_ratio"] = {"mean": total, "ci_low": total - 0.1, "ci_high": total + 0.1}
    (folder / "metrics.json").write_text(json.dumps({"x": {**entry, "seeds": [0, 1, 2], "confidence": 0.95}}))
    return folder


def test_variants_are_ranked_by_jumpstart_then_total_steps(tmp_path: Path):
    copy = tmp_path / "copy"
    copy.mkdir()
    points = variant_points(SELF, [ONTOLOGY_DIR, copy, ONTOLOGY_DIR], ["episodes=300"])
    assert [p.label for p in points] == ["00-ontologies-0", "01-copy-1", "02-ontologies-2"]
    assert points[1].loaded.config.ontology == copy.resolve()
    figures = [("m0", 5.0, 0.9), ("m1", 9.0, 0.95), ("m2", 5.0, 0.8)]
    paths = [metrics(tmp_path, *figure) for figure in figures]
    rows = ranking(points, paths)
    assert [row["variant"] for row in rows] == ["copy-1", "ontologies-2", "ontologies-0"]
    assert rows[0]["JS_vs_first"] is None  # these metrics.json hold no per-seed values


def test_the_paired_difference_is_taken_seed_by_seed():
    """Two variants whose seeds spread widely but differ by exactly 2 on every seed: the paired interval is
    [2, 2], where the two intervals of the means overlap."""
    difference = paired_difference([12.0, 2.0, 32.0], [10.0, 0.0, 30.0], 0.95)
    assert difference == {"JS_vs_first": 2.0, "JS_vs_first_low": 2.0, "JS_vs_first_high": 2.0}
    assert paired_difference([1.0], [1.0, 2.0], 0.95)["JS_vs_first"] is None


@pytest.mark.parametrize(
    ("variants", "message"), [(["one"], "two or more"), (["a-missing-folder", "b"], "no ontology folder")]
)
def test_variants_need_two_existing_folders(tmp_path: Path, variants, message):
    with pytest.raises(ConfigError, match=message):
        variant_points(SELF, [tmp_path / v for v in variants], [])


def test_the_html_page_escapes_names_and_entries_and_keeps_the_intervals():
    row = {"variant": "<script>x</script>", "seeds": 3}
    for metric in ("JS", "total_steps_ratio", "RJS", "DCS", "RDCS", "JS_vs_first"):
        row |= {metric: 1.5, f"{metric}_low": 0.5, f"{metric}_high": 2.5}
    page = evaluate_html("a&b", [row], ["hunter2 <- hunter1, x: <b>maps</b> it to {front}"])
    assert "<script>" not in page and "&lt;script&gt;x&lt;/script&gt;" in page
    assert "<title>Ontology designs ranked by transfer: a&amp;b</title>" in page
    assert "<li>hunter2 &lt;- hunter1, x: &lt;b&gt;maps&lt;/b&gt; it to {front}</li>" in page
    assert "<td>1.5 [0.5, 2.5]</td>" in page and "<th>total_steps_ratio</th>" in page
    assert "No mapping entry differs" in evaluate_html("n", [row], [])
    markdown = evaluate_markdown("n", [row], ["a <b> entry"])
    assert "&lt;script&gt;" in markdown and "- a &lt;b&gt; entry" in markdown
