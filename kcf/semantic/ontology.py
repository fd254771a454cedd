"""Load the kcf ontologies offline: follow ``owl:imports`` through the Protégé catalog, parse each file.

The entry point is :func:`load_ontologies`. It starts from ``kcf.ttl`` (the umbrella ontology Protégé opens),
reads ``catalog-v001.xml`` in the same folder (the OASIS XML catalog Protégé writes) and follows every
``owl:imports`` recursively, never touching the network. Each file is parsed into its own graph first, so that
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
from rdflib.plugins.parsers.notation3 import BadSyntax

from kcf.errors import OntologyError
from kcf.paths import ONTOLOGY_DIR
from kcf.semantic.catalog import catalog_target, read_catalog  # noqa: F401 (catalog_target: re-exported)
from kcf.vocabulary import CATALOG_NAME, ONTOLOGY_FORMATS, ROOT_FILE


@dataclass(frozen=True)
class OntologySet:
    """The ontologies reachable from the root file, one graph per file, and their union.

    Attributes:
        directory: the folder holding the ontologies and the catalog.
        catalog: path of the catalog file.
        root: path of the root ontology file (``kcf.ttl``).
        files: ontology IRI -> file, for every ontology loaded.
        graphs: file -> its parsed graph, in load order (root first).
        merged: the union of all graphs (not closed under reasoning).
    """

    directory: Path
    catalog: Path
    root: Path
    files: dict[str, Path]
    graphs: dict[Path, Graph]
    merged: Graph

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
    """Parse one ontology file into a new graph.

    Raises:
        OntologyError: the file is missing, has an unknown suffix, or has a syntax error (with its line).
    """
    if not path.is_file():
        raise OntologyError("ontology file not found", file=str(path))
    rdf_format = ONTOLOGY_FORMATS.get(path.suffix.lower())
    if rdf_format is None:
        raise OntologyError(
            f"unknown ontology file type {path.suffix!r}; use one of {sorted(ONTOLOGY_FORMATS)}",
            file=str(path),
        )
    graph = Graph()
    try:
        graph.parse(path, format=rdf_format)
    except BadSyntax as err:
        line = getattr(err, "lines", None)
        reason = getattr(err, "_why", None) or str(err).splitlines()[0]
        raise OntologyError(
            f"syntax error: {reason}", file=str(path), line=(line + 1) if isinstance(line, int) else None
        ) from err
    except Exception as err:  # rdflib's other parsers raise assorted SAX/JSON/value errors
        line = getattr(err, "getLineNumber", lambda: None)()
        raise OntologyError(f"cannot parse: {err}", file=str(path), line=line) from err
    return graph


def ontology_iri(graph: Graph, path: Path) -> str:
    """The IRI of the single ``owl:Ontology`` declared in ``graph`` (parsed from ``path``)."""
    iris = [str(subject) for subject in graph.subjects(RDF.type, OWL.Ontology) if isinstance(subject, URIRef)]
    if len(iris) != 1:
        raise OntologyError(
            f"expected exactly one owl:Ontology declaration, found {len(iris)}", file=str(path)
        )
    return iris[0]


def load_ontologies(directory: Path | None = None, root: str = ROOT_FILE) -> OntologySet:
    """Load the root ontology of ``directory`` and, recursively, everything it imports, offline.

    Args:
        directory: the ontology folder (default: the shipped ``ontologies/``).
        root: the root file's name inside ``directory``.

    Raises:
        OntologyError: ``directory`` is no folder, a missing catalog/file, a syntax error, or an
            ``owl:imports`` IRI the catalog does not map.
    """
    directory = Path(directory) if directory is not None else ONTOLOGY_DIR
    if not directory.is_dir():
        raise OntologyError(
            "no such folder" if not directory.exists() else "not a folder",
            file=str(directory),
            hint=f"give the folder that holds {root} and {CATALOG_NAME} (e.g. --ontologies ontologies/)",
        )
    catalog_path = directory / CATALOG_NAME
    catalog = read_catalog(catalog_path)
    root_path = (directory / root).resolve()
    graphs: dict[Path, Graph] = {}
    files: dict[str, Path] = {}
    pending: list[Path] = [root_path]
    while pending:
        path = pending.pop(0)
        if path in graphs:
            continue
        graph = parse_file(path)
        graphs[path] = graph
        files[ontology_iri(graph, path)] = path
        pending += [_imported_file(str(imported), catalog, catalog_path, path)
                    for imported in graph.objects(None, OWL.imports)]
    return OntologySet(
        directory=directory,
        catalog=catalog_path,
        root=root_path,
        files=files,
        graphs=graphs,
        merged=union(graphs),
    )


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
