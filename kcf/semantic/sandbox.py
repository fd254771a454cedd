"""The rules every SPARQL query kcf runs obeys: a query reads the loaded graphs and nothing else.

- ``FROM`` and ``FROM NAMED`` select among the loaded graphs (the non-empty named graphs of a dataset; a
  single graph has none): any other IRI is refused, so rdflib never parses ``FROM <file:///...>``.
- ``SERVICE`` is refused unless ``allow_service`` (``--allow-service``); even then only an ``http://`` or
  ``https://`` IRI written in the query, never a variable or a ``file:`` IRI, and the endpoints must answer
  within :data:`SERVICE_TIMEOUT_S` seconds in all, with at most :data:`SERVICE_MAX_BYTES` (one that does not
  answer is a QueryError, not a command that hangs: :func:`bounded_service`).
- An update (``LOAD``, ``INSERT``, ``DELETE``, ``CLEAR``, ``CREATE``, ``DROP``, ``ADD``, ``MOVE``, ``COPY``)
  is refused by name: kcf runs queries only.

:func:`enforce` is the one place these rules live. What a query reaches is read from rdflib's parsed
algebra (:func:`reach_of_algebra`, the queries rdflib runs) or, for an engine whose parse kcf cannot inspect
(Oxigraph, in the knowledge-base cache), from the query's tokens (:func:`reach_of_text`).
:func:`run_sandboxed` checks a query and evaluates it, so that an evaluation error is a
:class:`~kcf.errors.QueryError` raised there, not while the rows are printed. A SPARQL endpoint serving
the knowledge repository uses the same functions.

>>> reach_of_text("SELECT * FROM <file:///canary.ttl> { SERVICE SILENT <http://127.0.0.1:9/q> { ?s ?p ?o } }")
Reach(services=('http://127.0.0.1:9/q',), from_graphs=('file:///canary.ttl',), from_named=(), updates=())
>>> enforce(reach_of_text("# FROM <x>\\nSELECT ?s { ?s ?p 'SERVICE' }"))  # comments and strings hold no words
>>> query = "ASK {}\\n\\nFROM <file:///canary.ttl>"
>>> enforce(reach_of_text(query), file="q.rq", text=query)  # doctest: +ELLIPSIS
Traceback (most recent call last):
    ...
kcf.errors.QueryError: q.rq:3: FROM <file:///canary.ttl> is refused: it names no loaded graph ...
"""

from __future__ import annotations

import contextlib
import re
import time
from collections.abc import Collection, Iterator, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from kcf.errors import QueryError

if TYPE_CHECKING:
    from rdflib import Graph
    from rdflib.plugins.sparql.sparql import Query
    from rdflib.query import Result
    from rdflib.term import Node

SERVICE_SCHEMES = ("http://", "https://")
"""The only endpoints a SERVICE may name when it is allowed (never ``file:``, ``ftp:``...)."""
SERVICE_TIMEOUT_S = 30.0
"""How long the allowed SERVICE calls of one query may take in all: connecting, waiting, reading (urllib has
no timeout of its own: an endpoint that accepts the connection and never answers would hang kcf forever)."""
SERVICE_MAX_BYTES = 64 * 2**20
"""The largest answer read from one SERVICE call (64 MiB); a larger one is refused, not held in memory."""
SERVICE_CHUNK = 2**16
UPDATE_WORDS = ("LOAD", "CLEAR", "CREATE", "DROP", "ADD", "MOVE", "COPY", "INSERT", "DELETE", "WITH")
"""The words that start a SPARQL 1.1 update operation and occur in no query."""
UPDATE_FORMS = {
    "Load": "LOAD",
    "Clear": "CLEAR",
    "Create": "CREATE",
    "Drop": "DROP",
    "Add": "ADD",
    "Move": "MOVE",
    "Copy": "COPY",
    "InsertData": "INSERT DATA",
    "DeleteData": "DELETE DATA",
    "DeleteWhere": "DELETE WHERE",
}
"""rdflib's update operations -> their SPARQL keywords (``Modify`` is named from its parts)."""
TOKENS = re.compile(
    r"""(?P<skip>\#[^\n]*|"{3}(?:[^"\\]|\\.|"(?!""))*"{3}|'{3}(?:[^'\\]|\\.|'(?!''))*'{3}
          |"(?:[^"\\\n]|\\.)*"|'(?:[^'\\\n]|\\.)*'|@[A-Za-z]+(?:-[A-Za-z0-9]+)*)
      |(?P<iri><[^<>"{}|^`\\\x00-\x20]*>)
      |(?P<name>[?$]\w+|(?:_|[A-Za-z][\w.-]*)?:[\w.:%\\-]*)
      |(?P<word>[A-Za-z]\w*)""",
    re.VERBOSE,
)
"""SPARQL's tokens as far as the rules need them: comments, strings and language tags (skipped), IRIs,
variables and prefixed names, and bare words (keywords)."""


@dataclass(frozen=True)
class Reach:
    """What a query reaches beyond the graph it runs on.

    Attributes:
        services: the endpoint of each ``SERVICE`` (an IRI, or ``?name`` for a variable).
        from_graphs: the IRIs of its ``FROM`` clauses.
        from_named: the IRIs of its ``FROM NAMED`` clauses.
        updates: the update operations, by keyword (``LOAD``, ``INSERT DATA``...).
    """

    services: tuple[str, ...] = ()
    from_graphs: tuple[str, ...] = ()
    from_named: tuple[str, ...] = ()
    updates: tuple[str, ...] = ()


def tokens(text: str) -> list[tuple[str, str, int]]:
    """The ``(kind, text, offset)`` of each IRI, name and word of ``text`` (comments and strings left out)."""
    return [
        (match.lastgroup or "", match.group(), match.start())
        for match in TOKENS.finditer(text)
        if match.lastgroup != "skip"
    ]


def reach_of_text(text: str) -> Reach:
    """What ``text`` reaches, read from its tokens (prefixed names resolved with its own ``PREFIX`` lines).

    >>> reach_of_text("PREFIX g: <urn:g:>\\nSELECT * FROM NAMED g:one { GRAPH ?g { ?s ?p ?o } }").from_named
    ('urn:g:one',)
    >>> reach_of_text("LOAD <file:///canary.ttl>").updates
    ('LOAD',)
    """
    found = tokens(text)
    prefixes: dict[str, str] = {}
    reach: dict[str, list[str]] = {"services": [], "from_graphs": [], "from_named": [], "updates": []}
    for index, (kind, value, _) in enumerate(found):
        word = value.upper() if kind == "word" else ""
        after = [token[1] for token in found[index + 1 : index + 3]] + ["", ""]
        if word == "PREFIX" and after[0].endswith(":") and after[1].startswith("<"):
            prefixes[after[0][:-1]] = after[1][1:-1]
        elif word == "SERVICE":
            target = after[1] if after[0].upper() == "SILENT" else after[0]
            reach["services"].append(_term(target, prefixes))
        elif word == "FROM":
            named = after[0].upper() == "NAMED"
            reach["from_named" if named else "from_graphs"].append(_term(after[int(named)], prefixes))
        elif word in UPDATE_WORDS:
            reach["updates"].append(word)
    return Reach(**{key: tuple(values) for key, values in reach.items()})


def _term(token: str, prefixes: Mapping[str, str]) -> str:
    """An IRI token without its brackets, a prefixed name expanded (when its prefix is known), else as is."""
    if token.startswith("<") and token.endswith(">"):
        return token[1:-1]
    prefix, colon, local = token.partition(":")
    if colon and not token.startswith(("?", "$")) and prefix in prefixes:
        return prefixes[prefix] + local
    return token


def reach_of_algebra(algebra: Any) -> Reach:
    """What a query parsed by rdflib reaches, from every node of its algebra (subqueries, ``EXISTS``
    filters and ``OPTIONAL`` parts included), walked without recursion."""
    from pyparsing import ParseResults
    from rdflib import Variable
    from rdflib.plugins.sparql.parserutils import CompValue

    services: list[str] = []
    from_graphs: list[str] = []
    from_named: list[str] = []
    stack, seen = [algebra], set()
    while stack:
        node = stack.pop()
        if isinstance(node, list | tuple | ParseResults):
            stack.extend(node)
        elif isinstance(node, CompValue) and id(node) not in seen:
            seen.add(id(node))
            if node.name == "ServiceGraphPattern":
                term = dict.get(node, "term")
                services.append(f"?{term}" if isinstance(term, Variable) else str(term))
            elif node.name == "DatasetClause":
                if dict.get(node, "default") is not None:
                    from_graphs.append(str(dict.get(node, "default")))
                if dict.get(node, "named") is not None:
                    from_named.append(str(dict.get(node, "named")))
            stack.extend(value for key, value in node.items() if key != "_vars")
    return Reach(services=tuple(services), from_graphs=tuple(from_graphs), from_named=tuple(from_named))


def update_forms(text: str) -> tuple[str, ...]:
    """The operations of ``text`` when rdflib's update parser reads it as a SPARQL update, else ``()``.

    Called when ``text`` does not parse as a query, to refuse an update by name rather than call it a
    syntax error.
    """
    from rdflib.plugins.sparql.parser import parseUpdate

    try:
        request = parseUpdate(text).request
    except Exception:  # pyparsing's ParseException, or rdflib's TypeError on a text without any operation
        return ()
    forms = []
    for operation in request or []:
        if operation.name == "Modify":
            parts = [word for word in ("delete", "insert") if dict.get(operation, word) is not None]
            forms.append("/".join(parts).upper() + " ... WHERE")
        else:
            forms.append(UPDATE_FORMS.get(operation.name, operation.name.upper()))
    return tuple(forms)


def loaded_graphs(graph: Graph) -> frozenset[str]:
    """The IRIs a ``FROM`` may name: the non-empty named graphs of a dataset (rdflib parses the IRI of an
    empty one from the network or disk); a single graph has none."""
    from rdflib import ConjunctiveGraph, Dataset, URIRef
    from rdflib.graph import DATASET_DEFAULT_GRAPH_ID

    if not isinstance(graph, ConjunctiveGraph):  # a Dataset is a ConjunctiveGraph
        return frozenset()
    named = graph.graphs() if isinstance(graph, Dataset) else graph.contexts()
    return frozenset(
        str(context.identifier)
        for context in named
        if isinstance(context.identifier, URIRef)
        and context.identifier != DATASET_DEFAULT_GRAPH_ID
        and len(context) > 0
    )


def enforce(
    reach: Reach,
    *,
    loaded: Collection[str] = frozenset(),
    allow_service: bool = False,
    file: str | None = None,
    text: str = "",
) -> None:
    """Refuse a query that reaches beyond the loaded graphs.

    Args:
        reach: what the query reaches (:func:`reach_of_algebra`, :func:`reach_of_text`).
        loaded: the graph IRIs ``FROM`` and ``FROM NAMED`` may name (:func:`loaded_graphs`).
        allow_service: let ``SERVICE`` query an ``http(s)://`` endpoint (``--allow-service``).
        file: the query file, for the error.
        text: the query text as the user wrote it, to find the line of the refused clause.

    Raises:
        QueryError: an update, a SERVICE (not allowed, or not an http(s) IRI), a FROM naming no loaded graph.
    """
    if reach.updates:
        raise QueryError(
            f"{reach.updates[0]} is an update, refused: kcf runs queries (SELECT, ASK, CONSTRUCT, DESCRIBE) "
            "and never loads or changes a graph",
            file=file,
            line=_line_of(text, UPDATE_WORDS),
        )
    for target in reach.services:
        shown = target if target.startswith("?") else f"<{target}>"
        if not allow_service:
            why = "a query opens no connection unless --allow-service is given"
        elif not target.startswith(SERVICE_SCHEMES):
            why = "a SERVICE endpoint must be an http:// or https:// IRI written in the query"
        else:
            continue
        line = _line_of(text, ("SERVICE",), shown)
        raise QueryError(f"SERVICE {shown} is refused: {why}", file=file, line=line)
    for keyword, targets in (("FROM", reach.from_graphs), ("FROM NAMED", reach.from_named)):
        for target in (target for target in targets if target not in loaded):
            names = ", ".join(f"<{name}>" for name in sorted(loaded)) or "none"
            raise QueryError(
                f"{keyword} <{target}> is refused: it names no loaded graph (FROM and FROM NAMED select "
                f"among the loaded named graphs: {names}; without FROM the query reads the default graph)",
                file=file,
                line=_line_of(text, ("FROM",), f"<{target}>"),
            )


def _line_of(text: str, words: Collection[str], target: str = "") -> int | None:
    """The 1-based line of the first of ``words`` in ``text`` (a keyword, not in a comment or a string):
    the first followed by ``target`` (within two tokens) if there is one, else the first at all."""
    found = tokens(text)
    places = [
        (offset, target in (token[1] for token in found[index + 1 : index + 3]))
        for index, (kind, value, offset) in enumerate(found)
        if kind == "word" and value.upper() in words
    ]
    if not places:
        return None
    offset = next((offset for offset, followed in places if followed), places[0][0])
    return text.count("\n", 0, offset) + 1


def run_sandboxed(
    graph: Graph,
    prepared: Query,
    *,
    bindings: Mapping[Any, Node] | None = None,
    allow_service: bool = False,
    file: str | None = None,
    text: str = "",
) -> Result:
    """Check ``prepared`` with :func:`enforce`, then run it on ``graph`` with ``bindings`` (initBindings)
    and evaluate it completely: a failure (a SERVICE endpoint that does not answer, a bad function argument)
    is raised here, not later while the solutions are read.

    Raises:
        QueryError: the query is refused, or its evaluation fails.
    """
    enforce(
        reach_of_algebra(prepared.algebra),
        loaded=loaded_graphs(graph),
        allow_service=allow_service,
        file=file,
        text=text,
    )
    guard = bounded_service() if allow_service else contextlib.nullcontext()
    try:
        with guard:
            result = graph.query(prepared, initBindings=dict(bindings or {}))
            if result.type == "SELECT":
                result.bindings  # noqa: B018 - evaluates rdflib's lazy solutions now, inside this try
    except Exception as error:  # rdflib raises assorted errors while evaluating (urllib's for a SERVICE)
        raise QueryError(f"query failed: {' '.join(str(error).split())}", file=file) from error
    return result


class ServiceLimit(Exception):
    """An allowed SERVICE call beyond :data:`SERVICE_TIMEOUT_S` or :data:`SERVICE_MAX_BYTES`."""


class _BoundedAnswer:
    """A SERVICE endpoint's HTTP response as rdflib reads it (``status``, ``read()``), read in chunks within
    the deadline and the size bound."""

    def __init__(self, response: Any, url: str, deadline: float, limit: float, max_bytes: int) -> None:
        self.status = response.status
        self._response, self._url, self._deadline = response, url, deadline
        self._limit, self._max_bytes = limit, max_bytes

    def read(self) -> bytes:
        chunks: list[bytes] = []
        size = 0
        while True:
            try:
                chunk = self._response.read(SERVICE_CHUNK)
            except TimeoutError:
                raise ServiceLimit(late(self._url, self._limit)) from None
            if not chunk:
                return b"".join(chunks)
            size += len(chunk)
            if size > self._max_bytes:
                raise ServiceLimit(f"SERVICE <{self._url}> answered more than {self._max_bytes:,} bytes")
            if time.monotonic() > self._deadline:
                raise ServiceLimit(late(self._url, self._limit))
            chunks.append(chunk)


def late(url: str, limit: float) -> str:
    return f"SERVICE <{url}> did not answer within {limit:g} s (kcf.semantic.sandbox.SERVICE_TIMEOUT_S)"


@contextlib.contextmanager
def bounded_service(timeout: float | None = None, max_bytes: int | None = None) -> Iterator[None]:
    """While the block runs, every SERVICE call rdflib makes has a deadline (``timeout`` seconds from now in
    all, default :data:`SERVICE_TIMEOUT_S`) and a size bound (default :data:`SERVICE_MAX_BYTES`).

    rdflib calls ``urllib.request.urlopen`` without a timeout; it is replaced, for the block only, in
    rdflib's evaluation module (one query at a time: the command line does not run queries in threads).
    """
    from urllib.error import URLError

    from rdflib.plugins.sparql import evaluate

    limit = SERVICE_TIMEOUT_S if timeout is None else timeout
    deadline, most = time.monotonic() + limit, SERVICE_MAX_BYTES if max_bytes is None else max_bytes
    original = evaluate.urlopen

    def urlopen(request: Any, *args: Any, **kwargs: Any) -> _BoundedAnswer:
        url = str(getattr(request, "full_url", request)).split("?", 1)[0]
        left = deadline - time.monotonic()
        if left <= 0:
            raise ServiceLimit(late(url, limit))
        try:
            response = original(request, timeout=left)
        except (TimeoutError, URLError) as error:
            if isinstance(error, URLError) and not isinstance(error.reason, TimeoutError):
                raise
            raise ServiceLimit(late(url, limit)) from None
        return _BoundedAnswer(response, url, deadline, limit, most)

    evaluate.urlopen = urlopen  # type: ignore[assignment]
    try:
        yield
    finally:
        evaluate.urlopen = original
