"""kcf's faster OWL 2 RL closure (kcf.semantic.rlclosure) gives owlrl's own closure, triple for triple.

Compared on ontology folders of the repository (the shipped one, the extra-level design of
experiments/ontology_variants, a broken copy with an inconsistency) and on
small graphs made to hit each rule the fast path treats apart: sameAs inferred between individuals,
``x owl:differentFrom x``, sameAs named as a subject or an object (owlrl's own way then), literals, blank-node
predicates, members listed twice under owl:AllDifferent, and nothing at all.
"""

from __future__ import annotations

from pathlib import Path

import owlrl
import pytest
from rdflib import BNode, Graph, Literal, Namespace
from rdflib.collection import Collection
from rdflib.namespace import OWL, RDF, RDFS

from kcf.paths import EXPERIMENT_DIR, ONTOLOGY_DIR
from kcf.semantic import rlclosure
from kcf.semantic.ontology import load_ontologies
from kcf.semantic.reasoning import OWLRL_ERRORS

EX = Namespace("urn:ex#")
BROKEN = Path(__file__).resolve().parent.parent / "data" / "broken"


def owlrl_closure(graph: Graph) -> Graph:
    """owlrl's closure as owlrl's own entry point computes it (the reference)."""
    closed = Graph()
    closed += graph
    owlrl.DeductiveClosure(owlrl.OWLRL_Semantics).expand(closed)
    return closed


def comparable(graph: Graph) -> tuple[set, list[str]]:
    """The triples apart from owlrl's error nodes (fresh blank nodes each run), and the error messages."""
    errors = set(graph.subjects(RDF.type, OWLRL_ERRORS.ErrorMessage))
    triples = {triple for triple in graph if triple[0] not in errors}
    return triples, sorted(str(graph.value(node, OWLRL_ERRORS.error)) for node in errors)


def assert_same_closure(graph: Graph) -> tuple[set, list[str]]:
    before = set(graph)
    fast = comparable(rlclosure.fresh_rl_closure(graph))
    assert set(graph) == before, "the input graph is left unchanged"
    reference = comparable(owlrl_closure(graph))
    assert fast[1] == reference[1]
    assert fast[0] - reference[0] == set() and reference[0] - fast[0] == set()
    return fast


@pytest.mark.slow  # owlrl's own closure of an ontology folder: ~0.7 s each
@pytest.mark.parametrize(
    "folder",
    [
        ONTOLOGY_DIR,
        EXPERIMENT_DIR / "ontology_variants" / "extra_level",
        BROKEN / "inconsistent-disjoint-types" / "ontologies",
    ],
    ids=["shipped", "extra_level", "inconsistent-disjoint-types"],
)
def test_an_ontology_folder_closes_to_owlrls_triples(folder: Path) -> None:
    triples, errors = assert_same_closure(load_ontologies(folder).merged)
    assert len(triples) > 1000
    if folder.parent.name == "inconsistent-disjoint-types":
        assert errors, "the broken copy is inconsistent under owlrl"


def graph_of(*triples: tuple) -> Graph:
    graph = Graph()
    for triple in triples:
        graph.add(triple)
    return graph


def members(graph: Graph, *items: object) -> BNode:
    head = BNode()
    Collection(graph, head, list(items))
    return head


def all_different_twice() -> Graph:
    graph = graph_of((EX.a, RDF.type, EX.Thing), (EX.b, RDF.type, EX.Thing))
    group = BNode()
    graph.add((group, RDF.type, OWL.AllDifferent))
    graph.add((group, OWL.members, members(graph, EX.a, EX.b, EX.a, EX.c)))
    return graph


CASES = {
    "functional-property-infers-sameAs": graph_of(
        (EX.hasMother, RDF.type, OWL.FunctionalProperty),
        (EX.x, EX.hasMother, EX.m1),
        (EX.x, EX.hasMother, EX.m2),
        (EX.m1, RDF.type, EX.Person),
        (EX.m2, EX.label, Literal("two")),
    ),
    "sameAs-and-differentFrom": graph_of((EX.a, OWL.sameAs, EX.b), (EX.a, OWL.differentFrom, EX.b)),
    "different-from-itself": graph_of((EX.a, OWL.differentFrom, EX.a), (EX.a, RDF.type, EX.Thing)),
    "sameAs-has-a-domain": graph_of((OWL.sameAs, RDFS.domain, EX.Same), (EX.a, EX.p, EX.b)),
    "sameAs-is-irreflexive": graph_of((OWL.sameAs, RDF.type, OWL.IrreflexiveProperty), (EX.a, EX.p, EX.b)),
    "sameAs-as-an-object": graph_of((EX.r, OWL.onProperty, OWL.sameAs), (EX.r, OWL.hasValue, EX.a)),
    "literals-and-a-datatype": graph_of(
        (EX.a, EX.n, Literal(1)), (EX.a, EX.n, Literal("01", datatype=Literal(1).datatype))
    ),
    "blank-node-predicate": graph_of((EX.a, BNode("p"), EX.b), (BNode("p"), RDFS.subPropertyOf, EX.q)),
    "all-different-lists-a-member-twice": all_different_twice(),
    "empty": Graph(),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_graph_made_for_one_rule_closes_to_owlrls_triples(name: str) -> None:
    triples, errors = assert_same_closure(CASES[name])
    if name == "sameAs-and-differentFrom":
        assert rlclosure.EQ_DIFF1 % (EX.a, EX.b) in errors
    if name == "different-from-itself":  # the one rule a reflexive sameAs fires, applied by the fast path
        assert errors == [rlclosure.EQ_DIFF1 % (EX.a, EX.a)]
    if name == "functional-property-infers-sameAs":
        assert (EX.m1, OWL.sameAs, EX.m2) in triples and (EX.m2, RDF.type, EX.Person) in triples
    if name == "sameAs-has-a-domain":
        assert (EX.a, RDF.type, EX.Same) in triples  # a reflexive sameAs fires prp-dom: owlrl's way was taken


def test_the_fast_path_is_taken_unless_sameAs_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    ways: list[bool] = []
    expand = rlclosure._expand
    monkeypatch.setattr(rlclosure, "_expand", lambda graph, fast: ways.append(fast) or expand(graph, fast))
    rlclosure.fresh_rl_closure(CASES["functional-property-infers-sameAs"])
    assert ways == [True]
    ways.clear()
    rlclosure.fresh_rl_closure(CASES["sameAs-has-a-domain"])
    assert ways == [True, False]
