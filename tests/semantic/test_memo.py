"""Work done once a process on the same input (kcf.semantic.memo): parsed files and closed graphs."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from rdflib import OWL, RDF, RDFS, Graph, Literal, Namespace, URIRef

from kcf.paths import ONTOLOGY_DIR
from kcf.semantic import reasoning, rlclosure, syntax
from kcf.semantic.memo import TripleMemo, closed_once

EX = Namespace("urn:ex#")


def counted(monkeypatch: pytest.MonkeyPatch, module: object, name: str) -> list[object]:
    """Record every call of ``module.name`` (still made) in the list returned."""
    calls: list[object] = []
    real = getattr(module, name)
    monkeypatch.setattr(module, name, lambda *args: calls.append(args) or real(*args))
    return calls


def small_graph() -> Graph:
    graph = Graph()
    graph.add((EX.Child, RDFS.subClassOf, EX.Parent))
    graph.add((EX.x, RDF.type, EX.Child))
    return graph


def test_a_graph_of_the_same_content_is_closed_once_and_each_caller_gets_its_own_copy(monkeypatch):
    monkeypatch.setattr(rlclosure, "_CLOSED", TripleMemo())
    computed = counted(monkeypatch, rlclosure, "fresh_rl_closure")
    first = rlclosure.rl_closure(small_graph())
    first.add((EX.y, RDF.type, EX.Parent))  # a caller changes what it got
    second = rlclosure.rl_closure(small_graph())
    assert len(computed) == 1
    assert (EX.x, RDF.type, EX.Parent) in second and (EX.y, RDF.type, EX.Parent) not in second
    edited = small_graph()
    edited.add((EX.z, RDF.type, EX.Child))
    assert (EX.z, RDF.type, EX.Parent) in rlclosure.rl_closure(edited) and len(computed) == 2


def test_other_prefixes_are_another_graph(monkeypatch):
    monkeypatch.setattr(rlclosure, "_CLOSED", TripleMemo())
    computed = counted(monkeypatch, rlclosure, "fresh_rl_closure")
    plain, named = small_graph(), small_graph()
    named.bind("ex", EX)
    rlclosure.rl_closure(plain)
    assert ("ex", EX) in {(p, Namespace(n)) for p, n in rlclosure.rl_closure(named).namespaces()}
    assert len(computed) == 2


def test_a_closure_that_fails_is_not_kept():
    memo: TripleMemo[Graph] = TripleMemo()
    calls = []

    def failing(graph: Graph) -> Graph:
        calls.append(graph)
        raise ValueError("the reasoner could not run")

    for _ in range(2):
        with pytest.raises(ValueError):
            closed_once(memo, small_graph(), failing)
    assert len(calls) == 2


@pytest.mark.slow  # HermiT: a JVM run
def test_hermit_closes_the_same_graph_once(monkeypatch):
    monkeypatch.setattr(reasoning, "_HERMIT_CLOSED", TripleMemo())
    runs = counted(monkeypatch, reasoning, "_close_hermit")
    graph = small_graph()  # in OWL 2 DL, for HermiT: every entity declared
    graph += [
        (EX.Child, RDF.type, OWL.Class),
        (EX.Parent, RDF.type, OWL.Class),
        (EX.x, RDF.type, OWL.NamedIndividual),
    ]
    closures = [reasoning.close_graph(graph, "hermit") for _ in range(2)]
    assert len(runs) == 1 and closures[0] is not closures[1]
    assert set(closures[0]) == set(closures[1]) >= set(graph)


def test_an_unchanged_file_is_parsed_once_and_an_edited_one_again(monkeypatch, tmp_path: Path):
    monkeypatch.setattr(syntax, "_PARSED", TripleMemo())
    parses = counted(monkeypatch, syntax, "_parse")
    path = Path(shutil.copy(ONTOLOGY_DIR / "agents.ttl", tmp_path / "agents.ttl"))
    first = syntax.parse_ontology_file(path)
    first.graph.remove((None, None, None))  # a caller empties what it got
    second = syntax.parse_ontology_file(path)
    assert len(parses) == 1 and len(second.graph) > 0
    assert set(second.graph) == set(syntax.parse_ontology_file(path).graph)  # blank nodes too
    path.write_text(path.read_text(encoding="utf-8") + "\n# edited\n", encoding="utf-8")
    syntax.parse_ontology_file(path)
    elsewhere = Path(shutil.copy(path, tmp_path / "other.ttl"))
    syntax.parse_ontology_file(elsewhere)  # the same bytes under another name: another base IRI
    assert len(parses) == 3


def test_a_memo_keeps_at_most_its_triples_least_recently_used_out():
    memo: TripleMemo[str] = TripleMemo(max_triples=10)
    memo.put("a", "A", 4)
    memo.put("b", "B", 4)
    assert memo.get("a") == "A"  # now a is the more recent
    memo.put("c", "C", 4)
    assert (memo.get("a"), memo.get("b"), memo.get("c")) == ("A", None, "C")
    memo.put("a", "A again", 4)  # replacing counts its triples once
    assert memo.get("a") == "A again" and memo.get("c") == "C"


def test_a_closure_too_large_to_keep_is_handed_out_as_made():
    made = []

    def close(graph: Graph) -> Graph:
        made.append(rlclosure.copy_graph(graph))
        return made[-1]

    assert closed_once(TripleMemo(max_triples=1), small_graph(), close) is made[0]


def test_language_tags_that_differ_in_case_are_other_graphs(monkeypatch):
    monkeypatch.setattr(rlclosure, "_CLOSED", TripleMemo())
    upper, lower = small_graph(), small_graph()
    upper.add((EX.x, RDFS.label, Literal("x", lang="EN")))
    lower.add((EX.x, RDFS.label, Literal("x", lang="en")))
    rlclosure.rl_closure(upper)
    labels = {label.language for label in rlclosure.rl_closure(lower).objects(EX.x, RDFS.label)}
    assert labels == {"en"}


def test_a_copy_has_exactly_the_prefixes_of_the_file():
    graph = Graph()
    text = "@prefix xs: <http://www.w3.org/2001/XMLSchema#> .\n<urn:a> <urn:p> 1 ."
    graph.parse(data=text, format="turtle")
    prefixes = dict(graph.namespaces())
    assert prefixes["xs"] == URIRef("http://www.w3.org/2001/XMLSchema#")
    assert dict(rlclosure.copy_graph(graph).namespaces()) == prefixes


def test_the_closed_graph_of_a_multi_line_literal_loads_into_oxigraph():
    """owlrl adds ``literal owl:sameAs literal`` for every literal; Oxigraph holds no literal subject, and
    a multi-line one is written over several lines: it must not reach the store."""
    from kcf.semantic.rules import rule_store

    graph = small_graph()
    graph.add((EX.x, RDFS.comment, Literal("first line\nsecond line")))
    store = rule_store(rlclosure.rl_closure(graph))
    assert any(True for _ in store.quads_for_pattern(None, None, None))
