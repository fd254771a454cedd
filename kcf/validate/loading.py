"""Which files a run reads (:func:`load_sources`), and their imports (KCF-IMPORT): every ``owl:imports``
followed through the ``catalog-v001.xml`` beside the importing file, offline, as Protégé does; a catalog
entry must point to a file, and no two files may declare one ontology IRI.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

from rdflib import Graph, URIRef
from rdflib.namespace import OWL, RDF

from kcf.errors import KcfError, OntologyError
from kcf.semantic import catalog as semantic_catalog
from kcf.semantic.syntax import suffix_syntax
from kcf.validate.findings import Finding
from kcf.validate.sources import (
    Sources,
    check_size,
    display_path,
    parse_experiment,
    parse_ontology,
    parse_query,
    syntax_finding,
)
from kcf.vocabulary import CATALOG_NAME, ONTOLOGY_FORMATS, VALIDATE_MAX_FILE_SIZE


def is_design_folder(folder: Path) -> bool:
    """An ontology folder of its own inside an ``experiments`` folder (it holds a catalog), such as
    ``experiments/ontology_variants/flat``: another design of the same ontologies, which declares their IRIs
    again, so it is validated on its own (``kcf validate experiments/ontology_variants/flat``)."""
    return "experiments" in folder.parts[:-1] and (folder / CATALOG_NAME).is_file()


def collect_files(paths: Sequence[Path]) -> list[Path]:
    """Every file under ``paths`` (recursively, hidden folders and :func:`is_design_folder` folders below
    a given one skipped); a missing path is a KcfError."""
    files: list[Path] = []
    for path in paths:
        if not path.exists():
            raise KcfError("no such file or directory", file=str(path))
        if path.is_file():
            files.append(path)
            continue
        for child in sorted(path.rglob("*")):
            relative = child.relative_to(path).parts
            if any(part.startswith(".") for part in relative) or not child.is_file():
                continue
            folders = [path.joinpath(*relative[:depth]) for depth in range(1, len(relative))]
            if not any(is_design_folder(folder) for folder in folders):
                files.append(child)
    seen: set[Path] = set()
    unique = []
    for file in files:
        if file.resolve() not in seen:
            seen.add(file.resolve())
            unique.append(file)
    return unique


def is_experiment(path: Path, explicit: set[Path]) -> bool:
    """A YAML file under an ``experiments`` folder, or one named on the command line."""
    return path.suffix in (".yaml", ".yml") and ("experiments" in path.parts or path in explicit)


def load_sources(
    paths: Sequence[Path],
    *,
    max_file_size: int = VALIDATE_MAX_FILE_SIZE,
    progress: Callable[[str], None] | None = None,
) -> Sources:
    """Read and parse every file under ``paths``; follow imports through the catalogs.

    Args:
        paths: files or folders.
        max_file_size: the largest file read, in bytes; every file's size is checked before any is parsed.
        progress: told before and after a large file is parsed (:attr:`Sources.progress`).

    Raises:
        KcfError: a path does not exist or is unreadable, a file is larger than ``max_file_size``, or
            ``paths`` hold no file kcf checks (a mistyped folder in CI must not pass as "no problem found").
    """
    sources = Sources(max_file_size=max_file_size, progress=progress)
    files = collect_files(paths)
    explicit = {path for path in paths if path.is_file()}
    readers = [(path, reader_for(path, explicit)) for path in files]
    checked = [(path, reader) for path, reader in readers if reader is not None]
    for path, _ in checked:  # a file too large fails now, not after minutes spent on the others
        check_size(sources, path)
    for path, reader in checked:
        reader(sources, path)
    if not checked:
        raise KcfError(
            f"nothing to check in {', '.join(str(path) for path in paths)}: no ontology "
            f"({' '.join(sorted(ONTOLOGY_FORMATS))}), query (.rq) or experiment (experiments/*.yaml) file",
            hint="give the folder that holds your ontologies (e.g. kcf validate ontologies/)",
        )
    resolve_imports(sources, {p.parent for p in files if suffix_syntax(p)})
    return sources


def reader_for(path: Path, explicit: set[Path]) -> Callable[[Sources, Path], object] | None:
    """The parser of ``path``: ontology, query or experiment; None for a file kcf does not check."""
    if suffix_syntax(path):
        return parse_ontology
    if path.suffix == ".rq":
        return parse_query
    return parse_experiment if is_experiment(path, explicit) else None


def read_catalog(sources: Sources, directory: Path) -> dict[str, Path]:
    """The IRI -> file entries of ``directory/catalog-v001.xml`` ({} if there is none), read by the loader's
    catalog reader (:func:`kcf.semantic.catalog.read_catalog`); a malformed catalog is a KCF-SYNTAX error."""
    catalog = directory / CATALOG_NAME
    if not catalog.is_file():
        return {}
    try:
        raw = catalog.read_bytes()
    except OSError as error:
        raise KcfError(f"cannot read the catalog: {error.strerror or error}", file=str(catalog)) from error
    # the XML declaration says the encoding (Protégé writes UTF-8; an editor may save ISO-8859-1)
    sources.texts.setdefault(catalog, raw.decode("utf-8", errors="replace"))
    try:
        return semantic_catalog.read_catalog(catalog)
    except OntologyError as error:
        syntax_finding(sources, catalog, error.message, error.line)
        return {}


def declared_iris(graph: Graph) -> Iterable[str]:
    """The ontology IRIs and version IRIs ``graph`` declares."""
    for ontology in graph.subjects(RDF.type, OWL.Ontology):
        if isinstance(ontology, URIRef):
            yield str(ontology)
            for version in graph.objects(ontology, OWL.versionIRI):
                yield str(version)


def iri_is_version(graph: Graph, iri: str) -> bool:
    """Whether ``iri`` is a version IRI in ``graph``."""
    return (None, OWL.versionIRI, URIRef(iri)) in graph


def duplicate_iri_finding(sources: Sources, path: Path, iri: str, first: Path) -> None:
    """KCF-IMPORT: two files declare one ontology IRI (which one does an import mean?)."""
    rows = sources.texts.get(path, "").splitlines()
    sources.findings.append(
        Finding(
            "KCF-IMPORT",
            "error",
            f"ontology IRI {iri} is also declared by {display_path(first)}: imports of it are ambiguous "
            "(validate one ontology folder at a time, or give each ontology its own IRI)",
            element=f"<{iri}>",
            iri=iri,
            file=display_path(path),
            line=next((n for n, row in enumerate(rows, 1) if f"<{iri}>" in row), None),
        )
    )


def check_root(sources: Sources, directory: Path, catalog: dict[str, Path]) -> None:
    """KCF-IMPORT warning: the loader of ``kcf agents``/``resolve``/``run`` finds no single root ontology in
    the catalog of ``directory`` (:func:`kcf.semantic.ontology.find_root`, on the graphs read here)."""
    from kcf.semantic.ontology import find_root
    from kcf.semantic.syntax import ParsedFile

    if not catalog:
        return
    parsed = {path.resolve(): ParsedFile(graph, "") for path, graph in sources.ontology_graphs.items()}
    read = {iri: path for iri, path in catalog.items() if path in parsed}  # parse nothing validate did not
    try:
        find_root(read, directory / CATALOG_NAME, parsed)
    except OntologyError as error:
        sources.findings.append(
            Finding(
                "KCF-IMPORT",
                "warning",
                f"kcf agents, resolve and run cannot tell this folder's root ontology: {error.message} "
                "(map every import in the catalog, or give them --root FILE)",
                file=display_path(directory / CATALOG_NAME),
            )
        )


def resolve_imports(sources: Sources, directories: set[Path]) -> None:
    """Follow every owl:imports through the catalog beside the importing file; parse imported files; check
    that the loader can tell each catalog's root (:func:`check_root`)."""
    catalogs = {directory: read_catalog(sources, directory) for directory in directories}
    for catalog in catalogs.values():
        for iri, target in catalog.items():
            if target.is_file():
                sources.import_map.setdefault(iri, target)
    declarers: dict[str, list[Path]] = {}
    for path, graph in sources.ontology_graphs.items():
        for iri in declared_iris(graph):
            if not iri_is_version(graph, iri):
                declarers.setdefault(iri, []).append(path)
    declared: dict[str, Path] = {}
    for iri, paths in declarers.items():
        # the file the catalog maps the IRI to owns it; any other file declaring it is the odd one out
        owner = next((p for p in paths if p.resolve() == sources.import_map.get(iri)), paths[0])
        declared[iri] = owner
        for path in paths:
            if path.resolve() != owner.resolve():
                duplicate_iri_finding(sources, path, iri, owner)
    for path, graph in sources.ontology_graphs.items():
        for iri in declared_iris(graph):
            declared.setdefault(iri, path)
    done: set[Path] = set()
    while pending := [path for path in sources.ontology_graphs if path not in done]:
        for path in pending:
            done.add(path)
            directory = path.parent
            if directory not in catalogs:
                catalogs[directory] = read_catalog(sources, directory)
            for _, _, imported in sources.ontology_graphs[path].triples((None, OWL.imports, None)):
                check_import(sources, path, str(imported), catalogs[directory], declared)
    for directory in sorted(directories):  # every file the imports reach is read now, within the size limit
        if not sources.syntax_failed:  # a file that does not parse is already an error
            check_root(sources, directory, catalogs[directory])


def check_import(
    sources: Sources, path: Path, iri: str, catalog: dict[str, Path], declared: dict[str, Path]
) -> None:
    """KCF-IMPORT for one ``owl:imports`` of ``path``: not in the catalog (an error, or a warning when a local
    file declares the IRI), mapped to a missing file (an error); an imported file is parsed and followed."""
    locator_line = next(
        (n for n, line in enumerate(sources.texts.get(path, "").splitlines(), 1) if iri in line), None
    )
    where = {"file": display_path(path), "line": locator_line, "element": f"<{iri}>", "iri": iri}
    target = catalog.get(iri)
    if target is None:
        if iri in declared:
            sources.findings.append(
                Finding(
                    "KCF-IMPORT",
                    "warning",
                    f"import {iri} is not in {CATALOG_NAME}; kcf found it in "
                    f"{display_path(declared[iri])}, but Protégé will look for it on the web",
                    **where,
                )
            )
            sources.import_map.setdefault(iri, declared[iri].resolve())
            return
        sources.findings.append(
            Finding(
                "KCF-IMPORT",
                "error",
                f"import {iri} does not resolve: no entry in {display_path(path.parent / CATALOG_NAME)}"
                " and no local file declares it",
                **where,
            )
        )
        return
    if not target.is_file():
        sources.findings.append(
            Finding(
                "KCF-IMPORT",
                "error",
                f"import {iri} maps to {display_path(target)} in the catalog, which does not exist",
                **where,
            )
        )
        return
    if not any(p.resolve() == target for p in [*sources.ontology_graphs, *sources.syntax_failed]):
        graph = parse_ontology(sources, target)
        if graph is not None:
            declared.update({declared_iri: target for declared_iri in declared_iris(graph)})
