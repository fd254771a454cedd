"""The text report of ``kcf validate``: in a file or a pipe, no IRI or path is broken across lines."""

from __future__ import annotations

from kcf.validate.findings import Finding, ValidationReport
from kcf.validate.formats import render_text

LONG_IRI = "<https://w3id.org/kcf/actions#hunter4_jump_front_right_then_wait_for_the_prey>"
FINDING = Finding(
    "KCF-ACTION-DISPLACEMENT",
    "error",
    "its displacement (1, 1) is not reflected in its classes: dx > 0 makes it an act:MoveRight, but no type "
    "of it is (or is below) act:MoveRight [displacement-needs-class.rq]",
    element=LONG_IRI,
    file="ontologies/robots/knight-hunters/actions.ttl",
    line=123,
)
REPORT = ValidationReport(findings=(FINDING,), checks_run=("KCF-ACTION-DISPLACEMENT",), files=("a.ttl",))


def test_without_a_terminal_each_finding_is_one_unbroken_line() -> None:
    text = render_text(REPORT, width=None)
    row = next(line for line in text.splitlines() if "KCF-ACTION-DISPLACEMENT" in line)
    for cell in (LONG_IRI, "ontologies/robots/knight-hunters/actions.ttl:123", FINDING.message):
        assert cell in row


def test_on_a_narrow_terminal_the_cells_fold_to_its_width() -> None:
    text = render_text(REPORT, width=100)
    assert max(len(line) for line in text.splitlines()) <= 100
    assert LONG_IRI not in text  # folded: a terminal this narrow cannot show it on one line
