"""The CI gate agrees with the runner: ``kcf validate`` applies the strict experiment schema of ``kcf run``.

Issue 13, section 5. ``kcf validate`` passed experiment files that ``kcf run`` refused (a misspelled
``windw:`` exited 0 in validate and 2 in ``kcf run --dry-run``). Now every schema error is a KCF-EXPERIMENT
finding with the file and line ``kcf run`` names, from the same schema (:mod:`kcf.config.schema`); a YAML
document with a key given twice, or nested too deeply, is a finding too, never a traceback.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from kcf.cli import main
from kcf.config.schema import load_experiment
from kcf.errors import ConfigError
from kcf.paths import EXPERIMENT_DIR, ONTOLOGY_DIR

SHIPPED = (EXPERIMENT_DIR / "self_transfer.yaml").read_text(encoding="utf-8")


@pytest.fixture(autouse=True)
def _share_the_session_knowledge(shared_kb_loader):
    """The mapping check of the files that pass resolves on the session's knowledge base."""
    return shared_kb_loader


def project(tmp_path: Path, text: str = SHIPPED, source: str | None = None) -> Path:
    """``tmp_path/experiments/exp.yaml`` holding ``text`` (the shipped ontologies), beside a copy of the
    shipped source task (or ``source``); returns the experiment's path."""
    folder = tmp_path / "experiments"
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(EXPERIMENT_DIR / "source_2v1.yaml", folder / "source_2v1.yaml")
    if source is not None:
        (folder / "source_2v1.yaml").write_text(source, encoding="utf-8")
    path = folder / "exp.yaml"
    path.write_text(text.replace("ontology: ../ontologies", f"ontology: {ONTOLOGY_DIR}"), encoding="utf-8")
    return path


def validate(capsys: pytest.CaptureFixture[str], *paths: Path) -> tuple[int, list[dict]]:
    status = main(["validate", *map(str, paths), "--format", "json"])
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return status, json.loads(captured.out)["findings"]


def dry_run(capsys: pytest.CaptureFixture[str], path: Path) -> tuple[int, str]:
    status = main(["run", "--dry-run", str(path)])
    return status, capsys.readouterr().err


def test_a_misspelt_key_fails_validate_with_its_file_line_and_near_match(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.chdir(tmp_path)
    path = project(tmp_path, SHIPPED.replace("window:", "windw:"))
    status, findings = validate(capsys, Path("experiments"))
    assert status == 1
    (finding,) = [f for f in findings if f["check"] == "KCF-EXPERIMENT"]
    assert (finding["file"], finding["line"], finding["element"]) == ("experiments/exp.yaml", 17, "windw")
    assert finding["message"] == "unknown key; did you mean 'window'?"
    assert dry_run(capsys, path) == (
        2,
        f"kcf run: error: {path}:17: windw: unknown key; did you mean 'window'?\n",
    )


BREAKAGES = {  # one fault each, in the experiment (or, for "source ...", in its source-task file)
    "misspelt key": ("window:", "windw:"),
    "no episodes": ("episodes: 10000", "episodes: 0"),
    "seed twice": ("seeds: 20", "seeds: [1, 1]"),
    "target out of range": ("{target: 1, source: 1}", "{target: 2, source: 1}"),
    "tau too large": ("tau: 0.5}", "tau: 1.5}"),
    "tau schedule typo": ("tau: 0.5}", "tau: {schedule: linear, start: 0.9, ende: 0.0, episodes: 10}}"),
    "game typo": ("preset: closest-levels", "preset: closest-levels\n  step_capp: 5"),
    "unknown preset": ("preset: closest-levels", "preset: closest"),
    "window too long": ("episodes: 10000", "episodes: 50"),
    "name is ..": ("name: self_transfer", "name: '..'"),
    "no source file": ("source: source_2v1.yaml", "source: missing.yaml"),
    "source typo": ("hunters: [hunter1, hunter2]\nprey", "huntrs: [hunter1, hunter2]\nprey"),
}


@pytest.mark.parametrize("fault", sorted(BREAKAGES))
def test_validate_fails_exactly_where_run_fails(tmp_path: Path, capsys, fault: str) -> None:
    """One schema: for each fault, `kcf run` refuses the file (exit 2) and `kcf validate` reports a finding
    at the same file and line (exit 1)."""
    old, new = BREAKAGES[fault]
    shipped_source = (EXPERIMENT_DIR / "source_2v1.yaml").read_text(encoding="utf-8")
    if fault.startswith("source"):
        assert old in shipped_source
        path = project(tmp_path, source=shipped_source.replace(old, new))
    else:
        assert old in SHIPPED
        path = project(tmp_path, SHIPPED.replace(old, new))
    with pytest.raises(ConfigError) as refused:
        load_experiment(path)
    assert dry_run(capsys, path)[0] == 2
    status, findings = validate(capsys, path)
    assert status == 1
    where = {(str(Path(f["file"]).resolve()), f["line"]) for f in findings if f["check"] == "KCF-EXPERIMENT"}
    assert (str(Path(refused.value.file).resolve()), refused.value.line) in where


def test_a_file_run_accepts_passes_validate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = project(tmp_path)
    load_experiment(path)
    status, findings = validate(capsys, path)
    assert status == 0 and findings == []


def test_the_shipped_experiments_pass_the_schema(capsys: pytest.CaptureFixture[str]) -> None:
    status, findings = validate(capsys, EXPERIMENT_DIR)
    assert status == 0 and [f for f in findings if f["check"] == "KCF-EXPERIMENT"] == []


def test_every_schema_error_of_a_file_is_a_finding(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (
        SHIPPED.replace("window:", "windw:")
        .replace("seeds: 20", "sedes: 20")
        .replace("episodes: 10000", "episodes: -1")
    )
    status, findings = validate(capsys, project(tmp_path, text))
    found = sorted((f["line"], f["element"]) for f in findings if f["check"] == "KCF-EXPERIMENT")
    assert status == 1 and found == [(15, "episodes"), (16, "sedes"), (17, "windw")]
    assert not [f for f in findings if f["check"] == "KCF-MAPPING-GAP"]  # its consequences are not repeated


def test_a_source_task_file_is_checked_once(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The source file is read through the experiment and on its own (it is under experiments/): one
    finding, at the source file's line."""
    source = (EXPERIMENT_DIR / "source_2v1.yaml").read_text(encoding="utf-8").replace("hunters:", "huntrs:")
    path = project(tmp_path, source=source)
    status, findings = validate(capsys, path.parent)
    (finding,) = [f for f in findings if f["check"] == "KCF-EXPERIMENT"]
    assert status == 1 and finding["file"].endswith("source_2v1.yaml") and finding["element"] == "huntrs"
    line = source.splitlines().index(next(row for row in source.splitlines() if row.startswith("huntrs"))) + 1
    assert finding["line"] == line and "did you mean 'hunters'?" in finding["message"]


def test_a_file_named_on_the_command_line_is_an_experiment(tmp_path: Path, capsys) -> None:
    path = tmp_path / "mine.yaml"  # not under experiments/
    path.write_text(project(tmp_path, SHIPPED.replace("seeds:", "seed:")).read_text(), encoding="utf-8")
    (tmp_path / "source_2v1.yaml").write_text((EXPERIMENT_DIR / "source_2v1.yaml").read_text())
    status, findings = validate(capsys, path)
    assert status == 1 and [(f["element"], f["line"]) for f in findings] == [("seed", 16)]


def test_a_key_given_twice_is_a_finding_naming_both_lines(tmp_path: Path, capsys) -> None:
    path = project(tmp_path, SHIPPED + "episodes: 7\n")
    status, findings = validate(capsys, path)
    (finding,) = findings
    assert status == 1 and finding["check"] == "KCF-SYNTAX" and finding["line"] == 23
    assert "key 'episodes' is given twice, at lines 15 and 23" in finding["message"]


NESTED = "".join(f"{' ' * level}k:\n" for level in range(1, 1000)) + " " * 1000 + "k: 1\n"


def test_deep_nesting_in_an_experiment_or_its_source_is_a_finding(tmp_path: Path, capsys) -> None:
    path = project(tmp_path, SHIPPED + "description:\n" + NESTED)
    status, findings = validate(capsys, path)
    assert status == 1 and [f["check"] for f in findings] == ["KCF-SYNTAX"]
    assert "nested too deeply" in findings[0]["message"]
    nested_source = (EXPERIMENT_DIR / "source_2v1.yaml").read_text() + "description:\n" + NESTED
    path = project(tmp_path / "b", source=nested_source)
    status, findings = validate(capsys, path)  # only the experiment is named: its source is read through it
    assert status == 1 and [f["check"] for f in findings] == ["KCF-EXPERIMENT"]
    assert "nested too deeply" in findings[0]["message"]
