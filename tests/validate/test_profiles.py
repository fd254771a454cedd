"""``kcf validate --profile EL|QL|RL|DL`` (the OWL API profile check) and ``--profile-file`` (a severity
profile, as ROBOT ``report --profile``)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from kcf.cli import main
from kcf.errors import KcfError
from kcf.paths import ONTOLOGY_DIR
from kcf.validate import validate
from kcf.validate.severity import read_profile_file

LICENSE_DECLARATION = re.compile(r"dcterms:license a owl:AnnotationProperty ;\n.*?\.\n\n", re.S)


@pytest.mark.slow  # the OWL API in a JVM
def test_ql_profile_and_an_undeclared_annotation_property(tmp_path: Path) -> None:
    """OWL 2 QL has no intersection on the left of an equivalence: each defined diagonal class is a
    KCF-OWL-PROFILE finding at its line; the DL check still runs, and an ontology annotation by an undeclared
    property (which made the OWL API throw) is a KCF-DL-PROFILE finding, not a crash."""
    folder = tmp_path / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, folder)
    core = folder / "core.ttl"
    core.write_text(LICENSE_DECLARATION.sub("", core.read_text(encoding="utf-8"), count=1), encoding="utf-8")
    report = validate([folder], reasoner="owlrl", owl_profile="QL")
    assert {"KCF-DL-PROFILE", "KCF-OWL-PROFILE"} <= set(report.checks_run)
    dl = [f for f in report.findings if f.check == "KCF-DL-PROFILE"]
    assert dl and all("OWL 2 DL: use of undeclared annotation property" in f.message for f in dl)
    assert {f.iri for f in dl} == {"http://purl.org/dc/terms/license"}
    ql = [f for f in report.findings if f.check == "KCF-OWL-PROFILE"]
    (diagonal,) = [f for f in ql if "EquivalentClasses(act:MoveFrontRight ObjectIntersectionOf" in f.message]
    assert diagonal.message.startswith("OWL 2 QL: use of non sub class expression")
    lines = (folder / "actions.ttl").read_text(encoding="utf-8").splitlines()
    # the OWL API names the first class of the intersection
    assert (diagonal.element, Path(diagonal.file).name) == ("act:MoveFront", "actions.ttl")
    assert lines[diagonal.line - 1] == "act:MoveFront a owl:Class ;"
    assert any(f.message.endswith("FunctionalDataProperty(kcf:dx)") for f in ql)  # QL has no functional data


@pytest.mark.slow  # the OWL API in a JVM
def test_the_shipped_ontologies_are_in_owl2_rl(capsys: pytest.CaptureFixture[str]) -> None:
    """kcf's mappings are closed by OWL RL: the shipped ontologies are in its profile (it ran, no finding)."""
    argv = ["validate", str(ONTOLOGY_DIR), "--reasoner", "owlrl", "--profile", "RL", "--format", "json"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert '"KCF-OWL-PROFILE"' in out and '"check": "KCF-OWL-PROFILE"' not in out


@pytest.mark.slow  # the OWL API in a JVM
def test_el_profile_reports_a_union_that_dl_allows(tmp_path: Path) -> None:
    """OWL 2 EL has no union: a class defined as "right or left" is a KCF-OWL-PROFILE error under
    ``--profile EL``, while the copy is in OWL 2 DL (no KCF-DL-PROFILE finding)."""
    folder = tmp_path / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, folder)
    with (folder / "actions.ttl").open("a", encoding="utf-8") as actions:
        actions.write(
            "\nact:Sideways a owl:Class ;\n"
            "    owl:equivalentClass [ a owl:Class ; owl:unionOf ( act:MoveRight act:MoveLeft ) ] ;\n"
            '    rdfs:label "sideways"@en ;\n'
            '    rdfs:comment "A move to the right or to the left."@en .\n'
        )
    report = validate([folder], reasoner="owlrl", owl_profile="EL")
    assert "KCF-OWL-PROFILE" in report.checks_run
    assert [f for f in report.findings if f.check == "KCF-DL-PROFILE"] == []
    (union,) = [f for f in report.findings if f.check == "KCF-OWL-PROFILE"]
    assert union.severity == "error" and union.message.startswith("OWL 2 EL: use of illegal class expression")
    assert "EquivalentClasses(act:Sideways ObjectUnionOf(" in union.message
    assert Path(union.file).name == "actions.ttl"


def test_unknown_profile_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", "--profile", "FULL"]) == 2
    assert "invalid choice: 'FULL'" in capsys.readouterr().err


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "profile.txt"
    path.write_text(text, encoding="utf-8")
    return path


def test_profile_file_is_read_with_comments_and_any_case(tmp_path: Path) -> None:
    path = write(tmp_path, "# kcf's waivers\n\nKCF-COMMENT info   # reviewed by hand\nkcf-whitespace ERROR\n")
    assert read_profile_file(path) == {"KCF-COMMENT": "info", "KCF-WHITESPACE": "error"}


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("KCF-COMMENT info\nKCF-LABEL\n", 2, "expected 'CHECK-ID SEVERITY'"),
        ("KCF-COMENT info\n", 1, "unknown check 'KCF-COMENT' (did you mean KCF-COMMENT?)"),
        ("\nKCF-LABEL fatal\n", 2, "unknown severity 'fatal' for KCF-LABEL"),
        ("KCF-LABEL skip\n# x\nKCF-LABEL info\n", 3, "KCF-LABEL is given twice (first on line 1)"),
        ("KCF-LABEL warning extra\n", 1, "expected 'CHECK-ID SEVERITY'"),
    ],
)
def test_bad_profile_line_names_file_and_line(tmp_path: Path, text: str, line: int, words: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(KcfError) as error:
        read_profile_file(path)
    assert (error.value.file, error.value.line) == (str(path), line) and words in str(error.value)


def test_bad_profile_file_exits_2_before_parsing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write(tmp_path, "KCF-NOPE warning\n")
    assert main(["validate", str(ONTOLOGY_DIR), "--profile-file", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}:1:" in err and "unknown check 'KCF-NOPE'" in err and "Traceback" not in err
    assert main(["validate", str(ONTOLOGY_DIR), "--profile-file", str(tmp_path / "missing.txt")]) == 2
    assert "cannot read the profile file" in capsys.readouterr().err
