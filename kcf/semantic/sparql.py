"""Load the SPARQL queries of ``queries/`` by name and run them with bound parameters.

Every query file gets ``queries/prefixes.rq`` prepended (the one place the prefixes live); an error's line
number refers to the query file itself. Parameters are passed with rdflib's ``initBindings``, never formatted
into the query text.

>>> query = load_query("agent_types")
>>> query.path.name
'agent_types.rq'
>>> "?agentName" in query.variables
True
"""

from __future__ import annotations

import functools
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from pyparsing import ParseBaseException
from rdflib import Graph, Variable
from rdflib.plugins.sparql import prepareQuery
from rdflib.plugins.sparql.sparql import Query
from rdflib.query import Result
from rdflib.term import Node

from kcf.errors import QueryError
from kcf.paths import QUERY_DIR
from kcf.vocabulary import PREFIX_FILE


@dataclass(frozen=True)
class LoadedQuery:
    """A parsed query file.

    Attributes:
        path: the ``.rq`` file.
        text: its text (without the shared prefixes).
        prepared: the rdflib prepared query (shared prefixes included).
        variables: the projected variable names, in order, with their ``?``.
    """

    path: Path
    text: str
    prepared: Query
    variables: tuple[str, ...]


def prefix_block(query_dir: Path | None = None) -> str:
    """The shared ``PREFIX`` lines (``queries/prefixes.rq``)."""
    return read_query_text((query_dir or QUERY_DIR) / PREFIX_FILE, "cannot read the shared prefixes")


def read_query_text(path: Path, failure: str = "cannot read query") -> str:
    """The text of a query file, which SPARQL wants in UTF-8.

    Raises:
        QueryError: the file cannot be read (``failure: why``), or is not UTF-8 (with the line of the first
            byte that is not).
    """
    try:
        data = path.read_bytes()
    except OSError as err:
        raise QueryError(f"{failure}: {err}", file=str(path)) from err
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        message = f"not UTF-8 text (byte 0x{data[err.start]:02x}); save the query file as UTF-8"
        raise QueryError(message, file=str(path), line=line) from None


def prefix_map(query_dir: Path | None = None) -> dict[str, str]:
    """The shared prefixes as ``{prefix: namespace}``.

    >>> prefix_map()["agt"]
    'https://w3id.org/kcf/agents#'
    """
    return dict(
        re.findall(r"^\s*PREFIX\s+([\w-]*):\s*<([^>]*)>", prefix_block(query_dir), flags=re.MULTILINE)
    )


def resolve_query_path(name_or_path: str | Path, query_dir: Path | None = None) -> Path:
    """``action_mapping`` (or ``action_mapping.rq``) -> ``queries/action_mapping.rq``; an existing path is
    returned as it is; ``queries/NAME.rq`` that is not a file here is the shipped one, but a path in any other
    folder is never replaced by a shipped query of the same name.

    Raises:
        QueryError: no such file, or no such query in ``queries/`` (the known ones listed).
    """
    candidate = Path(name_or_path)
    if candidate.suffix == ".rq" and candidate.is_file():
        return candidate
    if len(candidate.parts) > 1 and candidate.parent not in (Path("queries"), query_dir or QUERY_DIR):
        raise QueryError("no such query file", file=str(candidate))
    directory = query_dir or QUERY_DIR
    named = directory / (candidate.name if candidate.suffix == ".rq" else f"{candidate.name}.rq")
    if named.is_file():
        return named
    known = sorted(path.stem for path in directory.glob("*.rq") if path.name != PREFIX_FILE)
    raise QueryError(f"no query {str(name_or_path)!r}; known: {', '.join(known)}", file=str(candidate))


def load_query(name_or_path: str | Path, query_dir: Path | None = None) -> LoadedQuery:
    """Read and parse a query file (by name in ``queries/`` or by path).

    Raises:
        QueryError: the file is missing or does not parse (with the line, counted in the file itself).
    """
    path = resolve_query_path(name_or_path, query_dir)
    text = read_query_text(path)
    prepared = parse_query_text(text, prefix_block(query_dir), str(path))
    variables = tuple(f"?{variable}" for variable in getattr(prepared.algebra, "PV", []) or [])
    return LoadedQuery(path=path, text=text, prepared=prepared, variables=variables)


def parse_query_text(text: str, prefixes: str, file: str) -> Query:
    """rdflib's parse of ``text`` after the ``prefixes`` block.

    Raises:
        QueryError: an update (refused by name: :func:`kcf.semantic.sandbox.enforce`), or a text that does
            not parse (with the line, counted in ``text`` itself).
    """
    from kcf.semantic.sandbox import Reach, enforce, update_forms

    head = prefixes + ("\n" if prefixes and not prefixes.endswith("\n") else "")
    try:
        return prepare_query(head + text)
    except ParseBaseException as err:
        forms = update_forms(head + text)
        if forms:
            enforce(Reach(updates=forms), file=file, text=text)
        line = max(1, err.lineno - head.count("\n"))
        raise QueryError(f"SPARQL syntax error at column {err.col}: {err.msg}", file=file, line=line) from err
    except Exception as err:  # rdflib's algebra translation: unknown prefix, bad aggregate...
        raise QueryError(f"invalid SPARQL: {err}", file=file, line=_guess_line(text, str(err))) from err


@functools.lru_cache(maxsize=256)
def prepare_query(text: str) -> Query:
    """rdflib's parse of a full query text, cached by the text: parsing (pyparsing) costs about as much as
    running a mapping query, and every load, resolve and ``kcf validate`` (its syntax check, then its run)
    reads the same files."""
    return prepareQuery(text)


def _guess_line(text: str, message: str) -> int | None:
    """The first line of ``text`` containing the prefixed name an rdflib message complains about, if any."""
    match = re.search(r"[Pp]refix\s*:?\s*['\"]?([\w-]+)", message)
    if not match:
        return None
    for number, line in enumerate(text.splitlines(), start=1):
        if re.search(rf"(^|[^\w]){re.escape(match.group(1))}:", line) and not line.lstrip().startswith("#"):
            return number
    return None


def run_query(
    graph: Graph,
    query: LoadedQuery | str | Path,
    bindings: Mapping[str, Node] | None = None,
    *,
    allow_service: bool = False,
) -> Result:
    """Run ``query`` on ``graph`` with ``bindings`` (variable name without ``?`` -> RDF term) as initBindings,
    inside the rules of :mod:`kcf.semantic.sandbox` (no file read, no connection opened).

    Raises:
        QueryError: the query reaches beyond ``graph`` (FROM, SERVICE unless ``allow_service``), or a
            binding names no variable of the query, or evaluation fails.
    """
    from kcf.semantic.sandbox import run_sandboxed

    loaded = query if isinstance(query, LoadedQuery) else load_query(query)
    init = {Variable(name.lstrip("?")): value for name, value in (bindings or {}).items()}
    where = {"file": str(loaded.path), "text": loaded.text}
    return run_sandboxed(graph, loaded.prepared, bindings=init, allow_service=allow_service, **where)


def rows(
    graph: Graph,
    query: LoadedQuery | str | Path,
    bindings: Mapping[str, Node] | None = None,
) -> list[dict[str, Node | None]]:
    """The solutions of a SELECT query as dicts ``{variable name: term or None}``.

    Raises:
        QueryError: the query is not a SELECT query (ASK, CONSTRUCT and DESCRIBE have no solution rows).
    """
    result = run_query(graph, query, bindings)
    if result.type != "SELECT":
        path = query.path if isinstance(query, LoadedQuery) else query
        raise QueryError(f"expected a SELECT query, not {result.type}", file=str(path))
    names = [str(variable) for variable in result.vars or []]
    return [dict(zip(names, row, strict=True)) for row in result]
