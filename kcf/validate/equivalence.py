"""KCF-INFERRED-EQUIVALENT: two named classes that the reasoner makes equivalent although nobody said so.

After the OWL RL closure (kcf's default closure reasoner, the one the mappings are computed with), two named
classes each a subclass of the other are the same class: every mapping that meets at one meets at the other.
When no ``owl:equivalentClass`` (directly or through a chain of them) says so, it is usually an accident: a
class meant to be narrower than its parent collapsed onto it (an ``owl:unionOf`` holding the parent, a
definition that repeats a superclass). Classes on an asserted ``rdfs:subClassOf`` cycle are KCF-CYCLE's
finding, not this one.
"""

from __future__ import annotations

from rdflib import Graph, URIRef
from rdflib.namespace import OWL, RDF, RDFS

from kcf.semantic.rlclosure import rl_closure
from kcf.validate.domain import Reporter, strongly_connected
from kcf.validate.findings import Finding
from kcf.validate.sources import Locator


def groups(pairs: list[tuple[URIRef, URIRef]]) -> dict[URIRef, URIRef]:
    """Each member of ``pairs`` -> a representative of its connected group (union-find)."""
    parent: dict[URIRef, URIRef] = {}

    def find(node: URIRef) -> URIRef:
        parent.setdefault(node, node)
        while parent[node] != node:
            parent[node] = parent[parent[node]]
            node = parent[node]
        return node

    for first, second in pairs:
        parent[find(first)] = find(second)
    return {node: find(node) for node in list(parent)}


def told_together(graph: Graph) -> dict[URIRef, URIRef]:
    """Named class -> its group of classes asserted equivalent (owl:equivalentClass chains) or on one asserted
    subclass cycle (KCF-CYCLE)."""
    pairs = [
        (a, b)
        for a, b in graph.subject_objects(OWL.equivalentClass)
        if isinstance(a, URIRef) and isinstance(b, URIRef)
    ]
    edges: dict[URIRef, list[URIRef]] = {}
    for child, parent in graph.subject_objects(RDFS.subClassOf):
        if isinstance(child, URIRef) and isinstance(parent, URIRef):
            edges.setdefault(child, []).append(parent)
    for component in strongly_connected(edges):
        pairs += [(component[0], other) for other in component[1:]]
    return groups(pairs)


def inferred_findings(graph: Graph, locator: Locator, closure: Graph | None = None) -> list[Finding]:
    """A warning per pair of named classes equivalent after the closure (``closure``, else the OWL RL closure
    of ``graph``) but neither asserted equivalent nor on one asserted subclass cycle; on the first of the
    pair, naming the second; one pair for two groups of classes asserted equivalent."""
    closure = rl_closure(graph) if closure is None else closure
    named = {
        c
        for c in graph.subjects(RDF.type, OWL.Class)
        if isinstance(c, URIRef) and not str(c).startswith(str(OWL))
    }
    above = {c: {p for p in closure.objects(c, RDFS.subClassOf) if p in named and p != c} for c in named}
    together = told_together(graph)
    report = Reporter("KCF-INFERRED-EQUIVALENT", locator)
    seen: set[frozenset[URIRef]] = set()  # one finding per two groups of classes told equivalent
    for first in sorted(named):
        for second in sorted(above[first]):
            pair = frozenset((together.get(first, first), together.get(second, second)))
            if first >= second or first not in above[second] or len(pair) == 1 or pair in seen:
                continue
            seen.add(pair)
            report.error(
                first,
                f"{report.name(first)} and {report.name(second)} are inferred equivalent (each a subclass of "
                "the other after the OWL RL closure) but not asserted so: an accidental ≡?",
                severity="warning",
                explanation=(
                    f"{report.name(first)} ⊑ {report.name(second)} (inferred)",
                    f"{report.name(second)} ⊑ {report.name(first)} (inferred)",
                ),
            )
    return report.findings
