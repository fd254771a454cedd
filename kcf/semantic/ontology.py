"""Load the kcf ontologies offline: follow ``owl:imports`` through the Protégé catalog, parse each file.

The entry point is :func:`load_ontologies`. It reads ``catalog-v001.xml`` (the OASIS XML catalog Protégé
writes), starts from the root ontology (the one the catalog's other ontologies do not import: ``kcf.ttl`` in
the shipped folder; ``root=`` overrides) and follows every ``owl:imports`` recursively, never touching the
network. Each file is parsed by its content, whatever its name (:mod:`kcf.semantic.syntax`): Turtle, RDF/XML,
OWL/XML, N-Triples, JSON-LD. Each file is parsed into its own graph first, so that
an error about an element can name the file the element came from; the union is :attr:`OntologySet.merged`.

Errors (a syntax error, an import missing from the catalog, a catalog entry pointing to no file) are raised as
:class:`~kcf.errors.OntologyError` naming the file and, when known, the line.

>>> from kcf.paths import ONTOLOGY_DIR
>>> ontologies = load_ontologies(ONTOLOGY_DIR)
>>> sorted(path.name for path in ontologies.graphs)
['actions.ttl', 'agents.ttl', 'core.ttl', 'kcf.ttl', 'states.ttl']
>>> ontologies.source_of("https://w3id.org/kcf/agents#hunter1").name
'agents.ttl'
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from rdflib import Graph, URIRef
from rdflib.namespace import OWL, RDF

from kcf.errors import OntologyError
from kcf.paths import ONTOLOGY_DIR
from kcf.semantic.catalog import catalog_target, read_catalog  # noqa: F401 (catalog_target: re-exported)
from kcf.semantic.syntax import ParsedFile, parse_ontology_file
from kcf.vocabulary import CATALOG_NAME


@dataclass(frozen=True)
class OntologySet:
    """The ontologies reachable from the root file, one graph per file, and their union.

    Attributes:
        directory: the folder holding the ontologies and the catalog.
        catalog: path of the catalog file.
        root: path of the root ontology file (``kcf.ttl`` in the shipped folder).
        files: ontology IRI -> file, for every ontology loaded.
        graphs: file -> its parsed graph, in load order (root first).
        merged: the union of all graphs (not closed under reasoning).
        notes: one sentence per file whose content is not in the syntax its name suggests (parsed by content).
    """

    directory: Path
    catalog: Path
    root: Path
    files: dict[str, Path]
    graphs: dict[Path, Graph]
    merged: Graph
    notes: tuple[str, ...] = ()

    def source_of(self, iri: str) -> Path | None:
        """The file in which ``iri`` is described (is the subject of a triple), or None.

        When several files describe it, the first in load order wins.
        """
        subject = URIRef(iri)
        for path, graph in self.graphs.items():
            if (subject, None, None) in graph:
                return path
        return None


def parse_file(path: Path) -> Graph:
    """Parse one ontology file into a new graph, by its content (see :mod:`kcf.semantic.syntax`).

    Raises:
        OntologyError: the file is missing or does not parse (with its line).
    """
    return parse_ontology_file(path).graph


def ontology_iri(graph: Graph, path: Path) -> str:
    """The IRI of the single ``owl:Ontology`` declared in ``graph`` (parsed from ``path``)."""
    iris = [str(subject) for subject in graph.subjects(RDF.type, OWL.Ontology) if isinstance(subject, URIRef)]
    if len(iris) != 1:
        raise OntologyError(
            f"expected exactly one owl:Ontology declaration, found {len(iris)}", file=str(path)
        )
    return iris[0]


def load_ontologies(directory: Path | None = None, root: str | Path | None = None) -> OntologySet:
    """Load the root ontology of ``directory`` and, recursively, everything it imports, offline.

    Args:
        directory: the ontology folder (default: the shipped ``ontologies/``).
        root: the root file, relative to ``directory`` (default: the one ontology of the catalog that no
            other ontology of the catalog imports, :func:`find_root`).

    Raises:
        OntologyError: ``directory`` is no folder, a missing catalog/file, a syntax error, an ``owl:imports``
            IRI the catalog does not map, or no single root.
    """
    directory = Path(directory) if directory is not None else ONTOLOGY_DIR
    if not directory.is_dir():
        raise OntologyError(
            "no such folder" if not directory.exists() else "not a folder",
            file=str(directory),
            hint=f"give the folder of the ontologies and {CATALOG_NAME} (e.g. --ontologies ontologies/)",
        )
    catalog_path = directory / CATALOG_NAME
    catalog = read_catalog(catalog_path)
    parsed: dict[Path, ParsedFile] = {}
    root_path = root_file(directory, root) if root is not None else find_root(catalog, catalog_path, parsed)
    files: dict[str, Path] = {}
    pending: list[Path] = [root_path]
    loaded: dict[Path, ParsedFile] = {}
    while pending:
        path = pending.pop(0)
        if path in loaded:
            continue
        loaded[path] = parsed.get(path) or parse_ontology_file(path)
        graph = loaded[path].graph
        files[ontology_iri(graph, path)] = path
        pending += [_imported_file(str(imported), catalog, catalog_path, path)
                    for imported in graph.objects(None, OWL.imports)]
    graphs = {path: item.graph for path, item in loaded.items()}
    return OntologySet(
        directory=directory,
        catalog=catalog_path,
        root=root_path,
        files=files,
        graphs=graphs,
        merged=union(graphs),
        notes=tuple(item.note for item in loaded.values() if item.note),
    )


def root_file(directory: Path, root: str | Path) -> Path:
    """The root file ``--root`` names: relative to the ontology folder, else as given (relative to the
    working directory, as a shell completes it).

    Raises:
        OntologyError: neither exists.
    """
    for candidate in (directory / root, Path(root)):
        if candidate.is_file():
            return candidate.resolve()
    raise OntologyError(
        "root ontology file not found", file=str(directory / root), hint=f"--root names a file in {directory}"
    )


def find_root(catalog: dict[str, Path], catalog_path: Path, parsed: dict[Path, ParsedFile]) -> Path:
    """The root ontology file: of the files the catalog maps, the one whose ontology no other imports.

    Every file the catalog maps is parsed (into ``parsed``, reused by the loader). The shipped folder's root
    is ``kcf.ttl``, whatever its name or syntax after a Protégé save (``kcf.owl``, RDF/XML in ``kcf.ttl``).

    Raises:
        OntologyError: the catalog maps no existing file, or no single file is imported by none of the others
            (several independent ontologies, or an import cycle): the message says to give ``--root``.
    """
    candidates = sorted({path for path in catalog.values() if path.is_file()})
    if not candidates:
        raise OntologyError(
            "the catalog maps no ontology file that exists", file=str(catalog_path), hint="give --root FILE"
        )
    imported: set[Path] = set()
    for path in candidates:
        parsed[path] = parsed.get(path) or parse_ontology_file(path)
        imports = {str(iri) for iri in parsed[path].graph.objects(None, OWL.imports)}
        imported |= {catalog[iri] for iri in imports if iri in catalog and catalog[iri] != path}
    roots = [path for path in candidates if path not in imported]
    if len(roots) != 1:
        names = ", ".join(path.name for path in (roots or candidates))
        reason = "import cycle: every one is imported by another" if not roots else "none imports the others"
        raise OntologyError(
            f"cannot tell the root ontology among {names} ({reason})",
            file=str(catalog_path),
            hint="give the file to open with --root FILE",
        )
    return roots[0]


def _imported_file(imported: str, catalog: dict[str, Path], catalog_path: Path, importer: Path) -> Path:
    """The file the catalog maps an ``owl:imports`` IRI to (an error when it maps none, or a missing file)."""
    target = catalog.get(imported)
    if target is None:
        raise OntologyError(
            f"owl:imports <{imported}> is not in the catalog {catalog_path}",
            file=str(importer),
            element=imported,
            hint=f'add <uri name="{imported}" uri="FILE.ttl"/> to {catalog_path.name}',
        )
    if not target.is_file():
        raise OntologyError(
            f"the catalog maps <{imported}> to {target}, which does not exist",
            file=str(catalog_path),
            element=imported,
        )
    return target


def union(graphs: dict[Path, Graph]) -> Graph:
    """One graph with every triple and prefix of ``graphs`` (the first binding of a prefix wins)."""
    merged = Graph()
    for graph in graphs.values():
        merged += graph
    for graph in graphs.values():
        for prefix, namespace in graph.namespaces():
            merged.bind(prefix, namespace, override=False)
    return merged
