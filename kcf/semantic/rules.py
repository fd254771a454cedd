"""The domain rules written as graph patterns: the check queries of ``queries/checks/`` and the one function
that runs them, for the readers that refuse an ontology and for ``kcf validate`` that reports on it.

A check query (as ROBOT ``verify``: every row it returns is a violation) starts with header comments::

    # id: KCF-ACTION-CLASS
    # severity: error
    # enforce: load
    # title: concrete action not typed by an abstract action class

``# enforce: load`` marks a rule of meaning: without it the mappings would be wrong or meaningless (an action
typed against its displacement, a slot typed against its kind, a type that is no declared class). Loading
the ontologies (:func:`kcf.semantic.oitm.load_knowledge_base`: ``kcf resolve``, ``kcf run``) runs every such
rule with :func:`check_meaning` and raises an :class:`~kcf.errors.OntologyError` naming the first element;
``kcf validate`` runs every check with :func:`run_rule` too, and reports each row as a finding. The rules run
on the ontologies as written (before reasoning), as ``kcf validate`` reads them.

>>> from kcf.semantic.ontology import load_ontologies
>>> check_meaning(load_ontologies())  # the shipped ontologies break no rule
>>> sorted(path.stem for path in enforced_rules())[:2]
['displacement-contradicts-class', 'displacement-needs-class']
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rdflib import BNode, Graph, Literal, URIRef
from rdflib.term import Node

from kcf.errors import OntologyError, QueryError
from kcf.paths import QUERY_DIR
from kcf.semantic.hierarchy import local_name

if TYPE_CHECKING:
    from kcf.semantic.ontology import OntologySet

CHECK_DIR = QUERY_DIR / "checks"
"""The shipped check queries."""
HEADER = re.compile(r"^#\s*(id|severity|title|enforce)\s*:\s*(.+?)\s*$", re.MULTILINE)
SEVERITIES = ("error", "warning", "info")


def query_header(text: str) -> dict[str, str]:
    """The ``# key: value`` header of a check query.

    >>> query_header("# id: KCF-LABEL\\n# severity: warning\\nSELECT ...")
    {'id': 'KCF-LABEL', 'severity': 'warning'}
    """
    return {key: value for key, value in HEADER.findall(text)}


@dataclass(frozen=True)
class Violation:
    """One row of a check query: a violation of its rule.

    Attributes:
        check: the check's id (``# id:``, else ``KCF-USER-CHECK``).
        severity: ``error``, ``warning`` or ``info``.
        title: the check's title (``# title:``, else from the file name).
        element: the element the row names (``?element``, else its first variable), or None (an ASK).
        message: ``?message``, else the title.
        extras: the row's other bound variables (name, term), shown after the message.
    """

    check: str
    severity: str
    title: str
    element: Node | None
    message: str
    extras: tuple[tuple[str, Node], ...] = ()


def run_rule(
    path: Path, text: str, graph: Graph, prefixes: str, *, allow_service: bool = False, store: Any = None
) -> list[Violation]:
    """Run one check query over ``graph``: a SELECT gives one violation per row, an ASK one when it answers
    true. It runs inside the rules of :mod:`kcf.semantic.sandbox` (no update, no FROM beyond the loaded
    graphs, no SERVICE unless ``allow_service``).

    Args:
        path: the check file (for messages).
        text: its text.
        graph: the ontologies, as written.
        prefixes: the PREFIX block prepended to ``text`` (``queries/prefixes.rq``).
        allow_service: let a SERVICE query an http(s) endpoint.
        store: ``graph`` in Oxigraph (:func:`rule_store`), made once for many rules; None: made here.

    Raises:
        QueryError: a bad ``# severity:`` header, a query that does not parse or is refused by the sandbox,
            a CONSTRUCT/DESCRIBE query, or a failure while evaluating.
    """
    header = query_header(text)
    check = header.get("id", "KCF-USER-CHECK")
    severity = header.get("severity", "error").lower()
    if severity not in SEVERITIES:
        raise QueryError(f"severity must be one of {', '.join(SEVERITIES)}, not {severity!r}", file=str(path))
    title = header.get("title", path.stem.replace("-", " ").replace("_", " "))
    if allow_service:  # rdflib, in the sandbox, calls the endpoint
        answer = _evaluate_rdflib(path, text, graph, prefixes)
    else:
        answer = _evaluate(path, text, store if store is not None else rule_store(graph), prefixes)
    if isinstance(answer, bool):
        return [Violation(check, severity, title, None, title)] if answer else []
    violations = []
    for values in answer:
        element = values.get("element", next(iter(values.values()), None))
        message = str(values["message"]) if values.get("message") is not None else title
        extras = tuple(
            (name, value)
            for name, value in values.items()
            if value is not None and name not in ("element", "message") and value != element
        )
        violations.append(Violation(check, severity, title, element, message, extras))
    return violations


Rows = list[dict[str, Node | None]]


def _evaluate(path: Path, text: str, store: Any, prefixes: str) -> bool | Rows:
    """An ASK's answer, or a SELECT's rows (variable name -> term), after the sandbox's rules, by Oxigraph
    (milliseconds, where rdflib's property paths take a second: every load runs the enforced rules)."""
    import pyoxigraph

    from kcf.semantic.sandbox import enforce, reach_of_text

    enforce(reach_of_text(text), file=str(path), text=text)  # no update, no SERVICE, no FROM
    try:
        answer = store.query(prefixes.rstrip("\n") + "\n" + text)
    except (SyntaxError, OSError, ValueError) as error:
        raise QueryError(f"evaluation failed: {' '.join(str(error).split())}", file=str(path)) from None
    if isinstance(answer, pyoxigraph.QueryBoolean):
        return bool(answer)
    if not isinstance(answer, pyoxigraph.QuerySolutions):
        message = "a check query is a SELECT (a finding per row) or an ASK, not a CONSTRUCT or DESCRIBE"
        raise QueryError(message, file=str(path))
    names = [variable.value for variable in answer.variables]
    return [{name: rdflib_term(solution[name]) for name in names} for solution in answer]


def _evaluate_rdflib(path: Path, text: str, graph: Graph, prefixes: str) -> bool | Rows:
    """:func:`_evaluate` by rdflib, inside :func:`kcf.semantic.sandbox.run_sandboxed` (SERVICE allowed)."""
    from kcf.semantic.sandbox import run_sandboxed
    from kcf.semantic.sparql import parse_query_text

    prepared = parse_query_text(text, prefixes, str(path))
    result = run_sandboxed(graph, prepared, allow_service=True, file=str(path), text=text)
    if result.type == "ASK":
        return bool(result.askAnswer)
    if result.type != "SELECT":
        raise QueryError(
            f"a check query is a SELECT (a finding per row) or an ASK (a finding if true), not {result.type}",
            file=str(path),
        )
    names = [str(variable) for variable in result.vars or []]
    return [dict(zip(names, row, strict=False)) for row in result]  # type: ignore[call-overload]


def rule_store(graph: Graph) -> Any:
    """An Oxigraph store holding ``graph`` (:func:`closed_graph_ntriples`), for :func:`run_rule`, the readers'
    queries (:mod:`kcf.semantic.answers`) and the mapping rows (:func:`kcf.semantic.cache.mapping_rows`)."""
    import pyoxigraph

    store = pyoxigraph.Store()
    store.load(closed_graph_ntriples(graph), format=pyoxigraph.RdfFormat.N_TRIPLES)
    return store


def closed_graph_ntriples(graph: Graph) -> bytes:
    """``graph`` as N-Triples for Oxigraph, without the triples it cannot hold (owlrl's literal subjects,
    which no query of kcf reads; a literal subject is written as Turtle, a multi-line one over several
    lines, so they are left out before serializing, not after)."""
    plain = Graph()
    for triple in graph:
        if not isinstance(triple[0], Literal):
            plain.add(triple)
    return plain.serialize(format="nt", encoding="utf-8")


def rdflib_term(term: Any) -> Node | None:
    """An Oxigraph term as the rdflib term it stands for."""
    import pyoxigraph

    if term is None:
        return None
    if isinstance(term, pyoxigraph.NamedNode):
        return URIRef(term.value)
    if isinstance(term, pyoxigraph.BlankNode):
        return BNode(term.value)
    if term.language:
        return Literal(term.value, lang=term.language)
    return Literal(term.value, datatype=URIRef(term.datatype.value))


def enforced_rules(check_dir: Path = CHECK_DIR) -> list[Path]:
    """The check files of ``check_dir`` whose header says ``# enforce: load``, by name."""
    return [
        path
        for path in sorted(check_dir.glob("*.rq"))
        if query_header(path.read_text(encoding="utf-8")).get("enforce") == "load"
    ]


def check_meaning(ontologies: OntologySet, check_dir: Path = CHECK_DIR) -> None:
    """Run every enforced rule (:func:`enforced_rules`) on the ontologies as written.

    Raises:
        OntologyError: the first element's violations, naming it and the file that describes it, each
            with its check, and how many more there are (``kcf validate`` lists them all).
    """
    from kcf.semantic.sparql import prefix_block

    prefixes, store = prefix_block(), rule_store(ontologies.merged)
    found: list[Violation] = []
    for path in enforced_rules(check_dir):
        found += run_rule(path, path.read_text(encoding="utf-8"), ontologies.merged, prefixes, store=store)
    if not found:
        return
    first = [violation for violation in found if violation.element == found[0].element]
    element = str(first[0].element) if isinstance(first[0].element, URIRef) else None
    source = ontologies.source_of(element) if element else None
    others = len(found) - len(first)
    more = f" ({others} more: kcf validate lists them all)" if others else ""
    raise OntologyError(
        "; ".join(f"{violation.message} [{violation.check}]" for violation in first) + more,
        file=str(source) if source else None,
        element=local_name(element) if element else None,
    )
