"""The broken-ontology corpus of ``kcf validate`` (tests/data/broken/*/expected.json, by glob, no filter)
and the shipped project passing clean.

Each case folder is a small copy of the shipped ontologies (and, where the fault needs them, queries or
experiments) with ONE fault; its expected.json was written by hand from what the fault means: the check that
must fire, the element and file it must name (the line where the fault was introduced, when given), the exact
set of checks that report errors (so a fault does not also trip unrelated checks) and the exit status.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kcf.cli import main
from kcf.paths import PROJECT_ROOT
from tests import TEST_DATA

BROKEN = TEST_DATA / "broken"
CASES = sorted(path.parent for path in BROKEN.glob("*/expected.json"))


def run_validate(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, dict]:
    status = main(["validate", *argv, "--format", "json"])
    captured = capsys.readouterr()
    return status, json.loads(captured.out)


def case_runs() -> list:
    runs = []
    for case in CASES:
        expected = json.loads((case / "expected.json").read_text(encoding="utf-8"))
        runs += [(case, reasoner) for reasoner in expected.get("reasoners", ["hermit"])]
    return runs


def test_every_case_folder_has_an_expected_file() -> None:
    folders = sorted(path for path in BROKEN.iterdir() if path.is_dir())
    assert folders == CASES
    assert len(CASES) >= 12


def matches(finding: dict, wanted: dict) -> bool:
    for key in ("check", "element", "file", "line", "severity"):
        if key in wanted and finding[key] != wanted[key]:
            return False
    if any(text not in finding["message"] for text in wanted.get("message_mentions", [])):
        return False
    explanation = " ".join(finding["explanation"])
    return all(text in explanation for text in wanted.get("explanation_mentions", []))


@pytest.mark.slow  # a validation of a copy of the project each (HermiT and the OWL API in JVMs, mostly)
@pytest.mark.parametrize(
    ("case", "reasoner"), case_runs(), ids=lambda v: v.name if isinstance(v, Path) else v
)
def test_broken_case(
    case: Path, reasoner: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    expected = json.loads((case / "expected.json").read_text(encoding="utf-8"))
    monkeypatch.chdir(case)
    status, report = run_validate(capsys, ".", "--reasoner", reasoner)
    findings = report["findings"]
    assert status == expected["exit"], findings
    assert {f["check"] for f in findings if f["severity"] == "error"} == set(expected["errors"]), findings
    for wanted in expected["findings"]:
        assert any(matches(f, wanted) for f in findings), (wanted, findings)


@pytest.mark.slow  # HermiT and the OWL API profile check: JVM runs
@pytest.mark.usefixtures("shared_kb_loader")  # the experiments' mapping check loads the shipped ontologies
def test_shipped_project_passes_clean(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(PROJECT_ROOT)
    status, report = run_validate(capsys)
    assert status == 0
    assert [f for f in report["findings"] if f["severity"] in ("error", "warning")] == []
    every_check = {
        "KCF-SYNTAX",
        "KCF-IMPORT",
        "KCF-DL-PROFILE",
        "KCF-INCONSISTENT",
        "KCF-UNSAT",
        "KCF-ACTION-CLASS",
        "KCF-ACTION-DISPLACEMENT",
        "KCF-AGENT-ACTIONS",
        "KCF-SLOTS",
        "KCF-CYCLE",
        "KCF-LABEL",
        "KCF-MAPPING-GAP",
        "KCF-SHACL",
        "KCF-USER-CHECK",
    }
    assert every_check <= set(report["checks_run"])
    assert report["skipped"] == {}


@pytest.mark.slow  # a validation of the shipped ontologies
def test_shipped_ontologies_pass_with_owlrl(capsys: pytest.CaptureFixture[str]) -> None:
    status, report = run_validate(capsys, str(PROJECT_ROOT / "ontologies"), "--reasoner", "owlrl")
    assert status == 0
    assert report["counts"]["error"] == 0


@pytest.mark.slow  # HermiT and the OWL API profile check: JVM runs
def test_ontologies_saved_as_rdfxml_are_checked_and_located(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """Protégé can save RDF/XML (.owl): the same checks run, and a finding points into the .owl file."""
    from rdflib import RDFS, Graph, URIRef

    target = tmp_path / "ontologies"
    target.mkdir()
    for name in ("core", "actions", "states", "agents", "kcf"):
        graph = Graph().parse(PROJECT_ROOT / "ontologies" / f"{name}.ttl")
        graph.remove((URIRef("https://w3id.org/kcf/actions#hunter2_stop"), RDFS.label, None))
        graph.serialize(target / f"{name}.owl", format="xml")
    catalog = (PROJECT_ROOT / "ontologies" / "catalog-v001.xml").read_text(encoding="utf-8")
    (target / "catalog-v001.xml").write_text(catalog.replace('.ttl"', '.owl"'), encoding="utf-8")
    rows = (target / "actions.owl").read_text(encoding="utf-8").splitlines()
    defined_at = next(
        n for n, row in enumerate(rows, 1) if 'rdf:about="https://w3id.org/kcf/actions#hunter2_stop"' in row
    )
    monkeypatch.chdir(tmp_path)
    status, report = run_validate(capsys, "ontologies")
    assert status == 1
    assert [(f["check"], f["element"], f["file"], f["line"]) for f in report["findings"]] == [
        ("KCF-LABEL", "act:hunter2_stop", "ontologies/actions.owl", defined_at)
    ]
    assert "KCF-DL-PROFILE" in report["checks_run"] and "KCF-UNSAT" in report["checks_run"]
