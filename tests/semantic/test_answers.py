"""The readers' queries answered by Oxigraph (:class:`kcf.semantic.answers.QueryAnswers`, what a fresh load
uses) give what rdflib's SPARQL gives: the same rows, the same agent types, tasks and hierarchies, the same
errors for broken values."""

from __future__ import annotations

import pytest
from rdflib import Graph, Literal, URIRef

from kcf.errors import OntologyError
from kcf.semantic.answers import QueryAnswers, select_rows
from kcf.semantic.readers import read_agent_types, read_tasks
from kcf.semantic.reasoning import read_hierarchy
from kcf.vocabulary import ACTION_TOP, STATE_TOP

KCF = "https://w3id.org/kcf/core#"
XSD = "http://www.w3.org/2001/XMLSchema#"  # a string: pytest warns on collecting rdflib's XSD namespace
HUNTER1 = URIRef("https://w3id.org/kcf/agents#hunter1")
LEFT = URIRef("https://w3id.org/kcf/actions#hunter1_left")
QUERIES = [
    ("agent_types", None),
    ("agent_actions", None),
    ("task_slots", None),
    ("class_hierarchy", None),
    ("element_classes", {"top": URIRef(ACTION_TOP)}),
    ("element_classes", {"top": URIRef(STATE_TOP)}),
]


def lexical(rows: list[dict]) -> list[tuple]:
    """The rows as a sorted list, each term by its value (Oxigraph stores a derived integer type such as
    xsd:nonNegativeInteger as xsd:integer, with the same value)."""
    return sorted(tuple(sorted((key, None if term is None else str(term)) for key, term in row.items()))
                  for row in rows)


def read_all(ontologies, source) -> tuple:
    actions, states = read_hierarchy(source, ACTION_TOP), read_hierarchy(source, STATE_TOP)
    return (
        actions.levels, states.levels, read_agent_types(ontologies, source, actions),
        read_tasks(ontologies, source, states),
    )


@pytest.mark.parametrize("base", ["kb", "none_kb", pytest.param("hermit_kb", marks=pytest.mark.slow)])
def test_oxigraph_answers_the_reader_queries_as_rdflib_does(base: str, request: pytest.FixtureRequest):
    kb = request.getfixturevalue(base)
    answers = QueryAnswers(kb.graph)
    for name, bindings in QUERIES:
        expected = select_rows(kb.graph, name, bindings)
        assert expected and lexical(answers.rows(name, bindings)) == lexical(expected), name
    read = read_all(kb.ontologies, answers)
    assert read == read_all(kb.ontologies, kb.graph) and read[2:] == (kb.agent_types, kb.tasks)


def edited(graph: Graph, prop: str, subject: URIRef, value: Literal | None, keep: bool = False) -> Graph:
    """A copy of ``graph`` whose ``kcf:PROP`` of ``subject`` is ``value`` (none when None; added to the old
    value when ``keep``)."""
    copy = Graph()
    copy += graph
    if not keep:
        copy.remove((subject, URIRef(KCF + prop), None))
    if value is not None:
        copy.add((subject, URIRef(KCF + prop), value))
    return copy


@pytest.mark.parametrize(
    ("prop", "subject", "value", "keep", "message"),
    [
        ("dx", LEFT, None, False, "missing kcf:dx"),
        ("dy", LEFT, Literal("x", datatype=XSD + "integer"), False, "kcf:dy must be an integer, not 'x'"),
        ("sightRadius", HUNTER1, Literal("-1", datatype=XSD + "nonNegativeInteger"), False, "not -1"),
        ("sightRadius", HUNTER1, Literal("5", datatype=XSD + "integer"), True, "must have one value"),
        ("sightMetric", HUNTER1, Literal("euclid"), False, "unknown kcf:sightMetric 'euclid'"),
        ("actionIndex", LEFT, Literal("0", datatype=XSD + "integer"), False, "without duplicates or gaps"),
    ],
    ids=["missing", "not-an-integer", "negative", "two-values", "unknown-metric", "duplicate-index"],
)
def test_a_broken_value_is_the_same_error_on_both_engines(kb, prop, subject, value, keep, message) -> None:
    graph = edited(kb.graph, prop, subject, value, keep)
    errors = []
    for source in (graph, QueryAnswers(graph)):
        with pytest.raises(OntologyError) as caught:
            read_all(kb.ontologies, source)
        errors.append(str(caught.value))
    assert errors[0] == errors[1] and message in errors[0]
