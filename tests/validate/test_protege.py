"""The shipped ontologies survive what Protégé does to them.

Protégé opens and saves files through the OWL API; ``kcf.validate.protege.round_trip`` runs the same library
(Debian's OWL API 5) on ``ontologies/``: load ``kcf.ttl`` with its imports through the catalog, save every
ontology again (Turtle, as Protégé keeps a file it opened as Turtle; RDF/XML too). The tests check that every
statement comes back, that kcf reads the saved folder into the same agent types, tasks and mappings (the
hand-written tables of ``tests/data/oitm/``), and that an action added "in Protégé" (axioms added through the
OWL API, then saved) is seen by kcf, with the mapping the ontology's meaning gives it.

One OWL API run for the plain round trip and one for the edit (module-scoped fixtures); ``kcf roundtrip`` on a
file the OWL API has to complete is in tests/commands/test_protege.py.
"""

from __future__ import annotations

import difflib
import json
import re
import shutil
from itertools import product
from pathlib import Path

import pytest
from rdflib import Graph, Literal, URIRef
from rdflib.compare import graph_diff, isomorphic, to_isomorphic
from rdflib.namespace import OWL, RDF, RDFS

from kcf.errors import KcfError, OntologyError
from kcf.paths import ONTOLOGY_DIR
from kcf.semantic.oitm import KnowledgeBase, load_knowledge_base, mapping_as_dict
from kcf.semantic.ontology import load_ontologies
from kcf.validate.protege import compare_round_trip, differences, round_trip, round_trip_tool
from tests import NEEDS_OWL_API, TEST_DATA

pytestmark = [NEEDS_OWL_API, pytest.mark.slow]  # JVM runs of the OWL API

KCF = "https://w3id.org/kcf/core#"
ACT = "https://w3id.org/kcf/actions#"
AGT = "https://w3id.org/kcf/agents#"
ST = "https://w3id.org/kcf/states#"
ACTIONS_IRI = "https://w3id.org/kcf/actions"
AGENTS_IRI = "https://w3id.org/kcf/agents"
SHIPPED = ("actions.ttl", "agents.ttl", "core.ttl", "kcf.ttl", "states.ttl")
XSD_INTEGER = URIRef("http://www.w3.org/2001/XMLSchema#integer")
XSD_NON_NEGATIVE = URIRef("http://www.w3.org/2001/XMLSchema#nonNegativeInteger")
GOLDEN = sorted((TEST_DATA / "oitm").glob("*.json"))

# The one thing the OWL API rewrites: a binary DisjointClasses axiom is a set of two classes, and the OWL API
# writes it with the classes in IRI order. The shipped files write these three pairs the other way round, so
# the saved file has the reverse triple. owl:disjointWith is symmetric (OWL 2 mapping to RDF: both orders are
# DisjointClasses(A B)), so nothing changes in meaning; the other disjoint pairs are already in IRI order.
REORIENTED_DISJOINT = {
    "actions.ttl": {(ACT + "MoveFront", ACT + "MoveBack"), (ACT + "MoveRight", ACT + "MoveLeft")},
    "states.ttl": {(ST + "SelfLocation", ST + "OtherAgentCoordinates")},
}

# The edit: a diagonal move for hunter 1, as a Protégé user adds it (Entities > Individuals, with the active
# ontology set to actions, then the agent's hasAction with the active ontology set to agents).
NEW_ACTION = ACT + "hunter1_front_right"
ACTION_EDIT = """Prefix(rdfs:=<http://www.w3.org/2000/01/rdf-schema#>)
Prefix(xsd:=<http://www.w3.org/2001/XMLSchema#>)
Prefix(kcf:=<https://w3id.org/kcf/core#>)
Prefix(act:=<https://w3id.org/kcf/actions#>)
Ontology(
Declaration(NamedIndividual(act:hunter1_front_right))
ClassAssertion(act:MoveFrontRight act:hunter1_front_right)
DataPropertyAssertion(kcf:actionIndex act:hunter1_front_right "5"^^xsd:nonNegativeInteger)
DataPropertyAssertion(kcf:dx act:hunter1_front_right "1"^^xsd:integer)
DataPropertyAssertion(kcf:dy act:hunter1_front_right "1"^^xsd:integer)
AnnotationAssertion(rdfs:label act:hunter1_front_right "hunter 1: move front-right (1 cell diagonally)"@en)
AnnotationAssertion(rdfs:comment act:hunter1_front_right "Added in Protégé: displacement (1, 1)."@en)
)
"""
AGENT_EDIT = """Prefix(kcf:=<https://w3id.org/kcf/core#>)
Prefix(act:=<https://w3id.org/kcf/actions#>)
Prefix(agt:=<https://w3id.org/kcf/agents#>)
Ontology(
ObjectPropertyAssertion(kcf:hasAction agt:hunter1 act:hunter1_front_right)
)
"""


def _graph(path: Path) -> Graph:
    return Graph().parse(path, format="xml" if path.suffix == ".owl" else "turtle")


def _prefixes(path: Path) -> dict[str, str]:
    return dict(re.findall(r"^@prefix\s+([\w-]*):\s*<([^>]*)>", path.read_text(encoding="utf-8"), re.M))


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Path]]:
    out = tmp_path_factory.mktemp("protege")
    return out, round_trip(ONTOLOGY_DIR, out, "both")


@pytest.fixture(scope="module")
def edited(tmp_path_factory: pytest.TempPathFactory, saved: tuple[Path, list[Path]]) -> Path:
    """The saved folder opened again, edited (the new action) and saved again."""
    edits = tmp_path_factory.mktemp("edits")
    (edits / "actions.ofn").write_text(ACTION_EDIT, encoding="utf-8")
    (edits / "agents.ofn").write_text(AGENT_EDIT, encoding="utf-8")
    out = tmp_path_factory.mktemp("edited")
    round_trip(
        saved[0],
        out,
        additions={ACTIONS_IRI: edits / "actions.ofn", AGENTS_IRI: edits / "agents.ofn"},
    )
    return out


@pytest.fixture(scope="module")
def saved_kb(saved: tuple[Path, list[Path]]) -> KnowledgeBase:
    kb = load_knowledge_base(saved[0])
    kb.resolve_all()
    return kb


def test_every_ontology_of_the_import_closure_is_saved_under_its_name(saved: tuple[Path, list[Path]]) -> None:
    out, written = saved
    assert sorted(path.relative_to(out).as_posix() for path in written) == sorted(
        [*SHIPPED, *(f"rdfxml/{name.replace('.ttl', '.owl')}" for name in SHIPPED)]
        + ["catalog-v001.xml", "rdfxml/catalog-v001.xml"]
    )
    for name in SHIPPED:
        text = (out / name).read_text(encoding="utf-8")
        assert text != (ONTOLOGY_DIR / name).read_text(encoding="utf-8")  # really rewritten by the OWL API
        assert "rdf:type owl:Ontology" in text  # the OWL API's Turtle layout, not the hand-written "a"
    assert (out / "catalog-v001.xml").read_bytes() == (ONTOLOGY_DIR / "catalog-v001.xml").read_bytes()


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("fmt", ["turtle", "rdfxml"])
def test_every_statement_survives(saved: tuple[Path, list[Path]], name: str, fmt: str) -> None:
    out = saved[0] if fmt == "turtle" else saved[0] / "rdfxml"
    original = _graph(ONTOLOGY_DIR / name)
    copy = _graph(out / (name if fmt == "turtle" else name.replace(".ttl", ".owl")))
    flipped = {(URIRef(a), OWL.disjointWith, URIRef(b)) for a, b in REORIENTED_DISJOINT.get(name, set())}
    if not flipped:
        assert isomorphic(original, copy)
        return
    _, only_original, only_copy = graph_diff(to_isomorphic(original), to_isomorphic(copy))
    assert set(only_original) == flipped
    assert set(only_copy) == {(b, p, a) for a, p, b in flipped}
    assert differences(original, copy) == (set(), set())


def test_turtle_keeps_the_prefixes_of_the_file_it_read(saved: tuple[Path, list[Path]]) -> None:
    owlapi_defaults = {"", "owl", "rdf", "rdfs", "xml", "xsd"}  # the OWL API always declares these
    for name in SHIPPED:
        before, after = _prefixes(ONTOLOGY_DIR / name), _prefixes(saved[0] / name)
        assert before.items() <= after.items(), name
        assert set(after) - set(before) <= owlapi_defaults, name
    assert _prefixes(saved[0] / "agents.ttl")["agt"] == AGT


def test_the_rdfxml_copy_loads_through_its_rewritten_catalog(saved: tuple[Path, list[Path]]) -> None:
    ontologies = load_ontologies(saved[0] / "rdfxml", root="kcf.owl")
    names = sorted(path.name for path in ontologies.graphs)
    assert names == ["actions.owl", "agents.owl", "core.owl", "kcf.owl", "states.owl"]


def test_kcf_reads_the_saved_folder_into_the_same_knowledge(
    kb: KnowledgeBase, saved_kb: KnowledgeBase
) -> None:
    assert saved_kb.agent_types == kb.agent_types
    assert saved_kb.tasks == kb.tasks
    keys = list(product(kb.agent_types, kb.agent_types, kb.tasks, kb.tasks))
    assert len(keys) == 4 * 4 * 2 * 2
    for key in keys:
        assert mapping_as_dict(saved_kb.resolve(*key)) == mapping_as_dict(kb.resolve(*key)), key


@pytest.mark.parametrize("case_file", GOLDEN, ids=[path.stem for path in GOLDEN])
def test_saved_folder_gives_the_hand_written_table_one_mappings(
    saved_kb: KnowledgeBase, case_file: Path
) -> None:
    case = json.loads(case_file.read_text())
    mapping = saved_kb.resolve(case["source"], case["target"], case["source_task"], case["target_task"])
    for matches, expected in (
        (mapping.action_matches, case["actions"]),
        (mapping.slot_matches, case["slots"]),
    ):
        assert {m.target: list(m.sources) for m in matches} == {t: e["sources"] for t, e in expected.items()}
        assert {m.target: m.level for m in matches} == {t: e["level"] for t, e in expected.items()}
    assert mapping.state_combos.tolist() == case["state_combos"]


def test_saving_again_changes_only_the_edited_files(saved: tuple[Path, list[Path]], edited: Path) -> None:
    for name in ("core.ttl", "states.ttl", "kcf.ttl"):  # a second save is byte-stable: clean git diffs
        assert (edited / name).read_bytes() == (saved[0] / name).read_bytes(), name
    before = (saved[0] / "actions.ttl").read_text(encoding="utf-8").splitlines()
    after = (edited / "actions.ttl").read_text(encoding="utf-8").splitlines()
    diff = list(difflib.unified_diff(before, after, lineterm="", n=0))[2:]  # past the ---/+++ header
    changed = [line for line in diff if line[:1] in "+-"]
    assert changed and all(line.startswith("+") for line in changed)  # the new individual's block only
    action = URIRef(NEW_ACTION)
    assert differences(_graph(saved[0] / "actions.ttl"), _graph(edited / "actions.ttl")) == (
        set(),
        {
            (action, RDF.type, OWL.NamedIndividual),
            (action, RDF.type, URIRef(ACT + "MoveFrontRight")),
            (action, URIRef(KCF + "actionIndex"), Literal("5", datatype=XSD_NON_NEGATIVE)),
            (action, URIRef(KCF + "dx"), Literal("1", datatype=XSD_INTEGER)),
            (action, URIRef(KCF + "dy"), Literal("1", datatype=XSD_INTEGER)),
            (action, RDFS.label, Literal("hunter 1: move front-right (1 cell diagonally)", lang="en")),
            (action, RDFS.comment, Literal("Added in Protégé: displacement (1, 1).", lang="en")),
        },
    )
    assert differences(_graph(saved[0] / "agents.ttl"), _graph(edited / "agents.ttl")) == (
        set(),
        {(URIRef(AGT + "hunter1"), URIRef(KCF + "hasAction"), action)},
    )


def test_kcf_sees_the_action_added_in_protege(edited: Path) -> None:
    kb = load_knowledge_base(edited)
    hunter1 = kb.agent("hunter1")
    assert [a.name for a in hunter1.actions] == [
        f"hunter1_{name}" for name in ("front", "back", "right", "left", "stop", "front_right")
    ]
    new = hunter1.actions[5]
    assert (new.index, new.dx, new.dy) == (5, 1, 1)
    # the reasoner places the defined diagonal under both of its directions
    assert {ACT + "MoveFrontRight", ACT + "MoveFront", ACT + "MoveRight"} <= set(new.classes)
    # hunter 2 -> hunter 1: the new move meets hunter 2's upper-right move at MoveFrontRight (level 4); the
    # four straight moves keep their two diagonals each
    to_hunter1 = {m.target: (m.sources, m.level) for m in kb.resolve("hunter2", "hunter1").action_matches}
    assert to_hunter1 == {
        "hunter1_front": (("hunter2_upper_right", "hunter2_upper_left"), 3),
        "hunter1_back": (("hunter2_lower_right", "hunter2_lower_left"), 3),
        "hunter1_right": (("hunter2_upper_right", "hunter2_lower_right"), 3),
        "hunter1_left": (("hunter2_lower_left", "hunter2_upper_left"), 3),
        "hunter1_stop": (("hunter2_stop",), 2),
        "hunter1_front_right": (("hunter2_upper_right",), 4),
    }
    # hunter 1 -> hunter 2: upper right now has an exact counterpart, more specific than front and right
    to_hunter2 = {m.target: m.sources for m in kb.resolve("hunter1", "hunter2").action_matches}
    assert to_hunter2["hunter2_upper_right"] == ("hunter1_front_right",)
    assert to_hunter2["hunter2_lower_left"] == ("hunter1_back", "hunter1_left")


def test_kcf_diff_prints_what_the_protege_edit_changes(
    saved: tuple[Path, list[Path]], edited: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from kcf.cli import main

    assert main(["diff", str(saved[0]), str(edited)]) == 1  # a mapping changed
    lines = [line.strip() for line in capsys.readouterr().out.splitlines()]
    label = "hunter 1: move front-right (1 cell diagonally)"
    assert f"+ individual: {label} (act:hunter1_front_right)" in lines
    assert f"+ hunter 1 | has action | {label}" in lines
    assert (  # upper right now meets the new diagonal, one level below front and right
        "chi_A hunter1 -> hunter2: hunter2_upper_right: was {hunter1_front, hunter1_right} at MoveFront, "
        "MoveRight, now {hunter1_front_right} at MoveFrontRight"
    ) in lines
    new_row = "hunter1_front_right: new row, {hunter2_upper_right} at MoveFrontRight"
    assert f"chi_A hunter2 -> hunter1: {new_row}" in lines
    assert not any(line.startswith("chi_S") for line in lines)


def test_an_edit_for_an_ontology_outside_the_closure_is_a_clear_error(tmp_path: Path) -> None:
    edit = tmp_path / "edit.ofn"
    edit.write_text(AGENT_EDIT, encoding="utf-8")
    with pytest.raises(
        KcfError, match="<https://w3id.org/kcf/robots>: no such ontology in the imports closure"
    ):
        round_trip(ONTOLOGY_DIR, tmp_path / "out", additions={"https://w3id.org/kcf/robots": edit})


def test_missing_java_or_jars_or_catalog_are_clear_errors(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    with pytest.raises(KcfError, match="OWL API jars not found") as jars:
        round_trip_tool(java_dir=tmp_path)
    assert "libowlapi-java" in str(jars.value.hint)
    with pytest.raises(OntologyError, match="catalog not found"):
        round_trip(tmp_path, tmp_path / "out")
    monkeypatch.setattr(shutil, "which", lambda program: None)
    with pytest.raises(KcfError, match="java and javac not found") as no_java:
        round_trip(ONTOLOGY_DIR, tmp_path / "out")
    assert "default-jdk-headless" in str(no_java.value.hint)


def test_compare_round_trip_pairs_every_file_and_finds_no_change(saved: tuple[Path, list[Path]]) -> None:
    report = compare_round_trip(ONTOLOGY_DIR, saved[0], "both")
    pairs = [(item.source.name, item.saved.relative_to(saved[0]).as_posix()) for item in report]
    assert sorted(pairs[:5]) == [(name, name) for name in SHIPPED]  # Turtle first
    assert sorted(pairs[5:]) == [(name, f"rdfxml/{name[:-4]}.owl") for name in SHIPPED]
    assert all(not item.lost and not item.added and item.statements > 0 for item in report)
