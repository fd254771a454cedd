"""The readers' queries answered by Oxigraph over an Oxigraph copy of a closed graph, in rdflib's terms.

A freshly built knowledge base reads its agent types, tasks and class hierarchies through seven SELECT queries
(``queries/agent_types.rq``, ...). rdflib's SPARQL engine takes about 0.3 s of CPU for them on the shipped
ontologies; Oxigraph answers the same query files in milliseconds. :class:`QueryAnswers` holds the copy and
gives the solutions as :func:`kcf.semantic.sparql.rows` does: the same rows (as a multiset; tested for the
shipped ontologies under every reasoner, and broken values give the same errors), in the order the query's
``ORDER BY`` fixes, each term an rdflib term (a plain literal typed xsd:string). Each query file is still
parsed by rdflib first (cached by its text), so a broken or refused query is the same one-line error
whichever engine answers. One difference: Oxigraph keeps a number's value, not its spelling
(``"01"^^xsd:integer`` is ``"1"``, an ``xsd:nonNegativeInteger`` an ``xsd:integer``), so a single-valued
property written as both ``"1"`` and ``"01"`` holds one value here.

>>> from kcf.semantic.oitm import load_knowledge_base
>>> answers = QueryAnswers(load_knowledge_base().graph)
>>> [str(row["agentName"]) for row in answers.rows("agent_types")][:2]
['hunter1', 'hunter2']
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from rdflib import Graph
from rdflib.term import Node

from kcf.errors import QueryError

Rows = list[dict[str, Node | None]]


class QueryAnswers:
    """An Oxigraph store holding ``graph`` (without owlrl's literal subjects, which no reader query reads)."""

    def __init__(self, graph: Graph) -> None:
        from kcf.semantic.rules import rule_store

        self.store = rule_store(graph)

    def rows(self, query: str | Path, bindings: Mapping[str, Node] | None = None) -> Rows:
        """The solutions of the SELECT query ``query`` (a name in ``queries/`` or a path), ``bindings``
        substituted for their variables (as rdflib's initBindings).

        Raises:
            QueryError: the query does not parse or is refused (as :func:`kcf.semantic.sparql.load_query` and
                :func:`kcf.semantic.sandbox.enforce` say), is no SELECT query, or its evaluation fails.
        """
        import pyoxigraph

        from kcf.semantic.rules import rdflib_term
        from kcf.semantic.sandbox import enforce, reach_of_algebra
        from kcf.semantic.sparql import load_query, prefix_block

        loaded = load_query(query)
        enforce(reach_of_algebra(loaded.prepared.algebra), file=str(loaded.path), text=loaded.text)
        text = prefix_block() + "\n" + loaded.text
        if bindings:  # a trailing VALUES block joins the pattern before projection, as initBindings do
            names = " ".join(f"?{name.lstrip('?')}" for name in bindings)
            text += f"\nVALUES ({names}) {{ ({' '.join(term.n3() for term in bindings.values())}) }}"
        try:
            solutions = self.store.query(text)
        except (SyntaxError, OSError, ValueError, RuntimeError) as error:
            message = "query failed: " + " ".join(str(error).split())
            raise QueryError(message, file=str(loaded.path)) from error
        if not isinstance(solutions, pyoxigraph.QuerySolutions):
            raise QueryError("expected a SELECT query", file=str(loaded.path))
        names = [variable.value for variable in solutions.variables]
        return [{name: rdflib_term(solution[name]) for name in names} for solution in solutions]


def select_rows(
    source: Graph | QueryAnswers, query: str | Path, bindings: Mapping[str, Node] | None = None
) -> Rows:
    """The solutions of ``query`` on ``source``: by Oxigraph for :class:`QueryAnswers`, else by rdflib
    (:func:`kcf.semantic.sparql.rows`)."""
    if isinstance(source, QueryAnswers):
        return source.rows(query, bindings)
    from kcf.semantic.sparql import rows

    return rows(source, query, bindings)
