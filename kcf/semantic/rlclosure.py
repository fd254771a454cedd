"""The OWL 2 RL closure of :mod:`owlrl`, computed faster, with the same triples.

owlrl (pure Python) spends most of a closure on two things that do not change its result:

- **The reflexive ``owl:sameAs`` triples** (rule eq-ref: ``x owl:sameAs x`` for every term of every triple).
  They are a quarter of the closed graph, and each cycle feeds every one of them back through the
  eq-rep-s/p/o rules, which walk all the triples of its term only to find them present. Here they are left
  out while the rules run and added once at the end, for every term of the closed graph (and for
  ``owl:sameAs`` itself). That gives the same closure whenever a reflexive ``sameAs`` triple cannot fire any
  other rule: when ``owl:sameAs`` is never the subject or the object of a triple (no domain, range, property
  type, sub- or equivalent property, inverse, ``owl:onProperty``, list member or key naming it), which
  :func:`rl_closure` checks on the result; otherwise it runs owlrl's own closure instead. The one other rule a
  reflexive ``sameAs`` triple fires, eq-diff1 (``x owl:differentFrom x``), is applied here with owlrl's
  message.
- **rdflib's namespace lookups**: every rule reads terms such as ``OWL.sameAs`` from rdflib's
  ``DefinedNamespace`` classes, whose attribute lookup runs Python code each time (a third of the closure).
  While :func:`rl_closure` runs, owlrl's rule module reads them from plain objects that hold the same
  ``URIRef`` values.

Together about 4× faster on the shipped ontologies (benchmarks/bench_closure.py prints the figure beside
owlrl's own closure). ``tests/semantic/test_rlclosure.py`` checks that both closures are the same set of
triples on ontology folders of the repository and on graphs made to hit each case above.

>>> from rdflib import Graph, Namespace, RDF, RDFS
>>> ex = Namespace("urn:ex#")
>>> graph = Graph()
>>> _ = graph.add((ex.Child, RDFS.subClassOf, ex.Parent)), graph.add((ex.x, RDF.type, ex.Child))
>>> closed = rl_closure(graph)
>>> (ex.x, RDF.type, ex.Parent) in closed, (ex.x, OWL.sameAs, ex.x) in closed, len(graph)
(True, True, 2)
"""

from __future__ import annotations

import contextlib
import functools
import itertools
import threading
from collections.abc import Iterator
from typing import Any

from rdflib import Graph
from rdflib.namespace import OWL, RDF, RDFS

from kcf.semantic.memo import TripleMemo, closed_once, copy_graph

SAME_AS = OWL.sameAs

#: owlrl's message for rule eq-diff1 (OWLRL.py, ``_equality``), kept word for word.
EQ_DIFF1 = "'sameAs' and 'differentFrom' cannot be used on the same subject-object pair: (%s, %s)"

_SWAP_LOCK = threading.Lock()


def rl_closure(graph: Graph) -> Graph:
    """A new graph: ``graph`` (left unchanged) with its prefixes, expanded by owlrl's OWL 2 RL closure
    (``OWLRL_Semantics``, no axiomatic or datatype axiom triples: what ``owlrl.DeductiveClosure`` does by
    default). Inconsistencies are owlrl's ``err:ErrorMessage`` triples in the result, as with owlrl.

    A graph of the same triples and prefixes is closed once a process (:mod:`kcf.semantic.memo`); every
    call gets a copy of the closure."""
    return closed_once(_CLOSED, graph, fresh_rl_closure)


_CLOSED: TripleMemo[Graph] = TripleMemo()


def fresh_rl_closure(graph: Graph) -> Graph:
    """:func:`rl_closure` computed now, whatever this process closed before (the benchmark's figure)."""
    closed = _expand(graph, fast=True)
    if _names_same_as(closed):
        return _expand(graph, fast=False)  # a reflexive sameAs triple may fire other rules: owlrl's way
    return closed


def _names_same_as(graph: Graph) -> bool:
    """Whether ``owl:sameAs`` is the subject or the object of a triple other than its own reflexive one."""
    own = (SAME_AS, SAME_AS, SAME_AS)
    return any(
        triple != own
        for triple in itertools.chain(
            graph.triples((SAME_AS, None, None)), graph.triples((None, None, SAME_AS))
        )
    )


def _expand(graph: Graph, fast: bool) -> Graph:
    import owlrl

    closed = copy_graph(graph)
    closure = owlrl.DeductiveClosure(_semantics() if fast else owlrl.OWLRL_Semantics)
    if fast:
        with _plain_namespaces():
            closure.expand(closed)
    else:
        closure.expand(closed)
    return closed


@contextlib.contextmanager
def _plain_namespaces() -> Iterator[None]:
    """owlrl's rule module reads OWL, RDF and RDFS terms from plain objects (same values) meanwhile."""
    import owlrl.OWLRL as rules

    with _SWAP_LOCK:
        saved = rules.OWL, rules.RDF, rules.RDFS
        rules.OWL, rules.RDF, rules.RDFS = _PLAIN
        try:
            yield
        finally:
            rules.OWL, rules.RDF, rules.RDFS = saved


class _Terms:
    """The terms of an rdflib namespace as plain attributes: looked up there once, then kept."""

    def __init__(self, namespace: Any) -> None:
        self._namespace = namespace

    def __getattr__(self, name: str) -> Any:
        value = getattr(self._namespace, name)
        setattr(self, name, value)
        return value


_PLAIN = (_Terms(OWL), _Terms(RDF), _Terms(RDFS))


@functools.cache
def _semantics() -> type:
    """owlrl's OWL 2 RL semantics, the reflexive sameAs triples left out while the rules run (see above)."""
    from owlrl.OWLRL import OWLRL_Semantics

    class WithoutReflexiveSameAs(OWLRL_Semantics):  # type: ignore[misc]
        def store_triple(self, t: tuple[Any, Any, Any]) -> None:
            if t[1] != SAME_AS or t[0] != t[2]:
                super().store_triple(t)

        def post_process(self) -> None:
            graph = self.graph
            for node, _, other in graph.triples((None, OWL.differentFrom, None)):
                if node == other:
                    self.add_error(EQ_DIFF1 % (node, node))
            terms = {term for triple in graph for term in triple}
            if terms:
                terms.add(SAME_AS)
            for node in terms:
                graph.add((node, SAME_AS, node))
            super().post_process()

    return WithoutReflexiveSameAs
