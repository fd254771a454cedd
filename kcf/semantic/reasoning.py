"""Close an ontology graph under reasoning before it is queried: owlrl (default), HermiT, or none.

- ``"owlrl"``: the W3C OWL 2 RL rule closure in pure Python (:mod:`owlrl`, run the faster way of
  :mod:`kcf.semantic.rlclosure`, the same triples), about 0.1 s on the shipped ontologies, no Java. It
  materialises every inferred type and subclass triple (transitive, reflexive), including those of classes
  defined by ``owl:intersectionOf``. owlrl does not raise on an inconsistency: it adds
  ``err:ErrorMessage`` triples, which :func:`close_graph` turns into an OntologyError.
- ``"hermit"``: the HermiT OWL 2 DL reasoner shipped with owlready2 (needs Java; about 1 s, mostly JVM start).
  Complete for OWL 2 DL, so use it when an ontology relies on constructs beyond OWL 2 RL (unions, existential
  restrictions on the class side of a definition, ...). It returns the *direct* inferred types and
  superclasses; the queries follow ``rdf:type/rdfs:subClassOf*`` paths, so both closures answer them the
  same way.
- ``"none"``: the asserted graph unchanged. Used to show that reasoning matters: the defined diagonal move
  classes have no asserted superclass and sit nowhere in the hierarchy without it.

>>> from rdflib import Graph, Namespace, RDF, RDFS, OWL
>>> ex = Namespace("urn:ex#")
>>> graph = Graph()
>>> graph.add((ex.Child, RDFS.subClassOf, ex.Parent))
<Graph identifier=... (<class 'rdflib.graph.Graph'>)>
>>> graph.add((ex.x, RDF.type, ex.Child))
<Graph identifier=... (<class 'rdflib.graph.Graph'>)>
>>> (ex.x, RDF.type, ex.Parent) in close_graph(graph, "owlrl")
True
>>> (ex.x, RDF.type, ex.Parent) in close_graph(graph, "none")
False
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from io import BytesIO

from rdflib import Graph, Namespace, URIRef
from rdflib.namespace import OWL, RDF, RDFS

from kcf.errors import OntologyError
from kcf.semantic.answers import QueryAnswers, select_rows
from kcf.semantic.hierarchy import ClassHierarchy
from kcf.semantic.memo import TripleMemo, closed_once, copy_graph
from kcf.semantic.rlclosure import rl_closure
from kcf.vocabulary import CLOSURE_REASONERS, SHORT_JVM_OPTIONS

#: owlrl's vocabulary for the inconsistencies it finds.
OWLRL_ERRORS = Namespace("http://www.daml.org/2002/03/agents/agent-ont#")

#: The predicates taken back from HermiT's output.
INFERRED_PREDICATES = frozenset({RDF.type, RDFS.subClassOf, OWL.equivalentClass})

#: The environment variable the ``java`` launcher (JDK 9 on) reads options from.
JAVA_OPTIONS = "JDK_JAVA_OPTIONS"

#: The IRI under which the merged graph is handed to owlready2 (never fetched).
MERGED_IRI = "http://kcf/merged"


def close_graph(graph: Graph, reasoner: str = "owlrl") -> Graph:
    """A new graph: ``graph`` closed under ``reasoner`` (``graph`` itself is left unchanged).

    Args:
        graph: the merged ontology graph.
        reasoner: ``"owlrl"``, ``"hermit"`` or ``"none"``.

    Raises:
        OntologyError: unknown reasoner, the ontology is inconsistent, or the reasoner cannot run.
    """
    if reasoner not in CLOSURE_REASONERS:
        raise OntologyError(f"unknown reasoner {reasoner!r}; choose one of {', '.join(CLOSURE_REASONERS)}")
    if reasoner == "owlrl":
        return _close_owlrl(graph)
    if reasoner == "hermit":
        return closed_once(_HERMIT_CLOSED, graph, _close_hermit)
    return copy_graph(graph)


_HERMIT_CLOSED: TripleMemo[Graph] = TripleMemo()
"""HermiT's closures of this process (:mod:`kcf.semantic.memo`): a JVM run and about 1 s each."""


def _close_owlrl(graph: Graph) -> Graph:
    """The OWL 2 RL closure; an inconsistency (owlrl's error triples) becomes an OntologyError."""
    closed = rl_closure(graph)
    messages = sorted(
        str(closed.value(node, OWLRL_ERRORS.error))
        for node in closed.subjects(RDF.type, OWLRL_ERRORS.ErrorMessage)
    )
    if messages:
        raise OntologyError(
            "the ontology is inconsistent (owlrl): " + "; ".join(messages),
            hint="fix the clashing types or disjointness axioms it names",
        )
    return closed


def _close_hermit(graph: Graph) -> Graph:
    """``graph`` plus HermiT's inferred class assertions and subclass/equivalence axioms between named
    entities (on a fresh owlready2 World); OntologyError when inconsistent or when Java cannot run."""
    import owlready2

    # owlready2 reads neither Turtle nor the catalog: hand it the merged graph as N-Triples, imports removed.
    without_imports = Graph()
    for triple in graph:
        if triple[1] != OWL.imports:
            without_imports.add(triple)
    data = without_imports.serialize(format="nt", encoding="utf-8")
    world = owlready2.World()
    try:
        world.get_ontology(MERGED_IRI).load(fileobj=BytesIO(data), format="ntriples")
        with short_jvm():
            owlready2.sync_reasoner(world, infer_property_values=False, debug=0)
    except owlready2.OwlReadyInconsistentOntologyError as err:
        raise OntologyError(
            "the ontology is inconsistent (HermiT)",
            hint="run with --reasoner owlrl to see the clashing triples",
        ) from err
    except (OSError, owlready2.OwlReadyError) as err:
        raise OntologyError(f"HermiT could not run: {err}", hint="HermiT needs Java (java on PATH)") from err
    except Exception as err:  # owlready2 raises a bare subprocess error when Java fails
        raise OntologyError(f"HermiT failed: {err}", hint="try --reasoner owlrl") from err
    # Keep what HermiT infers that the queries need: class assertions and subclass/equivalence axioms between
    # named entities (owlready2 re-types literals and renames blank nodes, so the rest stays as asserted).
    closed = copy_graph(graph)
    for subject, predicate, obj in world.as_rdflib_graph():
        if predicate in INFERRED_PREDICATES and isinstance(subject, URIRef) and isinstance(obj, URIRef):
            closed.add((subject, predicate, obj))
    # the queries follow rdfs:subClassOf paths: spell out equivalences between named classes as two subclass
    # axioms (owlrl does the same in its closure)
    for subject, obj in list(closed.subject_objects(OWL.equivalentClass)):
        if isinstance(subject, URIRef) and isinstance(obj, URIRef):
            closed.add((subject, RDFS.subClassOf, obj))
            closed.add((obj, RDFS.subClassOf, subject))
    world.close()
    return closed


@contextlib.contextmanager
def short_jvm() -> Iterator[None]:
    """Within the block, a ``java`` started by another library (owlready2 runs HermiT, and takes no JVM
    options) gets :data:`~kcf.vocabulary.SHORT_JVM_OPTIONS` through ``JDK_JAVA_OPTIONS``, which the launcher
    reads (about 1 s of CPU less a HermiT run); the user's own options come after them, so they win."""
    before = os.environ.get(JAVA_OPTIONS)
    os.environ[JAVA_OPTIONS] = " ".join([*SHORT_JVM_OPTIONS, *([before] if before else [])])
    try:
        yield
    finally:
        if before is None:
            os.environ.pop(JAVA_OPTIONS, None)
        else:
            os.environ[JAVA_OPTIONS] = before


def read_hierarchy(graph: Graph | QueryAnswers, top: str) -> ClassHierarchy:
    """The hierarchy below ``top`` of ``graph`` (through ``queries/class_hierarchy.rq``)."""
    pairs = [(str(row["class"]), str(row["superClass"])) for row in select_rows(graph, "class_hierarchy")]
    return ClassHierarchy.from_pairs(top, pairs)
