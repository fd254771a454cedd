"""A disk cache of the knowledge base: the ontologies closed under reasoning and what was read from them, so
that a warm ``kcf agents`` or ``kcf resolve`` neither reasons nor runs SPARQL (nor imports rdflib).

An entry is one text file, ``CACHE_DIR/knowledge-base/KEY.json``. :func:`cache_key` is the SHA-256 of every
input that decides its content: the ``--root`` option, the catalog and every file the catalog maps (path and
bytes: a file reached through ``owl:imports`` is always in the catalog), the query files, the reasoner, the
installed versions of rdflib, owlrl, owlready2 and pyoxigraph, the kcf version and the source of the
semantic stage. Edit any of them, or choose another reasoner, and the key changes: the entry is built again.

An entry (:class:`~kcf.semantic.cache_entry.CacheEntry`) holds what the readers derived (agent types, tasks,
class hierarchies), the rows of the two mapping queries for every pair of agent types and of tasks
(:func:`mapping_rows`, answered by Oxigraph: the same query files, in milliseconds where rdflib takes
seconds), and the closed graph itself, turned back into an rdflib graph only when something asks for it
(``kcf query``).

Writes are atomic (:func:`kcf.fileio.atomic_write`: a temporary file renamed into place), so two processes
building one entry at once each write a whole file and the last rename wins. On read an entry is untrusted
input: no pickle, but a first line of JSON (format, key, SHA-256 of the body), then the body as JSON,
checked field by field. A truncated, edited or foreign entry is a cache miss (built again), never an error.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import json
import re
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

import kcf
from kcf.errors import KcfError
from kcf.model import AgentType, TaskSpec
from kcf.paths import QUERY_DIR
from kcf.semantic.cache_entry import MAPPING_QUERIES, CacheEntry, Row, decode, encode, graph_record
from kcf.semantic.catalog import read_catalog
from kcf.semantic.hierarchy import ClassHierarchy
from kcf.vocabulary import CATALOG_NAME

if TYPE_CHECKING:
    from rdflib import Graph

    from kcf.semantic.ontology import OntologySet

FORMAT = "kcf knowledge-base cache"
VERSION = 1
"""Bumped whenever the layout of an entry changes (old entries then become misses)."""
SUBDIR = "knowledge-base"
MAX_ENTRIES = 32
"""Older entries beyond this many are deleted when a new one is written."""
LIBRARIES = ("rdflib", "owlrl", "owlready2", "pyoxigraph")
"""The libraries whose version is part of the key (parsing, the two reasoners, the mapping queries)."""
BASE_MODULES = ("__init__.py", "model.py", "vocabulary.py")
"""The kcf modules outside the semantic stage whose source is part of the key (with all of the stage's)."""


class KnowledgeBaseLike(Protocol):
    """What the cache needs of a knowledge base: :class:`kcf.semantic.oitm.KnowledgeBase`, which this module
    does not import (oitm imports this one)."""

    reasoner: str
    agent_types: dict[str, AgentType]
    tasks: dict[str, TaskSpec]
    action_hierarchy: ClassHierarchy
    state_hierarchy: ClassHierarchy

    @property
    def graph(self) -> Graph: ...

    def use_mapping_rows(self, found: dict[str, list[Row]]) -> None: ...


Base = TypeVar("Base", bound=KnowledgeBaseLike)


def load_cached(
    directory: Path,
    reasoner: str,
    cache_dir: Path,
    build: Callable[[Path, str, str | None], Base],
    restore: Callable[..., Base],
    root: str | None = None,
) -> Base:
    """The knowledge base of ``directory`` under ``reasoner`` from its entry in ``cache_dir``; without a
    usable entry, ``build(directory, reasoner)`` and store it. Cold or warm, the base then answers the
    mapping queries from the entry's rows.

    Args:
        directory: the ontology folder.
        reasoner: the reasoner's name.
        cache_dir: the cache folder (entries go to its ``knowledge-base/`` subfolder).
        build: loads and reasons without a cache (:func:`kcf.semantic.oitm.build_knowledge_base`), given the
            folder, the reasoner and the root file.
        restore: makes a base from its parts (:class:`kcf.semantic.oitm.KnowledgeBase`); its ontologies and
            graph are given as functions, called only if something asks for them.
        root: the root file (``--root``; None: found through the catalog).
    """
    key = cache_key(directory, reasoner, root)
    entry = read_entry(cache_dir, key) if key else None
    if entry is None:
        base = build(directory, reasoner, root)
        entry = entry_of(base)
        if key:
            write_entry(cache_dir, key, entry)
    else:
        ontologies: Callable[[], OntologySet] = functools.partial(_load_ontologies, directory, root)
        parts = (entry.agent_types, entry.tasks, entry.action_hierarchy, entry.state_hierarchy)
        base = restore(ontologies, entry.graph, reasoner, *parts, directory)
    base.use_mapping_rows(entry.mapping_rows)
    return base


def entry_of(base: Any) -> CacheEntry:
    """What the cache keeps of a knowledge base built without it: what its readers derived, every pair's
    mapping rows and its closed graph."""
    parts = (base.agent_types, base.tasks, base.action_hierarchy, base.state_hierarchy)
    return CacheEntry(base.reasoner, *parts, mapping_rows(base.graph), graph_record(base.graph))


def _load_ontologies(directory: Path, root: str | None) -> OntologySet:
    from kcf.semantic.ontology import load_ontologies  # rdflib: only when the files are asked for

    return load_ontologies(directory, root)


def cache_key(directory: Path, reasoner: str, root: str | None = None) -> str | None:
    """The SHA-256 (hex) of every input of a knowledge base of ``directory`` closed under ``reasoner``,
    loaded from ``root`` (None: the root the catalog's files give, so they decide it).

    None when the inputs cannot be read (no folder, no catalog, a malformed catalog): the caller then loads
    without the cache and reports the problem as usual.
    """
    try:
        catalog = directory / CATALOG_NAME
        ontologies = {catalog.resolve(), *read_catalog(catalog).values()}
        if root is not None:
            ontologies.add((directory / root).resolve())
        package = Path(kcf.__file__).parent
        code = [*sorted(Path(__file__).parent.glob("*.py")), *(package / name for name in BASE_MODULES)]
        inputs: list[list[str]] = [
            ["format", f"{FORMAT} {VERSION}"],
            ["kcf", kcf.__version__],
            ["reasoner", reasoner],
            ["root", str(root)],
            *([library, installed_version(library)] for library in LIBRARIES),
            *([str(path), file_digest(path)] for path in sorted(ontologies)),
            *([str(path), file_digest(path)] for path in sorted(QUERY_DIR.glob("*.rq"))),
            *([str(path), file_digest(path)] for path in code),
        ]
    except (OSError, KcfError):
        return None
    return hashlib.sha256(json.dumps(inputs).encode("utf-8")).hexdigest()


def file_digest(path: Path) -> str:
    """The SHA-256 (hex) of a file's bytes, or ``missing``."""
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except FileNotFoundError:
        return "missing"


def installed_version(name: str) -> str:
    """The installed version of a distribution, from its ``NAME-VERSION.dist-info`` folder beside the package
    (``importlib.metadata`` would add ~0.1 s to every warm start), ``unknown`` or ``absent``."""
    spec = importlib.util.find_spec(name)
    if spec is None or spec.origin is None:
        return "absent"
    site = Path(spec.origin).parent.parent
    for info in site.glob(f"{name}-*.dist-info"):
        found = re.fullmatch(rf"{re.escape(name)}-(\d[^-]*)\.dist-info", info.name)
        if found:
            return found.group(1)
    return "unknown"


def entry_path(cache_dir: Path, key: str) -> Path:
    return Path(cache_dir) / SUBDIR / f"{key}.json"


def read_entry(cache_dir: Path, key: str) -> CacheEntry | None:
    """The entry stored under ``key``, or None when there is none or it is unreadable, corrupt or foreign."""
    try:
        text = entry_path(cache_dir, key).read_text(encoding="utf-8")
        header_line, _, body = text.partition("\n")
        header = json.loads(header_line)
        expected = {"format": FORMAT, "version": VERSION, "key": key}
        if not isinstance(header, dict) or {name: header.get(name) for name in expected} != expected:
            return None
        if header.get("body_sha256") != hashlib.sha256(body.encode("utf-8")).hexdigest():
            return None
        return decode(json.loads(body))
    except (OSError, ValueError, KeyError, TypeError, RecursionError):
        return None  # bad UTF-8, bad JSON and CorruptEntry are ValueErrors; RecursionError: deep nesting


def write_entry(cache_dir: Path, key: str, entry: CacheEntry) -> None:
    """Store ``entry`` under ``key`` atomically, then delete the oldest entries beyond :data:`MAX_ENTRIES`.

    A cache that cannot be written (a read-only folder, a full disk) is a warning, not an error.
    """
    from kcf.fileio import atomic_write_text  # tempfile and friends: only when writing

    body = json.dumps(encode(entry), ensure_ascii=False, separators=(",", ":"))
    digest = hashlib.sha256(body.encode("utf-8")).hexdigest()
    header = json.dumps({"format": FORMAT, "version": VERSION, "key": key, "body_sha256": digest})
    path = entry_path(cache_dir, key)
    try:
        atomic_write_text(path, f"{header}\n{body}")
    except OSError as error:
        warnings.warn(f"kcf: cannot write the knowledge-base cache {path}: {error}", stacklevel=3)
        return
    prune(path.parent)


def prune(folder: Path, keep: int = MAX_ENTRIES) -> None:
    """Delete all but the ``keep`` most recently written entries of ``folder`` (another process may be
    deleting too: a file already gone is fine; a reader that loses its entry rebuilds it)."""
    entries = []
    for path in folder.glob("*.json"):
        try:
            entries.append((path.stat().st_mtime_ns, path))
        except OSError:
            continue
    for _, path in sorted(entries, reverse=True)[keep:]:
        path.unlink(missing_ok=True)


def mapping_rows(graph: Graph) -> dict[str, list[Row]]:
    """The unbound rows of each of :data:`MAPPING_QUERIES` on ``graph``, answered by Oxigraph.

    The query files are those rdflib runs (prefixes prepended), and the rows are the same (tested for the
    shipped ontologies under every reasoner); terms become plain strings (IRIs, lexical forms). Triples
    Oxigraph cannot hold (owlrl's literal subjects) are left out: no mapping query reads them.
    """
    from kcf.semantic.rules import rule_store
    from kcf.semantic.sandbox import enforce, reach_of_text
    from kcf.semantic.sparql import prefix_block, resolve_query_path

    store = rule_store(graph)
    answers: dict[str, list[Row]] = {}
    for name in MAPPING_QUERIES:
        path = resolve_query_path(name)
        text = path.read_text(encoding="utf-8")  # parsed by Oxigraph only (rdflib: ~1 s)
        enforce(reach_of_text(text), file=str(path), text=text)  # Oxigraph would fetch a SERVICE endpoint
        solutions = store.query(prefix_block() + "\n" + text)
        variables = [variable.value for variable in solutions.variables]
        answers[name] = [{var: _plain(solution[var]) for var in variables} for solution in solutions]
    return answers


def _plain(term: Any) -> str | None:
    """An Oxigraph term as rdflib's ``str()`` gives it: the IRI, the lexical form, the blank node's id."""
    return None if term is None else term.value
