"""The shipped ontologies (OWL 2 DL hygiene, offline imports, consistency) and the errors on broken copies."""

from __future__ import annotations

import os
from io import BytesIO
from pathlib import Path

import owlready2
import pytest
from rdflib import BNode, Graph, Literal, Namespace, URIRef
from rdflib.namespace import OWL, RDF, RDFS

from kcf.errors import OntologyError, QueryError
from kcf.paths import ONTOLOGY_DIR
from kcf.semantic.oitm import load_knowledge_base
from kcf.semantic.ontology import load_ontologies, read_catalog
from kcf.semantic.reasoning import ClassHierarchy, close_graph, short_jvm
from kcf.semantic.sparql import load_query
from tests.semantic.conftest import edit_turtle

KCF = Namespace("https://w3id.org/kcf/core#")
ACT = Namespace("https://w3id.org/kcf/actions#")
AGT = Namespace("https://w3id.org/kcf/agents#")
ST = Namespace("https://w3id.org/kcf/states#")
FILES = ["core.ttl", "actions.ttl", "states.ttl", "agents.ttl", "kcf.ttl"]
ENTITY_TYPES = (
    OWL.Class,
    OWL.ObjectProperty,
    OWL.DatatypeProperty,
    OWL.AnnotationProperty,
    OWL.NamedIndividual,
)


@pytest.fixture(scope="module")
def merged() -> Graph:
    return load_ontologies().merged


@pytest.mark.parametrize("name", FILES)
def test_each_file_parses_and_declares_a_versioned_ontology(name: str) -> None:
    graph = Graph().parse(ONTOLOGY_DIR / name, format="turtle")
    ontologies = list(graph.subjects(RDF.type, OWL.Ontology))
    assert len(ontologies) == 1
    version = graph.value(ontologies[0], OWL.versionIRI)
    assert (
        version is not None and str(version).startswith(str(ontologies[0])) and str(version).endswith("0.1.0")
    )
    assert graph.value(ontologies[0], RDFS.label) and graph.value(ontologies[0], RDFS.comment)


def test_catalog_maps_every_import_to_a_local_file() -> None:
    catalog = read_catalog(ONTOLOGY_DIR / "catalog-v001.xml")
    assert {path.name for path in catalog.values()} == set(FILES)
    for name in FILES:
        graph = Graph().parse(ONTOLOGY_DIR / name, format="turtle")
        for imported in graph.objects(None, OWL.imports):
            assert str(imported) in catalog and catalog[str(imported)].is_file()
    ontologies = load_ontologies()
    assert {path.name for path in ontologies.graphs} == set(FILES)


def test_every_kcf_entity_is_declared_labelled_and_commented(merged: Graph) -> None:
    namespaces = tuple(str(ns) for ns in (KCF, ACT, AGT, ST))
    used = {
        term
        for triple in merged
        for term in triple
        if isinstance(term, URIRef) and str(term).startswith(namespaces)
    }
    assert len(used) > 60
    for term in used:
        types = set(merged.objects(term, RDF.type))
        assert types & set(ENTITY_TYPES), f"{term} is not declared"
        assert merged.value(term, RDFS.label) is not None, f"{term} has no rdfs:label"
        assert merged.value(term, RDFS.comment) is not None, f"{term} has no rdfs:comment"


def test_diagonal_classes_are_defined_not_placed(merged: Graph) -> None:
    for diagonal in (ACT.MoveFrontRight, ACT.MoveBackRight, ACT.MoveBackLeft, ACT.MoveFrontLeft):
        assert (diagonal, RDFS.subClassOf, None) not in merged  # only a reasoner places them
        definition = merged.value(diagonal, OWL.equivalentClass)
        assert isinstance(definition, BNode) and merged.value(definition, OWL.intersectionOf) is not None


@pytest.mark.slow  # HermiT
def test_owlready2_loads_it_and_hermit_finds_it_consistent(merged: Graph) -> None:
    without_imports = Graph()
    for triple in merged:
        if triple[1] != OWL.imports:
            without_imports.add(triple)
    world = owlready2.World()
    ontology = world.get_ontology("http://kcf/test").load(
        fileobj=BytesIO(without_imports.serialize(format="nt", encoding="utf-8")), format="ntriples"
    )
    assert ontology.search_one(iri=str(AGT.hunter3)) is not None
    with short_jvm():  # the JVM options kcf's own HermiT runs get
        owlready2.sync_reasoner(world, infer_property_values=False, debug=0)  # raises if inconsistent
    assert set(world.inconsistent_classes()) == set()
    front_right = world[str(ACT.MoveFrontRight)]
    assert {world[str(ACT.MoveFront)], world[str(ACT.MoveRight)]} <= set(front_right.is_a)
    world.close()


@pytest.mark.slow  # a closure of the shipped ontologies
def test_owlrl_closure_places_the_diagonals_and_none_does_not(merged: Graph) -> None:
    closed = close_graph(merged, "owlrl")
    assert (ACT.MoveFrontRight, RDFS.subClassOf, ACT.MoveRight) in closed
    assert (ACT.hunter2_upper_right, RDF.type, ACT.MoveFront) in closed
    assert (ACT.hunter2_upper_right, RDF.type, ACT.MoveFront) not in close_graph(merged, "none")


@pytest.mark.parametrize("user", [None, "-Xmx900m"])
def test_hermit_s_jvm_gets_the_short_run_options_and_the_user_s_win(monkeypatch, user: str | None) -> None:
    from kcf.semantic.reasoning import JAVA_OPTIONS
    from kcf.vocabulary import SHORT_JVM_OPTIONS

    if user is None:
        monkeypatch.delenv(JAVA_OPTIONS, raising=False)
    else:
        monkeypatch.setenv(JAVA_OPTIONS, user)
    with short_jvm():
        assert os.environ[JAVA_OPTIONS].split() == [*SHORT_JVM_OPTIONS, *([user] if user else [])]
    assert os.environ.get(JAVA_OPTIONS) == user


def test_class_hierarchy_levels_on_an_equivalence_cycle() -> None:
    # A and B are equivalent (subclass of each other): same level; C below both
    hierarchy = ClassHierarchy.from_pairs("T", [("A", "T"), ("A", "B"), ("B", "A"), ("B", "T"), ("C", "A")])
    assert (hierarchy.level("A"), hierarchy.level("B"), hierarchy.level("C")) == (2, 2, 3)
    # a class declared equivalent to the top class is at the top's level
    hierarchy = ClassHierarchy.from_pairs("T", [("E", "T"), ("T", "E"), ("F", "E")])
    assert (hierarchy.level("T"), hierarchy.level("E"), hierarchy.level("F")) == (1, 1, 2)


# ---- broken copies -------------------------------------------------------------------------------


def _error(directory: Path, reasoner: str = "owlrl") -> OntologyError:
    with pytest.raises(OntologyError) as caught:
        load_knowledge_base(directory, reasoner)  # type: ignore[arg-type]
    return caught.value


def test_syntax_error_names_file_and_line(copy: Path) -> None:
    path = copy / "agents.ttl"
    lines = path.read_text().splitlines()
    number = next(i for i, line in enumerate(lines, start=1) if 'kcf:agentName "hunter2"' in line)
    lines[number - 1] = '    kcf:agentName "hunter2 ;'  # unterminated string
    path.write_text("\n".join(lines) + "\n")
    error = _error(copy)
    assert error.file == str(path) and error.line == number
    assert f"agents.ttl:{number}:" in str(error) and "syntax error" in str(error)


def test_missing_import_names_the_iri_and_the_catalog(copy: Path) -> None:
    catalog = copy / "catalog-v001.xml"
    catalog.write_text(
        "\n".join(line for line in catalog.read_text().splitlines() if "states.ttl" not in line)
    )
    error = _error(copy)
    assert "https://w3id.org/kcf/states" in str(error) and str(catalog) in str(error)
    assert error.element == "https://w3id.org/kcf/states" and error.hint and "<uri name=" in error.hint


def test_catalog_entry_to_a_missing_file(copy: Path) -> None:
    (copy / "states.ttl").unlink()
    error = _error(copy)
    assert "states.ttl" in str(error) and "does not exist" in str(error)


def test_missing_catalog(copy: Path) -> None:
    (copy / "catalog-v001.xml").unlink()
    assert "catalog not found" in str(_error(copy))


def test_ontology_folder_that_is_a_file_or_missing(copy: Path) -> None:
    """`--ontologies ontologies/kcf.ttl` (a file, not the folder) and a mistyped folder say so."""
    error = _error(copy / "kcf.ttl")
    assert str(error) == f"{copy / 'kcf.ttl'}: not a folder"
    assert error.hint and "ontologies and catalog-v001.xml" in error.hint
    assert str(_error(copy.parent / "ontologes")) == f"{copy.parent / 'ontologes'}: no such folder"


def test_action_without_class_names_it_and_its_file(copy: Path) -> None:
    edit_turtle(copy / "actions.ttl", remove=[(ACT.hunter3_long_right, RDF.type, ACT.MoveRight)])
    error = _error(copy)
    assert error.element == "hunter3_long_right" and error.file == str(copy / "actions.ttl")
    assert "has no class" in str(error)


@pytest.mark.slow  # reasons over an edited copy of the ontologies
@pytest.mark.parametrize(
    ("edit", "element", "needle"),
    [
        ({"remove": [(ACT.hunter1_back, KCF.dx, None)]}, "hunter1_back", "missing kcf:dx"),
        ({"remove": [(ACT.prey_stop, KCF.actionIndex, None)]}, "prey_stop", "missing kcf:actionIndex"),
        (
            {
                "remove": [(ACT.hunter3_stop, KCF.actionIndex, None)],
                "add": [(ACT.hunter3_stop, KCF.actionIndex, Literal(7))],
            },
            "hunter3",
            "[0, 1, 2, 3, 4, 7]",
        ),
        (
            {
                "remove": [(ACT.hunter2_stop, KCF.actionIndex, None)],
                "add": [(ACT.hunter2_stop, KCF.actionIndex, Literal(0))],
            },
            "hunter2",
            "without duplicates or gaps",
        ),
        (
            {
                "remove": [(ACT.hunter1_left, KCF.dy, None)],
                "add": [(ACT.hunter1_left, KCF.dy, Literal("up"))],
            },
            "hunter1_left",
            "kcf:dy must be an integer",
        ),
    ],
    ids=["missing-dx", "missing-index", "gapped-indices", "duplicate-indices", "non-integer-dy"],
)
def test_actions_the_simulator_cannot_use(copy: Path, edit: dict, element: str, needle: str) -> None:
    edit_turtle(copy / "actions.ttl", **edit)
    error = _error(copy)
    assert error.element == element and needle in str(error)
    assert error.file in (str(copy / "actions.ttl"), str(copy / "agents.ttl"))


@pytest.mark.slow  # reasons over an edited copy of the ontologies
def test_unknown_sight_metric(copy: Path) -> None:
    edit_turtle(
        copy / "agents.ttl",
        remove=[(AGT.hunter2, KCF.sightMetric, None)],
        add=[(AGT.hunter2, KCF.sightMetric, Literal("hexagonal"))],
    )
    error = _error(copy)
    assert error.element == "hunter2" and error.file == str(copy / "agents.ttl")
    assert "hexagonal" in str(error) and "chebyshev" in str(error)


@pytest.mark.slow  # reasons over an edited copy of the ontologies
def test_task_slots_must_match_its_counts(copy: Path) -> None:
    edit_turtle(
        copy / "states.ttl",
        remove=[(ST.task3v1, KCF.hunterCount, None)],
        add=[(ST.task3v1, KCF.hunterCount, Literal(4))],
    )
    error = _error(copy)
    assert error.element == "task3v1" and error.file == str(copy / "states.ttl")
    assert "expects 3 hunter slot(s)" in str(error)


@pytest.mark.parametrize("reasoner", ["owlrl", pytest.param("hermit", marks=pytest.mark.slow)])
def test_inconsistent_ontology_is_reported(copy: Path, reasoner: str) -> None:
    # act:MoveFront and act:MoveBack are disjoint: an action cannot be both
    edit_turtle(copy / "actions.ttl", add=[(ACT.hunter1_front, RDF.type, ACT.MoveBack)])
    error = _error(copy, reasoner)
    assert "inconsistent" in str(error)


def test_query_syntax_error_names_file_and_line(tmp_path: Path) -> None:
    path = tmp_path / "broken.rq"
    path.write_text(
        "# lists actions\nSELECT ?action\nWHERE {\n  ?agent kcf:hasAction ?action\n  FILTER (?action = )\n}\n"
    )
    with pytest.raises(QueryError) as caught:
        load_query(path)
    assert caught.value.file == str(path) and caught.value.line == 5
    path.write_text("SELECT ?x\nWHERE {\n  ?x nope:thing ?y\n}\n")
    with pytest.raises(QueryError) as caught:
        load_query(path)
    assert caught.value.line == 3 and "nope" in str(caught.value)


@pytest.mark.parametrize("name", sorted(p.stem for p in (ONTOLOGY_DIR.parent / "queries").glob("*.rq")))
def test_every_shipped_query_parses(name: str) -> None:
    if name != "prefixes":
        assert load_query(name).variables


@pytest.mark.slow  # reasons over an edited copy of the ontologies
def test_two_values_for_a_functional_property(copy: Path) -> None:
    edit_turtle(copy / "actions.ttl", add=[(ACT.hunter3_long_front, KCF.dy, Literal(3))])
    error = _error(copy)
    assert error.element == "hunter3_long_front" and "kcf:dy must have one value" in str(error)
    assert error.file == str(copy / "actions.ttl")


@pytest.mark.slow  # reasons over an edited copy of the ontologies
def test_negative_sight_radius(copy: Path) -> None:
    edit_turtle(
        copy / "agents.ttl",
        remove=[(AGT.prey, KCF.sightRadius, None)],
        add=[(AGT.prey, KCF.sightRadius, Literal(-2))],
    )
    error = _error(copy)
    assert error.element == "prey" and "kcf:sightRadius must be >= 0" in str(error)


@pytest.mark.slow  # reasons over an edited copy of the ontologies
def test_agent_type_that_is_neither_hunter_nor_prey(copy: Path) -> None:
    edit_turtle(
        copy / "agents.ttl",
        remove=[(AGT.hunter1, RDF.type, KCF.HunterType)],
        add=[(AGT.hunter1, RDF.type, KCF.AgentType)],
    )
    error = _error(copy)
    assert error.element == "hunter1" and "kcf:HunterType or kcf:PreyType" in str(error)


@pytest.mark.slow  # reasons over an edited copy of the ontologies
def test_two_agent_types_may_share_an_action_individual(copy: Path) -> None:
    # a second hunter model reusing hunter 1's action individuals: both get them, with the same columns
    twin = AGT.hunter1b
    actions = [ACT.hunter1_front, ACT.hunter1_back, ACT.hunter1_right, ACT.hunter1_left, ACT.hunter1_stop]
    edit_turtle(
        copy / "agents.ttl",
        add=[
            (twin, RDF.type, OWL.NamedIndividual),
            (twin, RDF.type, KCF.HunterType),
            (twin, KCF.agentName, Literal("hunter1b")),
            (twin, KCF.sightMetric, Literal("chebyshev")),
            (twin, KCF.sightRadius, Literal(1)),
            (twin, RDFS.label, Literal("hunter 1b")),
            (twin, RDFS.comment, Literal("Shares hunter 1's actions.")),
            *((twin, KCF.hasAction, action) for action in actions),
        ],
    )
    kb = load_knowledge_base(copy)
    assert kb.agent("hunter1b").actions == kb.agent("hunter1").actions
    mapping = kb.resolve("hunter1", "hunter1b")
    assert mapping.action_sources[:, 0].tolist() == [0, 1, 2, 3, 4]  # the same individuals meet themselves


def test_an_import_written_with_a_version_iri_resolves(copy: Path) -> None:
    umbrella = copy / "kcf.ttl"
    umbrella.write_text(
        umbrella.read_text().replace("<https://w3id.org/kcf/states>", "<https://w3id.org/kcf/states/0.1.0>")
    )
    assert "3v1" in load_knowledge_base(copy, "none").tasks


@pytest.mark.slow  # reasons over an edited copy of the ontologies
def test_agent_type_without_actions(copy: Path) -> None:
    edit_turtle(copy / "agents.ttl", remove=[(AGT.hunter2, KCF.hasAction, None)])
    error = _error(copy)
    assert error.element == "hunter2" and "has no actions (kcf:hasAction)" in str(error)


@pytest.mark.slow  # reasons over an edited copy of the ontologies
def test_task_without_slots(copy: Path) -> None:
    edit_turtle(copy / "states.ttl", remove=[(ST.task2v1, KCF.hasSlot, None)])
    error = _error(copy)
    assert error.element == "task2v1" and "has no slots (kcf:hasSlot)" in str(error)


@pytest.mark.slow  # reasons over an edited copy of the ontologies
def test_catalog_entries_with_escapes_and_file_uris(copy: Path) -> None:
    """Protégé writes a space in a file name as %20, and may write file: URIs."""
    (copy / "actions.ttl").rename(copy / "my actions.ttl")
    (copy / "states.ttl").rename(copy.parent / "states.ttl")  # outside the folder, by absolute file URI
    catalog = copy / "catalog-v001.xml"
    text = catalog.read_text().replace('uri="actions.ttl"', 'uri="my%20actions.ttl"')
    text = text.replace('uri="states.ttl"', f'uri="{(copy.parent / "states.ttl").as_uri()}"')
    catalog.write_text(text)
    ontologies = load_ontologies(copy)
    assert {path.name for path in ontologies.graphs} == {
        "kcf.ttl",
        "agents.ttl",
        "my actions.ttl",
        "core.ttl",
        "states.ttl",
    }
    assert load_knowledge_base(copy).agent("hunter3").actions[1].name == "hunter3_long_right"
