"""``kcf roundtrip``, in-process through kcf.cli.main: on a file the OWL API has to complete, it lists the
statement the OWL API adds and exits 1 (the round trip itself is tested in tests/validate/test_protege.py)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from kcf.cli import main
from kcf.errors import ExitStatus
from kcf.paths import ONTOLOGY_DIR
from tests import NEEDS_OWL_API

pytestmark = [NEEDS_OWL_API, pytest.mark.slow]  # a JVM run of the OWL API


def test_roundtrip_command_lists_the_declaration_the_owl_api_adds(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # kcf:dx loses its owl:DatatypeProperty type: the OWL API (and so Protégé) guesses it from the
    # xsd:integer range and writes the declaration back: one statement added, in core.ttl only.
    folder = tmp_path / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, folder)
    core = folder / "core.ttl"
    declared = "kcf:dx a owl:DatatypeProperty, owl:FunctionalProperty ;"
    assert declared in core.read_text(encoding="utf-8")
    core.write_text(core.read_text(encoding="utf-8").replace(declared, "kcf:dx a owl:FunctionalProperty ;"))
    status = main(["roundtrip", "--ontologies", str(folder), "--out", str(tmp_path / "out")])
    assert status == ExitStatus.VIOLATIONS
    lines = capsys.readouterr().out.splitlines()
    assert lines[-1].endswith("some statements changed")
    kept = sorted(line.split(" ->")[0] for line in lines if line.endswith("all kept"))
    assert kept == ["actions.ttl", "agents.ttl", "kcf.ttl", "states.ttl"]
    at = lines.index(next(line for line in lines if line.startswith("core.ttl ->")))
    assert lines[at].endswith(": 0 lost, 1 added")
    assert lines[at + 1] == (
        "  + <https://w3id.org/kcf/core#dx> <http://www.w3.org/1999/02/22-rdf-syntax-ns#type> "
        "<http://www.w3.org/2002/07/owl#DatatypeProperty>"
    )


def test_a_folder_saved_as_rdfxml_works_in_kcf_agents_and_kcf_validate(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Issue 9 §1, as reported: `kcf roundtrip --out D --format rdfxml` (Protégé's default format, `.owl`
    names, no kcf.ttl) and then `kcf agents --ontologies D` failed with "kcf.ttl: ontology file not found".
    The root now comes from the catalog: the agent types are the shipped ones, and D validates."""
    import json

    saved = tmp_path / "saved"
    assert main(["roundtrip", "--out", str(saved), "--format", "rdfxml"]) == ExitStatus.OK
    assert (saved / "kcf.owl").is_file() and not list(saved.glob("*.ttl"))
    capsys.readouterr()
    assert main(["agents", "--ontologies", str(saved), "--json", "--no-cache"]) == ExitStatus.OK
    captured = capsys.readouterr()
    assert [agent["name"] for agent in json.loads(captured.out)] == ["hunter1", "hunter2", "hunter3", "prey"]
    assert "note:" not in captured.err  # .owl names holding RDF/XML: nothing to note
    argv = ["validate", str(saved), "--reasoner", "owlrl", "--skip", "KCF-DL-PROFILE", "--format", "json"]
    assert main(argv) == ExitStatus.OK
