"""What a validation run reads: one parsed graph per ontology file, query texts, experiment documents, and
the syntax check of each (KCF-SYNTAX: a parse error is a finding with file and line, not an exception).

:class:`Locator` finds the file and line where an element is defined. Which files are read, and how imports
are followed, is :mod:`kcf.validate.loading`.

No file over ``Sources.max_file_size`` is read (:func:`check_size`, a KcfError naming the file), and a file of
:data:`PROGRESS_BYTES` or more is announced to ``Sources.progress`` before and after it is parsed.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from rdflib import Graph, URIRef
from rdflib.namespace import OWL, RDF

from kcf.config.yamlfile import load_bounded
from kcf.errors import KcfError, OntologyError
from kcf.semantic.sparql import prepare_query
from kcf.validate.findings import Finding
from kcf.vocabulary import PREFIX_FILE, VALIDATE_MAX_FILE_SIZE

SHACL = "http://www.w3.org/ns/shacl#"
STANDARD_PREFIXES = {
    "owl": str(OWL),
    "rdf": str(RDF),
    "rdfs": "http://www.w3.org/2000/01/rdf-schema#",
    "xsd": "http://www.w3.org/2001/XMLSchema#",
    "sh": SHACL,
}
PREFIX_LINE = re.compile(r"^\s*(?:@prefix|PREFIX)\s+([\w.-]*):\s*<([^>]*)>", re.IGNORECASE | re.MULTILINE)
XMLNS = re.compile(r"xmlns:([\w.-]+)=\"([^\"]+)\"")
LINE_NUMBER = re.compile(r"line[ :]*(\d+)", re.IGNORECASE)
PROGRESS_BYTES = 2**20
"""Files from this size on are announced to ``Sources.progress`` (parsing them takes seconds)."""


@dataclass
class Sources:
    """Everything read: parsed graphs, query texts, experiment documents, the import map.

    Attributes:
        ontology_graphs: ontology file -> its graph (files that parsed; shapes files excluded).
        shapes_graphs: SHACL shapes file -> its graph.
        queries: every .rq file -> its text (parsed or not).
        check_queries: the .rq files under a ``checks`` folder (user checks) that parsed.
        experiments: experiment YAML file -> its parsed document (files that parsed).
        import_map: ontology IRI -> local file, for every IRI the catalogs or the files resolve.
        texts: file -> its text, for locating lines.
        findings: KCF-SYNTAX and KCF-IMPORT findings.
        syntax_failed: files that did not parse.
        max_file_size: the largest file read (bytes); a larger one is a KcfError before it is read.
        progress: told (one line) before and after a file of :data:`PROGRESS_BYTES` or more is parsed.
    """

    ontology_graphs: dict[Path, Graph] = field(default_factory=dict)
    shapes_graphs: dict[Path, Graph] = field(default_factory=dict)
    queries: dict[Path, str] = field(default_factory=dict)
    check_queries: list[Path] = field(default_factory=list)
    experiments: dict[Path, object] = field(default_factory=dict)
    import_map: dict[str, Path] = field(default_factory=dict)
    texts: dict[Path, str] = field(default_factory=dict)
    findings: list[Finding] = field(default_factory=list)
    syntax_failed: list[Path] = field(default_factory=list)
    max_file_size: int = VALIDATE_MAX_FILE_SIZE
    progress: Callable[[str], None] | None = None

    def merged(self) -> Graph:
        """The union of the ontology graphs (shapes excluded), not closed under reasoning."""
        union = Graph()
        for graph in self.ontology_graphs.values():
            for prefix, namespace in graph.namespaces():
                union.bind(prefix, namespace, override=False)
            union += graph
        return union

    def locator(self) -> Locator:
        """A locator over every file read, knowing the shared query prefixes (``queries/prefixes.rq``) first,
        so that elements are written ``act:hunter1_front`` even in an RDF/XML file that binds ``ns1:``."""
        from kcf.paths import QUERY_DIR

        shared = QUERY_DIR / PREFIX_FILE
        return Locator(self.texts, shared.read_text(encoding="utf-8") if shared.is_file() else "")


def display_path(path: Path) -> str:
    """``path`` relative to the working directory when it is below it, else absolute."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


class Locator:
    """Finds the file and line where an IRI is defined (its first line as a subject), and compacts IRIs.

    >>> text = "@prefix act: <urn:a#> .\\n\\nact:jump a act:Move ;\\n  act:dx 1 .\\n"
    >>> locator = Locator({Path("a.ttl"): text})
    >>> locator.compact("urn:a#jump")
    'act:jump'
    >>> locator.locate("urn:a#jump")
    (PosixPath('a.ttl'), 3)
    """

    def __init__(self, texts: dict[Path, str], prefix_text: str = "") -> None:
        self.texts = texts
        self.lines = {path: text.splitlines() for path, text in texts.items()}
        self.prefixes: dict[str, str] = dict(STANDARD_PREFIXES)
        for text in [prefix_text, *texts.values()]:
            for pattern in (PREFIX_LINE, XMLNS):
                for prefix, namespace in pattern.findall(text):
                    if prefix and namespace not in self.prefixes.values():
                        self.prefixes.setdefault(prefix, namespace)

    def compact(self, iri: str) -> str:
        """``prefix:local`` for the longest matching namespace, else the IRI itself."""
        best = ""
        for prefix, namespace in self.prefixes.items():
            if iri.startswith(namespace) and len(namespace) > len(self.prefixes.get(best, "")):
                local = iri[len(namespace) :]
                if re.fullmatch(r"[\w.-]*", local):
                    best = prefix
        return f"{best}:{iri[len(self.prefixes[best]) :]}" if best else iri

    def tokens(self, iri: str) -> list[str]:
        """The spellings of ``iri`` in Turtle and RDF/XML files."""
        tokens = [f"<{iri}>", f'"{iri}"']
        for prefix, namespace in self.prefixes.items():
            if iri.startswith(namespace) and len(iri) > len(namespace):
                tokens.append(f"{prefix}:{iri[len(namespace) :]}")
        if "#" in iri:
            tokens.append(f'"#{iri.rsplit("#", 1)[1]}"')
        return tokens

    def locate(self, iri: str, prefer: Path | None = None) -> tuple[Path | None, int | None]:
        """The (file, line) where ``iri`` first appears as a subject, else where it first appears at all."""
        patterns = [
            re.compile(r"(?<![\w:/#-])" + re.escape(token) + r"(?![\w-])") for token in self.tokens(iri)
        ]
        files = sorted(self.lines, key=lambda path: path != prefer)
        fallback: tuple[Path | None, int | None] = (None, None)
        for path in files:
            for number, line in enumerate(self.lines[path], start=1):
                stripped = line.lstrip()
                if stripped.startswith("#"):
                    continue
                for pattern in patterns:
                    match = pattern.search(line)
                    if not match:
                        continue
                    if match.start() == len(line) - len(stripped) or "rdf:about" in line:
                        return path, number
                    if fallback == (None, None):
                        fallback = (path, number)
        return fallback

    def line_of(self, path: Path, text: str) -> int | None:
        """The first line of ``path`` that contains ``text``."""
        for number, line in enumerate(self.lines.get(path, ()), start=1):
            if text in line:
                return number
        return None


def mebibytes(n_bytes: int) -> str:
    return f"{n_bytes / 2**20:.1f} MiB"


def check_size(sources: Sources, path: Path) -> int:
    """The size of ``path`` in bytes (0 if it cannot be read: :func:`read_text` says why).

    Raises:
        KcfError: the file is larger than ``sources.max_file_size`` (checked before it is read).
    """
    try:
        size = path.stat().st_size
    except OSError:
        return 0
    if size > sources.max_file_size:
        limit, needed = mebibytes(sources.max_file_size), -(-size // 2**20)
        raise KcfError(
            f"the file is {mebibytes(size)}, more than kcf validate reads ({limit}, --max-file-size)",
            file=display_path(path),
            hint=f"check it anyway with --max-file-size {needed}M (parsing takes about 3 s per MB)",
        )
    return size


def read_text(sources: Sources, path: Path) -> str | None:
    """The UTF-8 text of ``path``, kept in ``sources.texts``; a file not in UTF-8 is a KCF-SYNTAX finding.

    Raises:
        KcfError: the file cannot be read at all (permissions, I/O error): unreadable input, exit status 2;
            or it is larger than ``sources.max_file_size``.
    """
    check_size(sources, path)
    try:
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            text = xml_text(path.read_bytes())
            if text is None:
                raise
    except UnicodeDecodeError as error:
        sources.findings.append(
            Finding("KCF-SYNTAX", "error", f"not a UTF-8 text file: {error}", file=display_path(path))
        )
        sources.syntax_failed.append(path)
        return None
    except OSError as error:
        raise KcfError(f"cannot read the file: {error.strerror or error}", file=display_path(path)) from error
    sources.texts[path] = text
    return text


def xml_text(raw: bytes) -> str | None:
    """An XML file's text in the encoding its declaration names (``<?xml ... encoding="ISO-8859-1"?>``),
    or None when it names none, or one it is not in.

    >>> xml_text('<?xml version="1.0" encoding="ISO-8859-1"?><a>Protégé</a>'.encode("latin-1"))[-12:]
    '>Protégé</a>'
    >>> xml_text(b"<a>\\xff</a>") is None
    True
    """
    declared = re.match(rb"<\?xml[^>]*encoding=[\"']([\w.:-]+)[\"']", raw)
    if declared is None:
        return None
    try:
        return raw.decode(declared.group(1).decode("ascii"))
    except (LookupError, UnicodeDecodeError):
        return None


def syntax_finding(sources: Sources, path: Path, error: Exception | str, line: int | None = None) -> None:
    """Record a KCF-SYNTAX finding for ``path`` (the line from the error text when not given)."""
    message = " ".join(str(error).split())
    message = re.sub(r"\s*\(at char \d+\),? ?\(line:\d+, col:(\d+)\)", r" (column \1)", message)

    if line is None:
        found = LINE_NUMBER.search(str(error))
        line = int(found.group(1)) if found else None
    sources.findings.append(
        Finding("KCF-SYNTAX", "error", f"does not parse: {message[:300]}", file=display_path(path), line=line)
    )
    sources.syntax_failed.append(path)


def parse_ontology(sources: Sources, path: Path) -> Graph | None:
    """Parse one ontology or shapes file; a parse error is a KCF-SYNTAX finding."""
    text = read_text(sources, path)
    if text is None:
        return None
    size = check_size(sources, path)
    say = sources.progress if size >= PROGRESS_BYTES else None
    if say:
        say(f"parsing {display_path(path)} ({mebibytes(size)})...")
    started = time.perf_counter()
    graph = _parse_graph(sources, path, text)
    if say and graph is not None:
        say(f"parsed {display_path(path)}: {len(graph):,} triples in {time.perf_counter() - started:.1f} s")
    return graph


def _parse_graph(sources: Sources, path: Path, text: str) -> Graph | None:
    """Parse through the loader's parser (:func:`kcf.semantic.syntax.parse_ontology_file`: by content, the
    file's declared encoding honoured); a parse error is a KCF-SYNTAX error, a file whose content is not in
    the syntax its name suggests a KCF-SYNTAX note (info)."""
    from kcf.semantic.syntax import parse_ontology_file

    try:
        parsed = parse_ontology_file(path, path.read_bytes())
    except OntologyError as error:
        syntax_finding(sources, path, error.message, error.line)
        return None
    except OSError as error:
        raise KcfError(f"cannot read the file: {error.strerror or error}", file=display_path(path)) from error
    if parsed.note:
        sources.findings.append(Finding("KCF-SYNTAX", "info", parsed.note, file=display_path(path)))
    graph = parsed.graph
    if (None, RDF.type, URIRef(SHACL + "NodeShape")) in graph or (
        None,
        RDF.type,
        URIRef(SHACL + "PropertyShape"),
    ) in graph:
        sources.shapes_graphs[path] = graph
    else:
        sources.ontology_graphs[path] = graph
    return graph


def prefix_file_for(query: Path) -> Path | None:
    """The shared ``prefixes.rq`` for a query: beside it, one folder up, or the shipped one."""
    from kcf.paths import QUERY_DIR

    for directory in (query.parent, query.parent.parent, QUERY_DIR):
        candidate = directory / PREFIX_FILE
        if candidate.is_file():
            return candidate
    return None


def query_with_prefixes(path: Path, text: str) -> tuple[str, int]:
    """The query text with the shared prefixes prepended, and the number of lines prepended."""
    prefix_path = prefix_file_for(path)
    if prefix_path is None or prefix_path.resolve() == path.resolve():
        return text, 0
    block = prefix_path.read_text(encoding="utf-8").rstrip("\n") + "\n"
    return block + text, block.count("\n")


def parse_query(sources: Sources, path: Path) -> None:
    """Parse one SPARQL file with rdflib's parser (shared prefixes prepended, as kcf runs it); a parse error
    is a KCF-SYNTAX finding with its line, counted in the file itself."""
    text = read_text(sources, path)
    if text is None:
        return
    sources.queries[path] = text
    full, offset = query_with_prefixes(path, text)
    if path.name == PREFIX_FILE:
        full += "\nASK {}\n"
    try:
        prepare_query(full)
    except Exception as error:  # pyparsing ParseException carries lineno; rdflib raises others
        from kcf.semantic.sandbox import update_forms

        forms = update_forms(full)
        if forms and path.parent.name == "checks":
            sources.check_queries.append(path)  # an update: refused by name when it runs, a KCF-USER-CHECK
            return
        line = getattr(error, "lineno", None)
        line = line - offset if isinstance(line, int) and line > offset else None
        unknown = re.search(r"Unknown namespace prefix : (\w*)", str(error))
        if unknown:
            line = next(
                (
                    n
                    for n, row in enumerate(text.splitlines(), 1)
                    if re.search(rf"(?<![\w:]){unknown.group(1)}:", row) and not row.lstrip().startswith("#")
                ),
                None,
            )
        refused = f"{forms[0]} is an update; kcf runs queries only" if forms else None
        syntax_finding(sources, path, refused or error, line)
        return
    if path.parent.name == "checks":
        sources.check_queries.append(path)


def parse_experiment(sources: Sources, path: Path) -> None:
    """Parse one experiment YAML file; a YAML error is a KCF-SYNTAX finding with its line."""
    text = read_text(sources, path)
    if text is None:
        return
    try:
        sources.experiments[path] = load_bounded(text)  # an alias bomb is a finding, not minutes of CPU
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        syntax_finding(sources, path, error, mark.line + 1 if mark is not None else None)
