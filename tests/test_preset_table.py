"""scripts/preset_table.py: the preset × condition × metric table read from runs' metrics.json."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("preset_table", ROOT / "scripts" / "preset_table.py")
assert _spec is not None and _spec.loader is not None
preset_table = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(preset_table)


def _run(folder: Path, condition: str, preset: str, js: float) -> None:
    """A finished run directory whose every metric is ``js`` [js - 1, js + 1] over 20 seeds."""
    folder.mkdir(parents=True)
    (folder / "config.yaml").write_text(f"name: {condition}\n", encoding="utf-8")
    estimate = {"mean": js, "ci_low": js - 1, "ci_high": js + 1, "pi_low": js - 2, "pi_high": js + 2, "n": 20}
    entry = {key: estimate for key in preset_table.COLUMNS}
    entry |= {"seeds": list(range(20)), "paper_row": condition, "game_preset": preset}
    (folder / "metrics.json").write_text(json.dumps({condition: entry}), encoding="utf-8")


@pytest.mark.slow  # ~1.5 s: kcf.results.report (its markdown_table) imports matplotlib
def test_one_row_per_condition_and_metric_one_column_per_preset(tmp_path, capsys):
    _run(tmp_path / "a" / "heterogeneous", "heterogeneous", "closest-levels", 3000.0)
    _run(tmp_path / "a" / "self_transfer", "self_transfer", "closest-levels", 297.0)
    _run(tmp_path / "b" / "self_transfer", "self_transfer", "text", 0.5)
    (tmp_path / "b" / "heterogeneous").mkdir()
    (tmp_path / "b" / "heterogeneous" / "config.yaml").write_text("name: heterogeneous\n", encoding="utf-8")
    assert preset_table.main([str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    captured = capsys.readouterr()
    assert "b/heterogeneous: no metrics.json (unfinished run), skipped" in captured.err
    lines = captured.out.splitlines()
    assert "| Condition | metric | paper (one run) | closest-levels | text |" in lines
    assert "| Self-transfer | JS | 297.16 | 297.0 [296.0, 298.0] | 0.5 [-0.5, 1.5] |" in lines
    assert "| Self-transfer | first w/o | 371 | 297.0 [296.0, 298.0] | 0.5 [0.0, 1.5] |" in lines
    assert "| Heterogeneous | RJS | 0.28 | 3000.00 [2999.00, 3001.00] | – |" in lines
    assert lines.index(
        "| Self-transfer | JS | 297.16 | 297.0 [296.0, 298.0] | 0.5 [-0.5, 1.5] |"
    ) < lines.index("| Heterogeneous | RJS | 0.28 | 3000.00 [2999.00, 3001.00] | – |")  # Table II's order
    assert any(line.startswith("- text: ") and "of 4 paper values lie outside" in line for line in lines)


def test_no_finished_run_is_an_error(tmp_path, capsys):
    assert preset_table.main([str(tmp_path / "missing")]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert preset_table.main([str(tmp_path)]) == 2
    assert "no finished run found" in capsys.readouterr().err
