"""Open and save the kcf ontologies exactly as Protégé does, through the OWL API, to prove they survive it.

Protégé reads and writes ontology files with the OWL API. :func:`round_trip` runs
``tools/owlapi/RoundTrip.java`` on Debian's OWL API 5 (``libowlapi-java``, compiled at first use into the
cache folder of ``kcf validate``): it loads ``kcf.ttl`` with its imports resolved offline through
``catalog-v001.xml``, optionally adds axioms to some of the ontologies (what a Protégé user does in the active
ontology), and saves every ontology of the imports closure to its own file, as Protégé's File > Save does:
Turtle (``TurtleDocumentFormat``, with the prefixes of the file it read) under the same file name, and/or
RDF/XML under the name with ``.owl``. The catalog goes along (rewritten to the ``.owl`` names for RDF/XML), so
the output folder is a complete ontology folder that :func:`kcf.semantic.oitm.load_knowledge_base` and Protégé
open. :func:`differences` compares a file with its saved copy, statement by statement.

``tests/validate/test_protege.py`` uses it to check that every shipped file comes back with the same triples
(up to the order of the classes of an ``owl:disjointWith``, which the OWL API sorts) and the same mappings.
"""

from __future__ import annotations

import os
import re
import shutil
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from rdflib import Graph, URIRef
from rdflib.compare import graph_diff, to_isomorphic
from rdflib.namespace import OWL
from rdflib.term import Node

from kcf.errors import KcfError, OntologyError
from kcf.fileio import atomic_write_text
from kcf.paths import TOOLS_DIR
from kcf.semantic.ontology import OntologySet, catalog_target, load_ontologies, read_catalog
from kcf.validate import java, jvm
from kcf.vocabulary import CATALOG_NAME, ROUND_TRIP_FORMATS

RoundTripFormat = Literal["turtle", "rdfxml", "owlxml", "both", "all"]
FORMATS = ROUND_TRIP_FORMATS
#: The syntaxes each ``fmt`` saves, Turtle first.
SAVED_SYNTAXES: dict[str, tuple[str, ...]] = {
    "turtle": ("turtle",),
    "rdfxml": ("rdfxml",),
    "owlxml": ("owlxml",),
    "both": ("turtle", "rdfxml"),
    "all": ("turtle", "rdfxml", "owlxml"),
}
#: The suffix the OWL API tool (``RoundTrip.java``) gives a file saved in each syntax other than Turtle.
SAVED_SUFFIXES = {"rdfxml": ".owl", "owlxml": ".owx"}
#: With ``fmt="both"`` the RDF/XML copy goes into this subfolder of the output folder (with its own catalog);
#: with ``fmt="all"`` the OWL/XML copy into ``owlxml/`` too.
RDFXML_SUBDIR = "rdfxml"
ROUND_TRIP_SOURCE = TOOLS_DIR / "owlapi" / "RoundTrip.java"
#: OWL's symmetric predicates: ``A p B`` and ``B p A`` state the same axiom, and the OWL API writes the pair
#: of a binary ``DisjointClasses`` (etc.) in its own order, so the orientation of these triples is not
#: compared.
SYMMETRIC_PREDICATES = frozenset(
    {
        OWL.disjointWith,
        OWL.equivalentClass,
        OWL.equivalentProperty,
        OWL.propertyDisjointWith,
        OWL.sameAs,
        OWL.differentFrom,
    }
)
Triple = tuple[Node, Node, Node]
_CATALOG_URI = re.compile(r'(<uri\b[^>]*?\suri=")([^"]*)(")')


def round_trip(
    ontology_dir: Path,
    out_dir: Path,
    fmt: RoundTripFormat = "turtle",
    *,
    additions: Mapping[str, Path] | None = None,
    root: str | None = None,
    cache_dir: Path = java.DEFAULT_CACHE,
    timeout_s: float = 300.0,
) -> list[Path]:
    """Load ``ontology_dir`` with the OWL API and save every ontology again, as Protégé would.

    Args:
        ontology_dir: folder with the root file and ``catalog-v001.xml``.
        out_dir: where the files go (created if needed), at the paths they had in ``ontology_dir``. It may be
            ``ontology_dir`` itself (everything is read before anything is written; each write is atomic).
        fmt: ``"turtle"`` (same file names), ``"rdfxml"`` (``.owl`` names), ``"owlxml"`` (``.owx`` names),
            ``"both"`` (Turtle in ``out_dir``, RDF/XML in ``out_dir / "rdfxml"``) or ``"all"`` (also OWL/XML
            in ``out_dir / "owlxml"``).
        additions: ontology IRI -> an OWL functional syntax file whose axioms are added to that ontology
            before saving (a scripted Protégé edit).
        root: the root file's name in ``ontology_dir`` (default: found through the catalog).
        cache_dir: where the compiled Java tool is kept.
        timeout_s: how long the Java program may run.

    Returns:
        The written paths: every saved ontology file (per format, in the order saved), then each catalog.

    Raises:
        KcfError: ``java``/``javac`` or the OWL API jars are missing, or the OWL API cannot load or save.
        OntologyError: a missing catalog or file, a syntax error, an import the catalog does not map.
    """
    if fmt not in FORMATS:
        raise KcfError(f"unknown round-trip format {fmt!r}; use one of {', '.join(FORMATS)}")
    ontology_dir, out_dir = Path(ontology_dir), Path(out_dir)
    expected = load_ontologies(ontology_dir, root)  # precise errors (file, line) before starting Java
    tool = round_trip_tool(cache_dir)
    targets = {name: saved_folder(out_dir, fmt, name) for name in SAVED_SYNTAXES[fmt]}
    arguments = jvm.map_arguments(read_catalog(expected.catalog))
    arguments += _addition_arguments(additions or {}, expected)
    for name in targets:
        targets[name].mkdir(parents=True, exist_ok=True)
        arguments += ["--save", f"{name}={targets[name].resolve()}"]
    arguments += ["--base", str(ontology_dir.resolve()), str(expected.root.resolve())]
    records = jvm.collect(jvm.start(tool, arguments), "the OWL API round trip (RoundTrip.java)", timeout_s)
    saved = [record for record in records if record.get("kind") == "saved"]
    written: list[Path] = [Path(str(record["file"])) for record in saved]
    for name in targets:
        written.append(_write_saved_catalog(expected, saved, name, targets[name]))
    return written


def saved_folder(out_dir: Path, fmt: RoundTripFormat, syntax: str) -> Path:
    """Where :func:`round_trip` with ``fmt`` saves the copy in ``syntax``: ``out_dir``, or its subfolder named
    after the syntax when ``fmt`` saves several and ``syntax`` is not Turtle.

    >>> saved_folder(Path("out"), "both", "rdfxml"), saved_folder(Path("out"), "owlxml", "owlxml")
    (PosixPath('out/rdfxml'), PosixPath('out'))
    """
    several = len(SAVED_SYNTAXES[fmt]) > 1
    return out_dir / syntax if several and syntax != "turtle" else out_dir


def _addition_arguments(additions: Mapping[str, Path], expected: OntologySet) -> list[str]:
    """The ``--add IRI=FILE`` arguments of the Java tool, each ontology IRI checked against the closure."""
    arguments: list[str] = []
    for iri, path in sorted(additions.items()):
        if iri not in expected.files:
            raise KcfError(
                f"cannot add axioms to <{iri}>: no such ontology in the imports closure of "
                f"{expected.root.name}",
                file=str(path),
                hint=f"the ontologies are {', '.join(sorted(expected.files))}",
            )
        if not Path(path).is_file():
            raise KcfError("addition file not found", file=str(path), element=iri)
        arguments += ["--add", f"{iri}={Path(path).resolve()}"]
    return arguments


def _write_saved_catalog(
    expected: OntologySet, saved: list[dict[str, object]], fmt: str, target: Path
) -> Path:
    """The catalog of the files saved in ``fmt`` (their new names), once every ontology was saved."""
    renamed = {
        Path(str(record["source"])).resolve(): Path(str(record["file"]))
        for record in saved
        if record["format"] == fmt
    }
    missing = sorted(str(path) for path in expected.graphs if path not in renamed)
    if missing:
        raise KcfError(f"the OWL API did not save {', '.join(missing)}", file=str(expected.root))
    return write_catalog(expected.catalog, target / CATALOG_NAME, renamed)


def round_trip_tool(
    cache_dir: Path = java.DEFAULT_CACHE, java_dir: Path = java.DEBIAN_JAVA_DIR
) -> java.JavaTool:
    """The compiled ``RoundTrip`` program.

    Raises:
        KcfError: naming the Debian packages, when ``java``/``javac`` or the OWL API jars (in ``java_dir``)
            are missing.
    """
    missing = [program for program in ("java", "javac") if shutil.which(program) is None]
    if missing:
        raise KcfError(
            f"{' and '.join(missing)} not found; the Protégé round trip runs the OWL API, which needs a JDK",
            hint=f"apt-get install {java.DEBIAN_PACKAGES}",
        )
    return java.compile_tool(ROUND_TRIP_SOURCE, java.owlapi_classpath(java_dir), cache_dir, (java.JOB_LOOP,))


def write_catalog(source: Path, target: Path, renamed: Mapping[Path, Path]) -> Path:
    """Write ``source`` (a Protégé catalog) to ``target``, each ``uri`` pointing to the file its file became.

    Entries whose file is not in ``renamed`` (resolved source path -> written path) are kept as they are; the
    rest of the catalog (comments, layout) is copied unchanged. The write is atomic.

    Raises:
        OntologyError: the catalog cannot be read.
    """
    try:
        text = source.read_text(encoding="utf-8")
    except OSError as error:
        raise OntologyError(f"cannot read the catalog ({error.strerror})", file=str(source)) from error

    def relocate(match: re.Match[str]) -> str:
        location = match.group(2)
        original = catalog_target(source.parent, location)
        if original not in renamed:
            return match.group(0)
        new = Path(os.path.relpath(renamed[original].resolve(), target.parent.resolve())).as_posix()
        return f"{match.group(1)}{new}{match.group(3)}"

    atomic_write_text(target, _CATALOG_URI.sub(relocate, text))
    return target


@dataclass(frozen=True)
class FileDifference:
    """What a round trip did to one ontology file.

    Attributes:
        ontology: the ontology IRI.
        source: the file read.
        saved: the file the OWL API wrote.
        statements: the number of triples in ``source``.
        lost: triples of ``source`` missing from ``saved`` (see :func:`differences`).
        added: triples of ``saved`` not in ``source``.
    """

    ontology: str
    source: Path
    saved: Path
    statements: int
    lost: frozenset[Triple]
    added: frozenset[Triple]


def compare_round_trip(
    ontology_dir: Path, out_dir: Path, fmt: RoundTripFormat = "turtle", root: str | None = None
) -> list[FileDifference]:
    """Compare every ontology of ``ontology_dir`` with its copy written by :func:`round_trip` to ``out_dir``.

    The files are paired by ontology IRI (each folder is read through its own catalog). With ``fmt="both"``
    or ``"all"`` every copy is compared, Turtle first.

    Raises:
        OntologyError: a folder cannot be read, or an ontology has no saved copy.
    """
    ontology_dir, out_dir = Path(ontology_dir), Path(out_dir)
    original = load_ontologies(ontology_dir, root)
    report: list[FileDifference] = []
    for name in SAVED_SYNTAXES[fmt]:
        saved = load_ontologies(saved_folder(out_dir, fmt, name), _saved_root(root, name))
        for iri, source in original.files.items():
            if iri not in saved.files:
                raise OntologyError(f"no saved copy of <{iri}> in {saved.directory}", file=str(source))
            lost, added = differences(original.graphs[source], saved.graphs[saved.files[iri]])
            report.append(
                FileDifference(
                    ontology=iri,
                    source=source,
                    saved=saved.files[iri],
                    statements=len(original.graphs[source]),
                    lost=frozenset(lost),
                    added=frozenset(added),
                )
            )
    return report


def _saved_root(root: str | None, syntax: str) -> str | None:
    """The name the OWL API gives the root file ``root`` when it saves it in ``syntax`` (None: found through
    the saved catalog)."""
    if root is None or syntax == "turtle":
        return root
    return f"{Path(root).stem}{SAVED_SUFFIXES[syntax]}"


def differences(original: Graph, saved: Graph) -> tuple[set[Triple], set[Triple]]:
    """The triples only in ``original`` and only in ``saved``, up to blank node names and orientation.

    Blank nodes are matched by structure (:func:`rdflib.compare.to_isomorphic`), and a triple ``A p B`` with
    a symmetric OWL predicate (:data:`SYMMETRIC_PREDICATES`) between two IRIs counts as ``B p A`` too, since
    both state the same axiom. Two empty sets mean the round trip kept every statement.

    >>> disjoint = "<http://www.w3.org/2002/07/owl#disjointWith>"
    >>> before = Graph().parse(data=f"<urn:a> {disjoint} <urn:b> .", format="nt")
    >>> after = Graph().parse(data=f"<urn:b> {disjoint} <urn:a> .", format="nt")
    >>> differences(before, after)
    (set(), set())
    >>> lost, added = differences(before, Graph())
    >>> [str(term) for term in lost.pop()], added
    (['urn:a', 'http://www.w3.org/2002/07/owl#disjointWith', 'urn:b'], set())
    """
    _, only_original, only_saved = graph_diff(
        to_isomorphic(_oriented(original)), to_isomorphic(_oriented(saved))
    )
    return set(only_original), set(only_saved)


def _oriented(graph: Graph) -> Graph:
    """A copy of ``graph`` in which each symmetric triple between two IRIs has its smaller IRI as subject."""
    copy = Graph()
    for subject, predicate, value in graph:
        if (
            predicate in SYMMETRIC_PREDICATES
            and isinstance(subject, URIRef)
            and isinstance(value, URIRef)
            and str(value) < str(subject)
        ):
            subject, value = value, subject
        copy.add((subject, predicate, value))
    return copy
