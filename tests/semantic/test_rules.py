"""The rules of meaning: edits that parse, reason and pass the OWL 2 DL profile, yet would give wrong or
meaningless mappings, are refused by the loader (``kcf resolve``, ``kcf run``) and reported by ``kcf
validate``, through one rule function (:func:`kcf.semantic.rules.run_rule`) over the check queries marked
``# enforce: load``.

Each case edits one thing in a copy of the shipped ontologies; the expected check, element and message were
written from what the edit means. The loader side costs a parse (the rules run before reasoning); the
validate side runs once over a copy holding every edit (owlrl, no JVM).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from rdflib import Literal, Namespace
from rdflib.namespace import RDF

from kcf.errors import OntologyError
from kcf.semantic.oitm import load_knowledge_base
from kcf.semantic.rules import enforced_rules, query_header
from tests.semantic.conftest import edit_turtle

ACT = Namespace("https://w3id.org/kcf/actions#")
ST = Namespace("https://w3id.org/kcf/states#")
KCF = Namespace("https://w3id.org/kcf/core#")

#: case -> (file, triples removed, triples added, check, element, words of the message)
EDITS = {
    "third-hunter-slot-typed-as-prey": (
        "states.ttl",
        [(ST.s3v1_third_hunter, RDF.type, ST.CooperativeAgentCoordinates)],
        [(ST.s3v1_third_hunter, RDF.type, ST.PreyCoordinates)],
        "KCF-SLOT-KIND",
        "s3v1_third_hunter",
        ['kcf:slotKind "hunter" needs a type that is (or is below) st:CooperativeAgentCoordinates'],
    ),
    "diagonal-typed-only-move-front": (
        "actions.ttl",
        [(ACT.hunter2_upper_right, RDF.type, ACT.MoveFrontRight)],
        [(ACT.hunter2_upper_right, RDF.type, ACT.MoveFront)],
        "KCF-ACTION-DISPLACEMENT",
        "hunter2_upper_right",
        ["(1, 1)", "dx > 0 makes it an act:MoveRight"],
    ),
    "stop-typed-move": (
        "actions.ttl",
        [(ACT.hunter1_stop, RDF.type, ACT.Stay)],
        [(ACT.hunter1_stop, RDF.type, ACT.Move)],
        "KCF-ACTION-DISPLACEMENT",
        "hunter1_stop",
        ["act:Move needs a nonzero displacement", "a (0, 0) displacement makes it an act:Stay"],
    ),
    "zero-displacement-under-move": (
        "actions.ttl",
        [(ACT.prey_front, KCF.dy, None)],
        [(ACT.prey_front, KCF.dy, Literal(0))],
        "KCF-ACTION-DISPLACEMENT",
        "prey_front",
        ["act:MoveFront needs dy > 0", "act:Move needs a nonzero displacement"],
    ),
    "nonzero-displacement-under-stay": (
        "actions.ttl",
        [(ACT.hunter3_stop, KCF.dx, None)],
        [(ACT.hunter3_stop, KCF.dx, Literal(1))],
        "KCF-ACTION-DISPLACEMENT",
        "hunter3_stop",
        ["act:Stay needs dx = 0 and dy = 0", "dx > 0 makes it an act:MoveRight"],
    ),
    "misspelt-type": (
        "actions.ttl",
        [(ACT.hunter1_right, RDF.type, ACT.MoveRight)],
        [(ACT.hunter1_right, RDF.type, ACT.MoveRigth)],
        "KCF-UNDECLARED-CLASS",
        "hunter1_right",
        ["is typed MoveRigth, which no ontology declares as a class"],
    ),
    "misspelt-second-type": (  # typed right, plus a typo: only the undeclared class is wrong
        "actions.ttl",
        [],
        [(ACT.hunter3_long_right, RDF.type, ACT.MoveFrnt)],
        "KCF-UNDECLARED-CLASS",
        "hunter3_long_right",
        ["is typed MoveFrnt"],
    ),
}


def apply_edit(directory: Path, case: str) -> None:
    file, removed, added, *_ = EDITS[case]
    edit_turtle(directory / file, add=added, remove=removed)


def test_the_enforced_rules_are_the_check_queries_that_say_so() -> None:
    names = {path.stem for path in enforced_rules()}
    assert {
        "element-without-class",
        "displacement-contradicts-class",
        "displacement-needs-class",
        "slot-kind-contradicts-class",
        "undeclared-class",
    } <= names
    assert "missing-comment" not in names  # a warning about documentation, not about meaning
    # a class outside the hierarchy is refused by kcf validate, but loads (a warning, no transfer for the row)
    assert "action-without-class" not in names and "slot-without-state-class" not in names
    for path in enforced_rules():
        assert query_header(path.read_text(encoding="utf-8"))["severity"] == "error", path.name


@pytest.mark.parametrize("case", list(EDITS))
def test_the_loader_refuses_the_edit_naming_the_element(copy: Path, case: str) -> None:
    file, _, _, check, element, words = EDITS[case]
    apply_edit(copy, case)
    with pytest.raises(OntologyError) as caught:
        load_knowledge_base(copy)
    error = caught.value
    assert error.element == element and error.file == str((copy / file).resolve()), str(error)
    assert f"[{check}]" in error.message
    for word in words:
        assert word in error.message, error.message


@pytest.mark.slow  # one validation (owlrl, SHACL, the checks) of a copy holding every edit
def test_validate_reports_every_edit_with_the_same_rule(copy: Path) -> None:
    from kcf.validate import validate

    for case in EDITS:
        apply_edit(copy, case)
    report = validate([copy], reasoner="owlrl", skip=("KCF-DL-PROFILE",))
    for case, (file, _, _, check, element, words) in EDITS.items():
        found = [
            finding
            for finding in report.findings
            if finding.check == check and finding.element in (f"act:{element}", f"st:{element}")
        ]
        assert found, (case, [f.message for f in report.findings])
        assert all(Path(finding.file or "").name == file for finding in found), case
        for word in words:
            assert any(word in finding.message for finding in found), (case, word, found)
    assert report.exit_code() == 1
