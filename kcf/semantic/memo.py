"""Work done once a process on the same input: a parsed ontology file, a closed graph.

One process often reads the same unchanged files and closes the same graph again: ``kcf serve`` and a Ray
worker over many requests or runs, a notebook or a script that calls the library or ``kcf.cli.main`` in a
loop, ``kcf validate`` on a folder that ``kcf diff`` read a moment before (and the tests, a thousand times
over). :class:`TripleMemo` keeps such results by a key of their whole input, in the order last used, up to
a number of triples in all (:data:`MEMO_TRIPLES`), and hands out copies, so no caller ever sees another's
changes. It is in memory only: the closure cache on disk (:mod:`kcf.semantic.cache`) is what spans
processes.

>>> memo = TripleMemo(max_triples=10)
>>> memo.put("a", "value of a", 6), memo.put("b", "value of b", 6)  # 12 triples: the least recently used goes
(True, True)
>>> memo.get("a") is None, memo.get("b")
(True, 'value of b')
>>> memo.put("huge", "not kept", 11), memo.get("huge")  # larger than the whole memo
(False, None)
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import TYPE_CHECKING, Generic, TypeVar

if TYPE_CHECKING:  # rdflib is imported by the work itself: a warm command line never loads it
    from rdflib import Graph

Value = TypeVar("Value")

MEMO_TRIPLES = 50_000
"""Most triples one memo keeps (its inputs and results counted): about 60 MB of rdflib graphs (1.2 KB a
triple), some thirty closures of the shipped ontologies (every object kept is walked by Python's full
garbage collections)."""


class TripleMemo(Generic[Value]):
    """Values by key, least recently used first out once they hold more than ``max_triples`` triples."""

    def __init__(self, max_triples: int = MEMO_TRIPLES) -> None:
        self.max_triples = max_triples
        self._entries: OrderedDict[Hashable, tuple[Value, int]] = OrderedDict()
        self._held = 0
        self._lock = threading.Lock()  # kcf serve's threads share a process

    def get(self, key: Hashable) -> Value | None:
        """The value kept for ``key`` (now the most recently used), or None."""
        with self._lock:
            entry = self._entries.get(key)
            if entry is None:
                return None
            self._entries.move_to_end(key)
            return entry[0]

    def put(self, key: Hashable, value: Value, triples: int) -> bool:
        """Keep ``value`` (of ``triples`` triples) for ``key``; whether it is kept (one larger than the whole
        memo is not)."""
        if triples > self.max_triples:
            return False
        with self._lock:
            old = self._entries.pop(key, None)
            self._held -= old[1] if old is not None else 0
            self._entries[key] = (value, triples)
            self._held += triples
            while self._held > self.max_triples:
                _, (_, size) = self._entries.popitem(last=False)
                self._held -= size
        return True

    def clear(self) -> None:
        with self._lock:
            self._entries.clear()
            self._held = 0


def closed_once(memo: TripleMemo[Graph], graph: Graph, close: Callable[[Graph], Graph]) -> Graph:
    """``close(graph)``, computed once for a graph of the same content (:func:`graph_key`) while ``memo``
    keeps it: a copy of the kept closure each call, so a caller may change what it gets."""
    key = graph_key(graph)
    kept = memo.get(key) if key is not None else None
    if kept is None:
        kept = close(graph)
        if key is None or not memo.put(key, settled(kept), len(graph) + len(kept)):
            return kept  # nobody else holds it: no copy
    return copy_graph(kept)


def copy_graph(graph: Graph) -> Graph:
    """A new graph with the triples and exactly the prefixes of ``graph`` (rdflib's defaults only where
    ``graph`` has them: a file that binds ``xs:`` keeps ``xs:``)."""
    from rdflib import Graph

    copy = Graph(bind_namespaces="none")
    copy += graph
    for prefix, namespace in graph.namespaces():
        copy.bind(prefix, namespace, override=True, replace=True)
    return copy


def settled(graph: Graph) -> Graph:
    """``graph`` with its namespace manager made (rdflib makes it at first use, writing the default prefixes
    into the store): a kept graph is only read after, also by threads copying it at once."""
    _ = graph.namespace_manager
    return graph


def graph_key(graph: Graph) -> Hashable | None:
    """A key of ``graph``'s whole content, its triples and its prefixes (blank nodes by their labels: two
    parses of one unchanged file give the same ones, :mod:`kcf.semantic.syntax`); None for a graph too
    large to keep."""
    from rdflib import Literal

    if len(graph) > MEMO_TRIPLES // 2:
        return None
    def term_key(term: object) -> object:  # rdflib: "x"@EN == "x"@en; not here
        return (term, term.language) if isinstance(term, Literal) and term.language else term

    triples = frozenset((term_key(s), p, term_key(o)) for s, p, o in graph)
    return triples, frozenset(graph.namespaces())
