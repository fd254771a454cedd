"""The knowledge repository: learned Q-tables with their descriptions, shared between robot types.

``Repository.open(PATH_OR_URL)`` gives the same API whatever runs it: a folder (the embedded default, nothing
to start), a folder whose descriptions live in an ``oxigraph serve`` (``description_server=``), or the URL
of a ``kcf serve`` (:class:`kcf.knowledge.client.RemoteRepository`). A folder holds ``blobs/``
(content-addressed ``.npz`` files, :mod:`kcf.knowledge.blobs`), ``descriptions/`` (a pyoxigraph store, one
named graph per item, :mod:`kcf.knowledge.description`) and the ``lock`` that lets several processes push
at once.

A push (:meth:`Repository.put`) checks the description, resolves the agent type and the task on the
repository's ontologies, checks the blob against their spaces in a staged file, then, under the lock, renames
the blob into place and adds the description's graph (staged as one file, renamed into place; the next read
imports it into the store in one transaction): a push killed at any point leaves no item half there (a blob
without description is no item; a description is only ever added after its blob).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pyoxigraph
from numpy.typing import NDArray

from kcf.errors import KnowledgeError, QueryError
from kcf.knowledge.blobs import BlobStore
from kcf.knowledge.curve import read_curve
from kcf.knowledge.decode import item_from_triples
from kcf.knowledge.description import item_quads
from kcf.knowledge.graphs import EmbeddedGraphs, ServerGraphs, prefix_block, solutions
from kcf.knowledge.item import Item, ItemDescription, ItemNotFound, check_id, description_from_json
from kcf.knowledge.lineage import Lineage, lineage_steps, tree
from kcf.knowledge.locks import within
from kcf.knowledge.select import Choice, Summary, rank
from kcf.sim.qtable import describe
from kcf.vocabulary import ITEM_PREFIX, KCF, KNOWLEDGE_UPLOAD_LIMIT, ONTOLOGY_GRAPH

QUERY_DIR = Path(__file__).resolve().parent / "queries"
RESULT_LIMIT = 10_000
"""Most solutions a user query returns (``kcf knowledge query``, ``/sparql``)."""
QUERY_TIMEOUT = 10.0  # seconds a user query may run (the caller stops waiting then; Repository.query)


def repository_query(name: str) -> str:
    """The text of ``kcf/knowledge/queries/NAME.rq``."""
    return (QUERY_DIR / f"{name}.rq").read_text(encoding="utf-8")


class Repository:
    """A knowledge repository in a folder (see the module docstring).

    Args:
        root: the folder (created on the first push).
        kb: the knowledge base whose ontologies give the agents' and tasks' spaces (default: the shipped one).
        max_upload_bytes: the largest blob accepted.
        description_server: the URL of an ``oxigraph serve`` holding the descriptions (default: embedded).
        resident: hold the store open and locked for this object's lifetime (``kcf serve``).
        staged_writes: a push stages its description, imported by the next read (fast; the default); False:
            each push opens the store for writing (:class:`kcf.knowledge.graphs.EmbeddedGraphs`).
    """

    def __init__(
        self,
        root: str | Path,
        *,
        kb: Any = None,
        max_upload_bytes: int = KNOWLEDGE_UPLOAD_LIMIT,
        description_server: str | None = None,
        resident: bool = False,
        staged_writes: bool = True,
    ) -> None:
        if kb is None:
            from kcf.semantic.oitm import load_knowledge_base

            kb = load_knowledge_base()
        self.root = Path(root)
        self.kb = kb
        self.blobs = BlobStore(self.root, max_upload_bytes)
        self.graphs: EmbeddedGraphs | ServerGraphs = (
            ServerGraphs(description_server)
            if description_server
            else EmbeddedGraphs(self.root, resident=resident, staged=staged_writes)
        )
        self._listing: tuple[str | None, list[Summary]] | None = None
        self._agent_names = {agent.iri: name for name, agent in kb.agent_types.items()}
        self._task_names = {task.iri: name for name, task in kb.tasks.items()}

    @classmethod
    def open(cls, location: str | Path, **options: Any) -> Any:
        """The repository at ``location``: a folder, or the ``http(s)://`` URL of a ``kcf serve``."""
        from kcf.knowledge.web import is_url

        if isinstance(location, str) and is_url(location):
            from kcf.knowledge.client import RemoteRepository

            return RemoteRepository(location, **{k: v for k, v in options.items() if k in ("token", "kb")})
        return cls(location, **options)

    def close(self) -> None:
        self.graphs.close()

    def __enter__(self) -> Repository:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @functools.cached_property
    def ontology_fingerprint(self) -> str:
        from kcf.semantic.cache import cache_key

        return cache_key(Path(self.kb.directory), self.kb.reasoner) or ""

    def put(self, blob: bytes | Path, description: ItemDescription | dict[str, Any]) -> Item:
        """Store a learned Q-table with its description; returns the item (the stored one if already there).

        Raises:
            KnowledgeError: a bad description (unknown agent or task, a source not in the repository), a blob
                over the limit or not a finite float32 table of the agent's and task's spaces. Nothing stored.
        """
        return self.put_many([(blob, description)])[0]

    def put_many(self, pushes: Iterable[tuple[bytes | Path, ItemDescription | dict[str, Any]]]) -> list[Item]:
        """Store several items under one hold of the write lock (a source may be an earlier item).

        Every blob and description is checked before anything is stored: one bad item stores none.
        """
        prepared: list[tuple[Item, Path, list[Any]]] = []
        try:
            for blob, description in pushes:
                batch = {item.id for item, _, _ in prepared}
                prepared.append(self._prepare(blob, description, batch))
            with self.graphs.writing(len(prepared)) as handle:
                self._recover(handle)
                self._ensure_ontologies(handle)
                added = []
                for item, staged, quads in prepared:
                    self.blobs.commit(item.id, staged)
                    added.append(self.graphs.add_graph(handle, ITEM_PREFIX + item.id, quads))
                    self.blobs.described(item.id)
        finally:
            for _, staged, _ in prepared:
                staged.unlink(missing_ok=True)
        return [item if new else self.get(item.id) for (item, _, _), new in zip(prepared, added, strict=True)]

    def _prepare(
        self, blob: bytes | Path, description: ItemDescription | dict[str, Any], batch: set[str]
    ) -> tuple[Item, Path, list[Any]]:
        """The item, its checked blob staged, and its description's quads."""
        if isinstance(description, dict):
            description = description_from_json(description)
        data = blob.read_bytes() if isinstance(blob, Path) else blob
        agent, task = self.kb.agent(description.agent), self.kb.task(description.task)
        for source in description.derived_from:
            if source.item not in batch and not self.graphs.has_graph(ITEM_PREFIX + source.item):
                raise KnowledgeError("the source item is not in the repository", element=source.item)
        item_id, staged = self.blobs.stage(data, agent=agent, task=task, grid_size=description.grid_size)
        layout = describe(agent, task, description.grid_size)
        ordered = ItemDescription(
            **{
                **description.__dict__,
                "derived_from": tuple(sorted(description.derived_from, key=lambda d: (d.item, d.mapping))),
                "ontology_fingerprint": description.ontology_fingerprint or self.ontology_fingerprint,
            }
        )
        item = Item(item_id, ordered, len(data), tuple(layout["actions"]), tuple(layout["slots"]))
        return item, staged, item_quads(item, agent.iri, task.iri)

    def recover(self) -> list[str]:
        """Undo what interrupted pushes left (a blob without description, staged files); one line each."""
        with self.graphs.writing() as handle:
            return self._recover(handle)

    def _recover(self, handle: Any) -> list[str]:
        return self.blobs.recover(lambda item_id: self.graphs.contains(handle, ITEM_PREFIX + item_id))

    def _ensure_ontologies(self, handle: Any) -> None:
        """Load the ontologies (closed) into :data:`ONTOLOGY_GRAPH` unless the same ones are there."""
        fingerprint = self.ontology_fingerprint
        marker = pyoxigraph.Quad(
            pyoxigraph.NamedNode(ONTOLOGY_GRAPH),
            pyoxigraph.NamedNode(KCF + "ontologyFingerprint"),
            pyoxigraph.Literal(fingerprint),
            pyoxigraph.NamedNode(ONTOLOGY_GRAPH),
        )
        if fingerprint and self.graphs.has_quad(handle, marker):
            return
        from kcf.semantic.rules import closed_graph_ntriples

        triples = pyoxigraph.parse(
            closed_graph_ntriples(self.kb.graph), format=pyoxigraph.RdfFormat.N_TRIPLES
        )
        quads = [pyoxigraph.Quad(t.subject, t.predicate, t.object, marker.graph_name) for t in triples]
        self.graphs.replace_graph(handle, ONTOLOGY_GRAPH, [*quads, marker])

    def get(self, item_id: str) -> Item:
        """The item ``item_id`` (its description).

        Raises:
            KnowledgeError: not an id, no such item, or a malformed description.
        """
        triples = self.graphs.triples(ITEM_PREFIX + check_id(item_id))
        if not triples:
            raise ItemNotFound("no such item in the repository", element=item_id)
        return item_from_triples(item_id, triples, self._agent_names, self._task_names)

    def blob(self, item_id: str) -> bytes:
        """The item's blob, its SHA-256 checked."""
        self.get(item_id)
        return self.blobs.read(item_id)

    def load(self, item_id: str) -> NDArray[np.float32]:
        """The item's Q-table (pull): hash, layout and values checked against the ontologies' spaces."""
        item = self.get(item_id)
        description = item.description
        agent, task = self.kb.agent(description.agent), self.kb.task(description.task)
        return self.blobs.load(item_id, agent=agent, task=task, grid_size=description.grid_size)

    def list(
        self, agent: str | None = None, task: str | None = None, run_key: str | None = None
    ) -> list[Summary]:
        """Every item (of ``agent``, in ``task``, learned by the run ``run_key``, when given), best first.

        The embedded store keeps the listing in memory until the next write (any process's) changes it.
        """
        generation = self.graphs.generation()
        if generation is None or self._listing is None or self._listing[0] != generation:
            rows = self.graphs.select(repository_query("items"))
            self._listing = (generation, [self._summary(row) for row in rows])
        if agent is None and task is None and run_key is None:
            return list(self._listing[1])
        agent_name = self.kb.agent(agent).name if agent is not None else None
        task_name = self.kb.task(task).name if task is not None else None
        return [
            summary
            for summary in self._listing[1]
            if agent_name in (None, summary.agent)
            and task_name in (None, summary.task)
            and run_key in (None, summary.run_key)
        ]

    def _summary(self, row: dict[str, Any]) -> Summary:
        value = {name: term.value for name, term in row.items()}
        sources = tuple(sorted(s.rpartition(":")[2] for s in value.get("sources", "").split()))
        return Summary(
            value["item"].rpartition(":")[2],
            self._agent_names.get(value["agent"], value["agent"]),
            self._task_names.get(value["task"], value["task"]),
            int(value["grid"]),
            int(value["seed"]),
            int(value["episodes"]),
            float(value["mean"]),
            int(float(value["learned"])),
            int(value["size"]),
            value["label"],
            sources,
            value["runKey"],
            int(value["position"]),
        )

    def select(self, agent: str, task: str, grid_size: int = 7, limit: int | None = None) -> list[Choice]:
        """Knowledge for ``agent`` observing ``task``: its own if known, else others' via OITM, best first."""
        self.kb.agent(agent), self.kb.task(task)
        deepest = (
            max(self.kb.action_hierarchy.levels.values(), default=0) + 1,
            max(self.kb.state_hierarchy.levels.values(), default=0) + 1,
        )
        return rank(self.list(), agent, task, grid_size, self.kb.resolve, deepest, limit)

    def lineage(self, item_id: str, depth: int = 64, max_nodes: int = 10_000) -> Lineage:
        """The derivation tree of ``item_id`` (sources, their sources...), ``depth`` levels at most, every
        step read by one query (``queries/lineage_steps.rq``).

        Raises:
            KnowledgeError: the tree has more than ``max_nodes`` nodes (items derived from many items, each
                from many more: the tree of a DAG can grow exponentially).
        """
        by_id = {summary.id: summary for summary in self.list()}
        if check_id(item_id) not in by_id:
            raise ItemNotFound("no such item in the repository", element=item_id)
        bound = {"item": pyoxigraph.NamedNode(ITEM_PREFIX + item_id)}
        rows = self.graphs.select(repository_query("lineage_steps"), bound)
        return tree(item_id, by_id, lineage_steps(rows), depth, max_nodes)

    def query(
        self, text: str, *, limit: int = RESULT_LIMIT, timeout: float = QUERY_TIMEOUT, bounded: bool = True
    ) -> dict[str, Any]:
        """A read-only SPARQL query over the descriptions and the ontologies, as SPARQL 1.1 JSON results.

        pyoxigraph cannot cancel a query: ``bounded``, an embedded query runs in a worker thread given up at
        ``timeout`` (:func:`kcf.knowledge.locks.within`); else checked between solutions (``kcf serve``).

        Raises:
            QueryError: an update, a SERVICE, a FROM naming no graph of the repository, a syntax error, more
                than ``limit`` solutions or longer than ``timeout`` seconds.
        """
        from kcf.semantic.sandbox import enforce, reach_of_text

        reach = reach_of_text(text)
        named = [*reach.from_graphs, *reach.from_named]
        loaded = {name for name in named if self.graphs.has_graph(name)}
        enforce(reach, loaded=loaded, text=text)
        if isinstance(self.graphs, ServerGraphs):
            deadline = time.monotonic() + timeout
            return results_json(self.graphs.raw_query(text, union=not named), limit, deadline)

        def evaluate() -> dict[str, Any]:
            with self.graphs.reading() as store:
                deadline = time.monotonic() + timeout
                try:
                    results = store.query(prefix_block() + text, use_default_graph_as_union=not named)
                except (SyntaxError, OSError, ValueError) as error:
                    raise QueryError(f"query failed: {' '.join(str(error).split())[:300]}") from None
                return results_json(results, limit, deadline)

        self.graphs.import_staged()  # staged pushes are imported first: not the query's time
        return within(evaluate, timeout) if bounded else evaluate()

    def verify(self) -> list[str]:
        """Recheck every item: its description reads, its blob is there, hashes to its id and fits its spaces
        (and its learning curve, if it holds one, is sound).

        Returns:
            one line per problem (empty: all is well).
        """
        self.recover()
        problems = []
        summaries = self.list()
        for summary in summaries:
            try:
                self.load(summary.id)
                read_curve(self.blobs.path(summary.id))
                for source in summary.derived_from:
                    self.get(source)
            except KnowledgeError as error:
                problems.append(f"item {summary.id}: {error}")
        described = {summary.id for summary in summaries}
        problems += [
            f"blob {blob_id}: no description names it (a push stopped before it was described)"
            for blob_id in self.blobs.ids()
            if blob_id not in described
        ]
        return problems


def term_json(term: Any) -> dict[str, str]:
    """A pyoxigraph term as a SPARQL 1.1 JSON results binding."""
    if isinstance(term, pyoxigraph.NamedNode):
        return {"type": "uri", "value": term.value}
    if isinstance(term, pyoxigraph.BlankNode):
        return {"type": "bnode", "value": term.value}
    binding = {"type": "literal", "value": term.value}
    if term.language:
        binding["xml:lang"] = term.language
    elif term.datatype.value != "http://www.w3.org/2001/XMLSchema#string":
        binding["datatype"] = term.datatype.value
    return binding


def results_json(results: Any, limit: int, deadline: float) -> dict[str, Any]:
    """pyoxigraph query results as SPARQL 1.1 JSON results (a CONSTRUCT: its triples as s/p/o rows)."""
    if isinstance(results, pyoxigraph.QueryBoolean):
        return {"head": {}, "boolean": bool(results)}
    if isinstance(results, pyoxigraph.QuerySolutions):
        names = [variable.value for variable in results.variables]
        rows = solutions(results, limit, deadline)
        return {
            "head": {"vars": names},
            "results": {"bindings": [{k: term_json(v) for k, v in row.items()} for row in rows]},
        }
    triples: Iterable[Any] = results
    rows = []
    for triple in triples:
        if len(rows) >= limit:
            raise QueryError(f"the query has more than {limit} triples (the result limit)")
        if time.monotonic() > deadline:
            raise QueryError("the query ran over its time limit")
        rows.append(
            {
                "subject": term_json(triple.subject),
                "predicate": term_json(triple.predicate),
                "object": term_json(triple.object),
            }
        )
    return {"head": {"vars": ["subject", "predicate", "object"]}, "results": {"bindings": rows}}
