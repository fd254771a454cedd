"""The ROBOT-report-class checks of ``kcf validate`` (issue 9, section 3): duplicate and multiple labels,
whitespace in annotations, ontology metadata, references to deprecated entities, classes inferred equivalent.

One copy of the shipped ontologies holds one fault per check, each put on a line of its own by a text edit (so
the line numbers below are the ones the edit wrote); it is validated once (OWL RL, no JVM). Each test asserts
its check names the element, the file and the line, and that no fault trips another check.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from kcf.paths import ONTOLOGY_DIR, PROJECT_ROOT, QUERY_DIR
from kcf.validate import validate

pytestmark = pytest.mark.slow  # each test validates an edited copy of the ontologies (the module's fixture)

#: file -> (text replaced, replacement) in the copy
EDITS = {
    "actions.ttl": [
        # KCF-DUPLICATE-LABEL: hunter 1's stop gets the label of hunter 2's
        ('rdfs:label "hunter 1: stop"@en ;', 'rdfs:label "hunter 2: stop"@en ;'),
        # KCF-MULTIPLE-LABELS: a second English label on act:Stay
        ('    rdfs:label "stay"@en ;\n', '    rdfs:label "stay"@en ;\n    rdfs:label "stop"@en ;\n'),
        # KCF-WHITESPACE: a trailing space in act:Move's comment
        ("any action that changes the agent's cell.\"@en", "any action that changes the agent's cell. \"@en"),
        # KCF-DEPRECATED-REFERENCE: act:MoveFrontLeft deprecated, hunter 2's upper-left move still typed by it
        (
            '    rdfs:label "move front-left"@en ;\n',
            '    rdfs:label "move front-left"@en ;\n    owl:deprecated true ;\n',
        ),
        # KCF-INFERRED-EQUIVALENT: a class meant as "front or front-right" below act:MoveFront; its union
        # holds act:MoveFront itself, so act:MoveFront is below it too: the two collapse into one
        (
            "act:MoveBack a owl:Class ;\n",
            "act:Advance a owl:Class ;\n"
            "    rdfs:subClassOf act:MoveFront ;\n"
            "    owl:equivalentClass [ a owl:Class ; owl:unionOf ( act:MoveFront act:MoveFrontRight ) ] ;\n"
            '    rdfs:label "advance"@en ;\n'
            '    rdfs:comment "A frontward move, straight or to the right."@en .\n\n'
            "act:MoveBack a owl:Class ;\n",
        ),
    ],
    # KCF-DOMAIN-RANGE: a new object property with a domain and no range (kcf's own eight are waived)
    "core.ttl": [
        (
            "kcf:hasAction a owl:ObjectProperty ;\n",
            "kcf:follows a owl:ObjectProperty ;\n"
            "    rdfs:domain kcf:AgentType ;\n"
            '    rdfs:label "follows"@en ;\n'
            '    rdfs:comment "An agent type that follows another."@en .\n\n'
            "kcf:hasAction a owl:ObjectProperty ;\n",
        )
    ],
    # KCF-ONTOLOGY-METADATA: the state ontology loses its license
    "states.ttl": [("    dcterms:license <https://spdx.org/licenses/MIT> ;\n", "")],
}


def line_of(path: Path, text: str) -> int:
    return next(n for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1) if text in line)


@pytest.fixture(scope="module")
def edited(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    folder = tmp_path_factory.mktemp("report-checks") / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, folder)
    for name, edits in EDITS.items():
        path = folder / name
        text = path.read_text(encoding="utf-8")
        for old, new in edits:
            assert text.count(old) == 1, old
            text = text.replace(old, new)
        path.write_text(text, encoding="utf-8")
    return folder, validate([folder], reasoner="owlrl", skip=["KCF-DL-PROFILE"])


def only(report, check: str) -> list:
    return [f for f in report.findings if f.check == check]


def test_no_fault_trips_another_check(edited) -> None:
    _, report = edited
    assert {f.check for f in report.findings} == {
        "KCF-DUPLICATE-LABEL",
        "KCF-MULTIPLE-LABELS",
        "KCF-WHITESPACE",
        "KCF-ONTOLOGY-METADATA",
        "KCF-DEPRECATED-REFERENCE",
        "KCF-INFERRED-EQUIVALENT",
        "KCF-DOMAIN-RANGE",
    }


def test_duplicate_label_names_both_entities(edited) -> None:
    folder, report = edited
    found = {f.element: f for f in only(report, "KCF-DUPLICATE-LABEL")}
    assert set(found) == {"act:hunter1_stop", "act:hunter2_stop"}
    first = found["act:hunter1_stop"]
    assert first.severity == "error" and '"hunter 2: stop"' in first.message
    assert "of hunter2_stop" in first.message
    assert Path(first.file).name == "actions.ttl"
    assert first.line == line_of(folder / "actions.ttl", "act:hunter1_stop a")


def test_two_labels_in_one_language(edited) -> None:
    folder, report = edited
    (finding,) = only(report, "KCF-MULTIPLE-LABELS")
    assert finding.element == "act:Stay" and "@en" in finding.message and '"stop"' in finding.message
    assert finding.line == line_of(folder / "actions.ttl", "act:Stay a owl:Class")


def test_trailing_whitespace_in_a_comment(edited) -> None:
    folder, report = edited
    (finding,) = only(report, "KCF-WHITESPACE")
    assert (finding.element, finding.severity) == ("act:Move", "warning")
    assert "comment has trailing whitespace" in finding.message
    assert finding.line == line_of(folder / "actions.ttl", "act:Move a owl:Class")


def test_ontology_without_license(edited) -> None:
    folder, report = edited
    (finding,) = only(report, "KCF-ONTOLOGY-METADATA")
    assert finding.message.startswith("ontology has no dcterms:license") and finding.severity == "warning"
    assert Path(finding.file).name == "states.ttl"
    assert finding.line == line_of(folder / "states.ttl", "a owl:Ontology")


def test_reference_to_a_deprecated_class(edited) -> None:
    folder, report = edited
    (finding,) = only(report, "KCF-DEPRECATED-REFERENCE")
    assert finding.element == "act:hunter2_upper_left" and "MoveFrontLeft is deprecated" in finding.message
    assert finding.line == line_of(folder / "actions.ttl", "act:hunter2_upper_left a")


def test_classes_inferred_equivalent(edited) -> None:
    folder, report = edited
    (finding,) = only(report, "KCF-INFERRED-EQUIVALENT")
    assert (finding.element, finding.severity) == ("act:Advance", "warning")
    assert "act:Advance and act:MoveFront are inferred equivalent" in finding.message
    assert finding.explanation == (
        "act:Advance ⊑ act:MoveFront (inferred)",
        "act:MoveFront ⊑ act:Advance (inferred)",
    )
    assert finding.line == line_of(folder / "actions.ttl", "act:Advance a owl:Class")


def test_asserted_equivalence_and_cycles_are_not_inferred_equivalence() -> None:
    """An owl:equivalentClass chain (A ≡ B ≡ C: A and C too) is what the author said; a subclass cycle is
    KCF-CYCLE's finding: neither is reported here."""
    from rdflib import Graph

    from kcf.validate.equivalence import inferred_findings
    from kcf.validate.sources import Locator

    text = """@prefix owl: <http://www.w3.org/2002/07/owl#> . @prefix : <urn:x#> .
    @prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
    :A a owl:Class ; owl:equivalentClass :B . :B a owl:Class ; owl:equivalentClass :C . :C a owl:Class .
    :D a owl:Class ; rdfs:subClassOf :E . :E a owl:Class ; rdfs:subClassOf :D .
    :F a owl:Class ; rdfs:subClassOf :A ; owl:equivalentClass [ owl:unionOf ( :A :D ) ] .
    """
    graph = Graph().parse(data=text, format="turtle")
    found = inferred_findings(graph, Locator({}))
    assert [f.element for f in found] == ["urn:x#A"] and "urn:x#F" in found[0].message


def test_property_without_range_and_the_waiver(edited) -> None:
    """OOPS! P11: the new property is reported; kcf:hasAction (no range on purpose) is waived."""
    folder, report = edited
    (finding,) = only(report, "KCF-DOMAIN-RANGE")
    assert (finding.element, finding.severity) == ("kcf:follows", "warning")
    assert finding.message.startswith("ObjectProperty has no rdfs:range (OOPS! P11)")
    assert finding.line == line_of(folder / "core.ttl", "kcf:follows a owl:ObjectProperty")


def test_a_severity_profile_raises_lowers_and_skips(edited, tmp_path: Path) -> None:
    """--profile-file: whitespace raised to an error, duplicate labels lowered to info, the metadata check
    skipped (reported as skipped by the profile); a check the profile does not name keeps its severity."""
    from kcf.validate.severity import read_profile_file

    folder, _ = edited
    profile = tmp_path / "profile.txt"
    profile.write_text(
        "KCF-WHITESPACE error\nKCF-DUPLICATE-LABEL info\nKCF-ONTOLOGY-METADATA skip\n", encoding="utf-8"
    )
    report = validate(
        [folder], reasoner="owlrl", skip=["KCF-DL-PROFILE"], severities=read_profile_file(profile)
    )
    severity = {f.check: f.severity for f in report.findings}
    assert severity == {
        "KCF-WHITESPACE": "error",
        "KCF-DUPLICATE-LABEL": "info",
        "KCF-MULTIPLE-LABELS": "error",
        "KCF-DEPRECATED-REFERENCE": "error",
        "KCF-INFERRED-EQUIVALENT": "warning",
        "KCF-DOMAIN-RANGE": "warning",
    }
    assert report.skipped["KCF-ONTOLOGY-METADATA"] == "--profile-file"
    assert "KCF-ONTOLOGY-METADATA" not in report.checks_run


CHECKS = QUERY_DIR / "checks"
TINY = """@prefix owl: <http://www.w3.org/2002/07/owl#> . @prefix dcterms: <http://purl.org/dc/terms/> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> . @prefix : <urn:x#> .
"""


def tiny_findings(check: str, turtle: str) -> list[tuple[str, str]]:
    """(element, message) of the check query ``check`` over a small graph (one query, no validation)."""
    from rdflib import Graph

    from kcf.validate.queries import run_check_query
    from kcf.validate.sources import Locator

    path = CHECKS / f"{check}.rq"
    graph = Graph().parse(data=TINY + turtle, format="turtle")
    found = run_check_query(path, path.read_text(encoding="utf-8"), graph, Locator({}))
    return [(f.element, f.message.removesuffix(f" [{path.name}]")) for f in found]


@pytest.mark.parametrize(
    ("value", "fault"),
    [
        ('rdfs:label " stay"@en', 'label has leading whitespace: " stay"'),
        ('rdfs:label "stay "@en', 'label has trailing whitespace: "stay "'),
        ('rdfs:label "move  front"@en', 'label has double whitespace: "move  front"'),
        ('rdfs:comment "Stays\tput."@en', None),  # one tab between words: a single whitespace
        ('rdfs:comment "Two\\n\\nparagraphs."@en', 'comment has double whitespace: "Two\n\nparagraphs."'),
        ('dcterms:title "kcf actions "@en', 'title has trailing whitespace: "kcf actions "'),
        ('rdfs:label "stay"@en', None),
    ],
)
def test_leading_trailing_and_double_whitespace_in_labels_and_annotations(
    value: str, fault: str | None
) -> None:
    found = tiny_findings("annotation-whitespace", f":Stay a owl:Class ; {value} .")
    assert [(element, message.split(" (property=")[0]) for element, message in found] == (
        [("urn:x#Stay", fault)] if fault else []
    )


@pytest.mark.parametrize(
    "missing", ["dcterms:title", "dcterms:description", "dcterms:license", "owl:versionIRI"]
)
def test_an_ontology_without_each_metadata_property(missing: str) -> None:
    metadata = {
        "dcterms:title": '"t"@en',
        "dcterms:description": '"d"@en',
        "dcterms:license": "<https://spdx.org/licenses/MIT>",
        "owl:versionIRI": "<urn:x/0.1.0>",
    }
    statements = " ; ".join(f"{name} {value}" for name, value in metadata.items() if name != missing)
    assert tiny_findings("ontology-metadata", f"<urn:x> a owl:Ontology ; {statements} .") == [
        ("urn:x", f"ontology has no {missing}")
    ]


@pytest.mark.parametrize("path", sorted(ONTOLOGY_DIR.glob("*.ttl")), ids=lambda path: path.name)
def test_kcfs_own_ontologies_have_title_description_license_and_version(path: Path) -> None:
    assert tiny_findings("ontology-metadata", path.read_text(encoding="utf-8")) == []


def test_the_documented_waiver_is_the_one_the_check_applies() -> None:
    """docs/validate.md "Waivers" names the properties KCF-DOMAIN-RANGE leaves alone (OOPS! P11): the same
    eight the check query lists, each in kcf's core without the domain or range the docs say it lacks."""
    import re

    from rdflib import Graph, Namespace
    from rdflib.namespace import RDFS

    query = (CHECKS / "property-domain-range.rq").read_text(encoding="utf-8")
    waived = set(re.findall(r"kcf:(\w+)", query.split("NOT IN (")[1].split(")")[0]))
    docs = (PROJECT_ROOT / "docs" / "validate.md").read_text(encoding="utf-8")
    paragraph = docs.split("**P11, waived on purpose.**")[1].split("\n\n")[0]
    no_range, rest = paragraph.split("have no `rdfs:range`")
    no_domain = rest.split("no `rdfs:domain`")[0]
    assert "P11" in docs.split("### Waivers")[1].split("###")[0]
    documented = set(re.findall(r"`kcf:(\w+)`", no_range)), set(re.findall(r"`kcf:(\w+)`", no_domain))
    assert documented[0] | documented[1] == waived and len(waived) == 8
    kcf = Namespace("https://w3id.org/kcf/core#")
    core = Graph().parse(ONTOLOGY_DIR / "core.ttl", format="turtle")
    assert all(core.value(kcf[name], RDFS.range) is None for name in documented[0])
    assert all(core.value(kcf[name], RDFS.domain) is None for name in documented[1])
