"""Where a repository keeps its descriptions: an on-disk Oxigraph store, or an Oxigraph server.

:class:`EmbeddedGraphs` is a pyoxigraph ``Store`` in ``ROOT/descriptions``. RocksDB lets one process open a
store for writing and says a read-only open beside a writer is undefined, so every access holds an ``flock``
on ``ROOT/lock`` (:mod:`kcf.knowledge.locks`): shared to read (a read-only handle, reopened when a writer has
changed the store since), exclusive to write. Opening the store for writing costs 0.1-0.5 s, so a push does
not: it stages its graph as a file (:mod:`kcf.knowledge.staged`), and the next read imports every staged graph
in one writer session (opened, then closed, so the next process can write). A write is a transaction in
RocksDB's write-ahead log, which survives a killed process. Several processes on one machine may push at
once; they take turns. A ``resident`` store (``kcf serve``) opens it once for writing and holds the exclusive
lock for its lifetime; its requests take turns on a thread lock.

:class:`ServerGraphs` keeps them in an ``oxigraph serve`` process, over the SPARQL 1.1 Protocol and the Graph
Store Protocol: one graph is added with one request (one transaction on the server). Several machines
(several ``kcf serve``) may then share one store.

Both add a graph only if it is absent (nothing is overwritten), and answer SELECT queries with bound
parameters (a ``VALUES`` block of terms written by pyoxigraph, never text the user gave), with a result-size
limit and a deadline checked between solutions.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pyoxigraph

from kcf.errors import KnowledgeError, QueryError
from kcf.knowledge import web
from kcf.knowledge.locks import SERVED_FILE, file_lock
from kcf.knowledge.staged import StagedDescriptions
from kcf.vocabulary import REPOSITORY_NAMESPACES

ANSWER_LIMIT = 512 * 2**20
BULK_WRITE = 10
"""From this many graphs in one write (``put_many``) the store is opened for writing, not staged to."""


def prefix_block() -> str:
    return "".join(f"PREFIX {name}: <{iri}>\n" for name, iri in REPOSITORY_NAMESPACES.items())


def bound_query(text: str, bindings: dict[str, Any]) -> str:
    """``text`` with the prefixes and ``bindings`` as a trailing ``VALUES`` block of pyoxigraph terms, each
    written by pyoxigraph (its N-Triples form escapes every character that could end the term): the bound
    parameters of kcf's own queries. (pyoxigraph's ``substitutions`` evaluate the unbound query first, 200x
    slower here.)"""
    if not bindings:
        return prefix_block() + text
    for term in bindings.values():
        if not isinstance(term, pyoxigraph.NamedNode | pyoxigraph.Literal):
            raise TypeError(f"a bound value is an IRI or a literal, not {type(term).__name__}")
    names = " ".join(f"?{name}" for name in bindings)
    values = " ".join(str(term) for term in bindings.values())
    return f"{prefix_block()}{text}\nVALUES ({names}) {{ ({values}) }}"


def solutions(results: Any, limit: int, deadline: float) -> list[dict[str, Any]]:
    """The rows of pyoxigraph's solutions (variable -> term), at most ``limit``, before ``deadline``."""
    names = [variable.value for variable in results.variables]
    rows: list[dict[str, Any]] = []
    for solution in results:
        if len(rows) >= limit:
            raise QueryError(f"the query has more than {limit} solutions (the result limit)")
        if time.monotonic() > deadline:
            raise QueryError("the query ran over its time limit")
        rows.append({name: solution[name] for name in names if solution[name] is not None})
    return rows


class Handle:
    """The store a write uses, dropped when the write ends (so that a writer never outlives its lock): the
    resident store, or (staged writes) a read-only handle opened on first use, or the writer if needed."""

    def __init__(self, store: Any, writable: bool = True) -> None:
        self.store = store
        self.writable = writable


class EmbeddedGraphs:
    """Descriptions in a pyoxigraph store on disk, every access under an ``flock``.

    Args:
        root: the repository folder.
        resident: open the store once for writing and hold the lock until :meth:`close` (``kcf serve``).
        staged: a push stages its graph as a file, imported into the store by the next read
            (:mod:`kcf.knowledge.staged`); False: a push opens the store for writing (0.1-0.5 s each).
    """

    def __init__(self, root: Path, *, resident: bool = False, staged: bool = True) -> None:
        self.path = root / "descriptions"
        self.lock_path = root / "lock"
        self.generation_path = root / "generation"
        self.store_generation_path = root / "store-generation"
        self.staged = StagedDescriptions(root) if staged else None
        self._thread_lock = threading.RLock()
        self._reader: tuple[str, Any] | None = None
        self._writes = 0
        self._resident: Any = None
        self._resident_lock: contextlib.ExitStack | None = None
        if resident:
            self._resident_lock = contextlib.ExitStack()
            self._resident_lock.enter_context(file_lock(self.lock_path, exclusive=True))
            self._resident = self._open_writer()
            StagedDescriptions(root).import_into(self._resident)
            (root / SERVED_FILE).write_text(str(os.getpid()), encoding="utf-8")

    def close(self) -> None:
        if self._resident is not None:
            self._resident.flush()
        self._resident = self._reader = None
        if self._resident_lock is not None:
            (self.lock_path.parent / SERVED_FILE).unlink(missing_ok=True)
            self._resident_lock.close()
            self._resident_lock = None

    def _open_writer(self) -> Any:
        self._reader = None
        self._bump(self.store_generation_path)  # before the store changes: a killed writer still tells
        try:
            return pyoxigraph.Store(str(self.path))
        except OSError as error:
            raise KnowledgeError(f"cannot open the description store: {error}", file=str(self.path)) from None

    def import_staged(self) -> None:
        """Move the staged graphs into the store (one writer session for all), under the exclusive lock."""
        if self._resident is not None or self.staged is None or not self.staged.pending():
            return  # a resident store has imported them when it opened, and is never staged to
        with self._thread_lock, file_lock(self.lock_path, exclusive=True):
            if self.staged.pending():
                store = self._open_writer()
                self.staged.import_into(store)
                del store  # the only reference: the store closes here, before the lock is released
                self._bump(self.store_generation_path)

    @contextlib.contextmanager
    def reading(self) -> Iterator[Any]:
        """A store to read, consistent for the duration of the block (staged graphs imported first)."""
        if self._resident is not None:
            yield self._resident
            return
        self.import_staged()
        with self._thread_lock, file_lock(self.lock_path, exclusive=False):
            yield self._read_store()

    def _read_store(self) -> Any:
        """The cached read-only store, reopened when a writer has changed the store since (call locked)."""
        if not self.path.is_dir():
            return pyoxigraph.Store()
        generation = self._generation(self.store_generation_path)
        if self._reader is None or self._reader[0] != generation:
            try:
                self._reader = (generation, pyoxigraph.Store.read_only(str(self.path)))
            except OSError as error:
                message = f"cannot read the description store: {error}"
                raise KnowledgeError(message, file=str(self.path)) from None
        return self._reader[1]

    @contextlib.contextmanager
    def writing(self, count: int = 1) -> Iterator[Handle]:
        """A handle to write ``count`` graphs with, under the exclusive lock (the caller's blob writes happen
        inside): staged, or with :data:`BULK_WRITE` graphs or more, straight into the store opened once."""
        if self._resident is not None:
            with self._thread_lock:
                try:
                    yield Handle(self._resident)
                finally:
                    self._writes += 1
            return
        with self._thread_lock, file_lock(self.lock_path, exclusive=True):
            self._bump()  # before anything changes: a writer killed midway still tells readers to reload
            if self.staged is not None:
                self.staged.discard_partial()
            staging = self.staged is not None and count < BULK_WRITE
            handle = Handle(None, writable=False) if staging else Handle(self._open_writer())
            try:
                yield handle
            finally:
                if handle.writable:
                    handle.store = None  # the only reference: the store closes here, before the lock goes
                    self._bump(self.store_generation_path)
                self._bump()

    def _store(self, handle: Handle, writable: bool = False) -> Any:
        """The handle's store: read-only (the cached one) unless ``writable`` is asked for."""
        if writable and not handle.writable:
            handle.store = None  # the read-only handle goes before the writer opens
            handle.store, handle.writable = self._open_writer(), True
        if handle.store is None:
            handle.store = self._read_store()
        return handle.store

    def _bump(self, path: Path | None = None) -> None:
        (path or self.generation_path).write_text(f"{os.getpid()} {time.time_ns()}")

    def generation(self) -> str | None:
        """What changes with every write to the store (a resident store: its own count of writes)."""
        return f"resident {self._writes}" if self._resident is not None else self._generation()

    def _generation(self, path: Path | None = None) -> str:
        try:
            return (path or self.generation_path).read_text()
        except OSError:
            return ""

    def add_graph(self, handle: Handle, name: str, quads: list[Any]) -> bool:
        """Add the graph ``name`` (inside :meth:`writing`): staged, or in one transaction; False if there."""
        if self.contains(handle, name):
            return False
        if self.staged is not None and not handle.writable:
            self.staged.add(name, quads)
        else:
            self._store(handle, writable=True).extend(quads)
        return True

    def contains(self, handle: Handle, name: str) -> bool:
        """True when the graph ``name`` is in the store or staged (inside :meth:`writing`)."""
        if self.staged is not None and self.staged.has(name):
            return True
        return bool(self._store(handle).contains_named_graph(pyoxigraph.NamedNode(name)))

    def has_quad(self, handle: Handle, quad: Any) -> bool:
        """True when ``quad`` is in the store (inside :meth:`writing`; never a staged item's quad)."""
        pattern = (quad.subject, quad.predicate, quad.object, quad.graph_name)
        return bool(list(self._store(handle).quads_for_pattern(*pattern)))

    def replace_graph(self, handle: Handle, name: str, quads: list[Any]) -> None:
        store, graph = self._store(handle, writable=True), pyoxigraph.NamedNode(name)
        if store.contains_named_graph(graph):
            store.remove_graph(graph)
        store.extend(quads)

    def triples(self, name: str) -> list[Any]:
        with self.reading() as store:
            return list(store.quads_for_pattern(None, None, None, pyoxigraph.NamedNode(name)))

    def has_graph(self, name: str) -> bool:
        if self.staged is not None and self.staged.has(name):
            return True
        with self.reading() as store:
            return bool(store.contains_named_graph(pyoxigraph.NamedNode(name)))

    def select(
        self, text: str, bindings: dict[str, Any] | None = None, *, limit: int = 10**7, timeout: float = 30.0
    ) -> list[dict[str, Any]]:
        """The rows of a SELECT query (variable -> pyoxigraph term) over every graph (union default graph)."""
        with self.reading() as store:  # staged graphs are imported first: not the query's time
            deadline = time.monotonic() + timeout
            try:
                results = store.query(bound_query(text, bindings or {}), use_default_graph_as_union=True)
                return solutions(results, limit, deadline)
            except (SyntaxError, OSError, ValueError) as error:
                raise QueryError(f"query failed: {' '.join(str(error).split())[:300]}") from None


class ServerGraphs:
    """Descriptions in an ``oxigraph serve`` process (started by the user, or by a test fixture).

    Args:
        url: the server's base URL (``http://127.0.0.1:7878``).
    """

    def __init__(self, url: str) -> None:
        self.url = url.rstrip("/")
        self._thread_lock = threading.RLock()

    def close(self) -> None:
        return None

    def generation(self) -> str | None:
        """None: other machines write to the server too, so nothing read is kept."""
        return None

    @contextlib.contextmanager
    def writing(self, count: int = 1) -> Iterator[Handle]:
        with self._thread_lock:
            yield Handle(None)

    def _call(self, path: str, body: bytes, content_type: str, accept: str, **query: str) -> web.Answer:
        headers = {"Content-Type": content_type, "Accept": accept}
        answer = web.request(
            web.join(self.url, path, **query), method="POST", body=body, headers=headers, limit=ANSWER_LIMIT
        )
        if answer.status >= 300:
            detail = answer.body[:300].decode("utf-8", "replace")
            raise KnowledgeError(
                f"the description server answered HTTP {answer.status}: {detail}", file=self.url
            )
        return answer

    def add_graph(self, handle: Handle, name: str, quads: list[Any]) -> bool:
        """Add the graph unless it exists, in one update (one transaction on the server: two machines
        pushing the same item at once add it once)."""
        if self.has_graph(name):
            return False
        graph = str(pyoxigraph.NamedNode(name))
        triples = pyoxigraph.serialize([quad.triple for quad in quads], format=pyoxigraph.RdfFormat.N_TRIPLES)
        text = (
            f"INSERT {{ GRAPH {graph} {{\n{triples.decode()}}} }}\n"
            f"WHERE {{ FILTER NOT EXISTS {{ GRAPH {graph} {{ ?s ?p ?o }} }} }}"
        )
        self._call("/update", text.encode(), "application/sparql-update", "*/*")
        return True

    def replace_graph(self, handle: Handle, name: str, quads: list[Any]) -> None:
        body = pyoxigraph.serialize([quad.triple for quad in quads], format=pyoxigraph.RdfFormat.N_TRIPLES)
        headers = {"Content-Type": "application/n-triples"}
        answer = web.request(
            web.join(self.url, "/store", graph=name),
            method="PUT",
            body=body,
            headers=headers,
            limit=ANSWER_LIMIT,
        )
        if answer.status >= 300:
            raise KnowledgeError(f"the description server answered HTTP {answer.status}", file=self.url)

    def triples(self, name: str) -> list[Any]:
        answer = web.request(
            web.join(self.url, "/store", graph=name),
            headers={"Accept": "application/n-triples"},
            limit=ANSWER_LIMIT,
        )
        if answer.status == 404:
            return []
        if answer.status >= 300:
            raise KnowledgeError(f"the description server answered HTTP {answer.status}", file=self.url)
        return list(pyoxigraph.parse(answer.body, format=pyoxigraph.RdfFormat.N_TRIPLES))

    def has_quad(self, handle: Handle, quad: Any) -> bool:
        text = "ASK { GRAPH ?graph { ?subject ?predicate ?object } }"
        bindings = {
            "graph": quad.graph_name,
            "subject": quad.subject,
            "predicate": quad.predicate,
            "object": quad.object,
        }
        answer = self._call(
            "/query",
            bound_query(text, bindings).encode(),
            "application/sparql-query",
            "application/sparql-results+json",
        )
        return bool(answer.json().get("boolean"))

    def contains(self, handle: Handle, name: str) -> bool:
        return self.has_graph(name)

    def has_graph(self, name: str) -> bool:
        text = "ASK { GRAPH ?graph { ?s ?p ?o } }"
        answer = self._call(
            "/query",
            bound_query(text, {"graph": pyoxigraph.NamedNode(name)}).encode(),
            "application/sparql-query",
            "application/sparql-results+json",
        )
        return bool(answer.json().get("boolean"))

    def select(
        self, text: str, bindings: dict[str, Any] | None = None, *, limit: int = 10**7, timeout: float = 30.0
    ) -> list[dict[str, Any]]:
        return solutions(self.raw_query(text, bindings), limit, time.monotonic() + timeout)

    def raw_query(self, text: str, bindings: dict[str, Any] | None = None, union: bool = True) -> Any:
        """The server's answer to a query, as pyoxigraph results (solutions, a boolean, or triples)."""
        body = bound_query(text, bindings or {}).encode()
        accept = "application/sparql-results+json, application/n-triples;q=0.9"
        options = {"union-default-graph": ""} if union else {}
        answer = self._call("/query", body, "application/sparql-query", accept, **options)
        if answer.content_type.startswith("application/n-triples"):
            return pyoxigraph.parse(answer.body, format=pyoxigraph.RdfFormat.N_TRIPLES)
        return pyoxigraph.parse_query_results(answer.body, format=pyoxigraph.QueryResultsFormat.JSON)
