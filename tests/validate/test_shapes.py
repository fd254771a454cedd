"""ontologies/shapes.ttl as ``kcf validate`` runs it (KCF-SHACL, :func:`kcf.validate.runner.run_shacl`): a
count or an index is an integer >= 0, typed ``xsd:nonNegativeInteger`` (as Protégé writes it) or a plain
Turtle integer (as the docs' recipe and a hand edit write it); a negative one is an error that names the
element, the property and the expected datatype and range.

Each case edits one value of a copy of the shipped ontologies; the shapes run on the asserted union, as
``kcf validate`` runs them (no reasoning, so these tests need neither a reasoner nor Java).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from kcf.paths import ONTOLOGY_DIR
from kcf.validate.loading import load_sources
from kcf.validate.runner import run_shacl

RADIUS = ('kcf:sightRadius "3"^^xsd:nonNegativeInteger ;\n    kcf:hasAction act:hunter2_', "agents.ttl")
INDEX = (
    'act:MoveFront ;\n    kcf:actionIndex "0"^^xsd:nonNegativeInteger ;\n    kcf:dx 0 ;\n    kcf:dy 1 ;\n'
    '    rdfs:label "hunter 1: move front',
    "actions.ttl",
)


def shacl_of(tmp_path: Path, edit: tuple[str, str], value: str) -> list:
    """The KCF-SHACL findings on a copy whose value in ``edit`` (text, file) is replaced by ``value``."""
    folder = Path(shutil.copytree(ONTOLOGY_DIR, tmp_path / "ontologies"))
    text, name = edit
    source = (folder / name).read_text(encoding="utf-8")
    assert source.count(text) == 1
    old_value = '"3"^^xsd:nonNegativeInteger' if edit is RADIUS else '"0"^^xsd:nonNegativeInteger'
    (folder / name).write_text(source.replace(text, text.replace(old_value, value)), encoding="utf-8")
    sources = load_sources([folder])
    return run_shacl(sources, sources.merged(), folder / "shapes.ttl", [], {})


@pytest.mark.parametrize("edit", [RADIUS, INDEX], ids=["sightRadius", "actionIndex"])
@pytest.mark.parametrize("value", ["2", '"2"^^xsd:nonNegativeInteger', '"2"^^xsd:integer'])
def test_a_non_negative_integer_plain_or_typed_passes(
    tmp_path: Path, edit: tuple[str, str], value: str
) -> None:
    assert shacl_of(tmp_path, edit, value) == []


@pytest.mark.parametrize(
    ("edit", "element", "prop"),
    [(RADIUS, "agt:hunter2", "kcf:sightRadius"), (INDEX, "act:hunter1_front", "kcf:actionIndex")],
    ids=["sightRadius", "actionIndex"],
)
@pytest.mark.parametrize(
    ("value", "found"),
    [
        ("-1", "xsd:integer"),
        ('"-1"^^xsd:integer', "xsd:integer"),
        ('"-1"^^xsd:nonNegativeInteger', "xsd:nonNegativeInteger"),  # ill-typed: no such value
    ],
    ids=["plain", "typed-integer", "ill-typed"],
)
def test_a_negative_integer_is_an_error_naming_the_element_and_the_expected_range(
    tmp_path: Path, edit: tuple[str, str], element: str, prop: str, value: str, found: str
) -> None:
    findings = shacl_of(tmp_path, edit, value)
    assert [(f.check, f.severity, f.element) for f in findings] == [("KCF-SHACL", "error", element)]
    (finding,) = findings
    lines = (ONTOLOGY_DIR / edit[1]).read_text(encoding="utf-8").splitlines()
    subject_line = next(n for n, line in enumerate(lines, 1) if line.startswith(f"{element} a "))
    assert (Path(finding.file).name, finding.line) == (edit[1], subject_line)  # where the element is written
    message = finding.message
    assert message.startswith(f"{prop}: one integer >= 0")
    assert "xsd:nonNegativeInteger" in message and f"(found '-1' of type {found})" in message
