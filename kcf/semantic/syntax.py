"""Parse one ontology file, whatever syntax Protégé saved it in: the file's content decides the parser.

Protégé saves in the syntax chosen in its Save As dialogue, under whatever name the file had: RDF/XML in
``kcf.ttl`` is a normal result of opening a Turtle file and saving it with Protégé's default format.
:func:`sniff` reads the first bytes: an XML document whose root element is ``rdf:RDF`` is RDF/XML, one whose
root is OWL's ``Ontology`` is OWL/XML, a JSON object or array is JSON-LD, anything else is Turtle (or the
N-Triples/Notation3 its suffix says, which Turtle's parser would also read). When the content and the suffix
(:data:`~kcf.vocabulary.ONTOLOGY_FORMATS`) disagree, the file is parsed by its content and
:func:`parse_ontology_file` returns a note saying so, never an unexplained syntax error.

rdflib reads every syntax but OWL/XML; OWL/XML goes through owlready2's parser (pure Python, in process, no
JVM), whose triples are added to an rdflib graph. This module is the one place where ontology files are
parsed: :mod:`kcf.semantic.ontology` (``kcf resolve``, ``kcf run``) and :mod:`kcf.validate.sources` (``kcf
validate``) both call :func:`parse_ontology_file`.

>>> sniff(b'<?xml version="1.0"?>\\n<!DOCTYPE rdf:RDF [<!ENTITY owl "x">]>\\n<rdf:RDF xmlns:rdf="...">')
'xml'
>>> sniff(b'<?xml version="1.0"?>\\n<Ontology xmlns="http://www.w3.org/2002/07/owl#">')
'owlxml'
>>> sniff(b"@prefix a: <b#> ."), sniff(b"<https://w3id.org/kcf/core> a owl:Ontology .")
(None, None)
"""

from __future__ import annotations

import hashlib
import io
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from kcf.errors import OntologyError
from kcf.semantic.memo import TripleMemo, copy_graph, settled
from kcf.vocabulary import ONTOLOGY_FORMATS, SYNTAX_NAMES

if TYPE_CHECKING:  # rdflib is imported where a file is parsed: sniffing (a warm cached load) needs none
    from rdflib import Graph

#: How many bytes :func:`sniff` reads: enough for an XML declaration, a DOCTYPE with Protégé's entities and
#: the root element's start tag.
SNIFF_BYTES = 8192
_COMMENT_OR_DECLARATION = re.compile(rb"\s*(<\?.*?\?>|<!--.*?-->|<!DOCTYPE(?:[^\[>]|\[.*?\])*>)", re.DOTALL)
_ROOT_TAG = re.compile(rb"\s*<([\w.-]+:)?([\w.-]+)")
OWL_NAMESPACE = b"http://www.w3.org/2002/07/owl#"
_LINE = re.compile(r"line[ :]*(\d+)", re.IGNORECASE)


@dataclass(frozen=True)
class ParsedFile:
    """One parsed ontology file.

    Attributes:
        graph: its triples.
        syntax: the syntax it was parsed as (an :data:`~kcf.vocabulary.SYNTAX_NAMES` key).
        note: a sentence for the user when the content is not in the syntax the file's name suggests.
    """

    graph: Graph
    syntax: str
    note: str | None = None


def sniff(head: bytes) -> str | None:
    """The syntax of a file from its first bytes: ``xml`` (RDF/XML), ``owlxml``, ``json-ld``, or None for a
    text syntax (Turtle, N-Triples, Notation3: the suffix decides among them).

    XML is a document that opens with an XML declaration, a comment or a DOCTYPE, or whose first tag declares
    a namespace (Turtle may open with an IRI, ``<https://w3id.org/kcf/core> a owl:Ontology``, never with
    ``xmlns``). Its root element decides: OWL's ``Ontology`` is OWL/XML, anything else RDF/XML.
    """
    text = head.lstrip(b"\xef\xbb\xbf").lstrip()
    if text[:1] in (b"{", b"["):
        return "json-ld"
    if text[:1] != b"<":
        return None
    position = 0
    while match := _COMMENT_OR_DECLARATION.match(text, position):
        position = match.end()
    root = _ROOT_TAG.match(text, position)
    start_tag = text[position : text.find(b">", position) + 1]
    if position == 0 and b"xmlns" not in start_tag:
        return None
    if root is not None and root.group(2) == b"Ontology" and OWL_NAMESPACE in text:
        return "owlxml"
    return "xml"


def suffix_syntax(path: Path) -> str | None:
    """The syntax the file's suffix suggests, or None for a suffix kcf does not know."""
    return ONTOLOGY_FORMATS.get(path.suffix.lower())


def content_syntax(path: Path, head: bytes) -> tuple[str, str | None]:
    """The syntax to parse ``path`` with (from its first bytes), and the note when its suffix suggests
    another."""
    expected = suffix_syntax(path)
    found = sniff(head)
    if found is None:
        found = expected if expected in ("turtle", "nt", "n3") else "turtle"
    if expected is None or expected == found:
        return found, None
    note = (
        f"{path.name} holds {SYNTAX_NAMES[found]}, not the {SYNTAX_NAMES[expected]} its name suggests: "
        f"parsed as {SYNTAX_NAMES[found]} (Protégé saves in the format chosen in Save As, whatever the name)"
    )
    return found, note


def parse_ontology_file(path: Path, data: bytes | None = None) -> ParsedFile:
    """Parse one ontology file by its content.

    Args:
        path: the file (its name is used for the base IRI, the messages and the suffix check).
        data: its bytes, when already read (by :mod:`kcf.validate.sources`, which checks their size).

    Raises:
        OntologyError: the file is missing or unreadable, or does not parse (with the line when known, and
            the syntax it was parsed as).
    """
    if data is None:
        if not path.is_file():
            raise OntologyError("ontology file not found", file=str(path))
        try:
            data = path.read_bytes()
        except OSError as error:
            raise OntologyError(f"cannot read the file: {error.strerror or error}", file=str(path)) from error
    base = path.resolve().as_uri()
    key = (base, path.name, hashlib.sha256(data).digest())  # the name: the suffix check and the note
    kept = _PARSED.get(key)
    if kept is None:
        kept = _parse(path, data, base)
        settled(kept.graph)
        if not _PARSED.put(key, kept, len(kept.graph)):
            return kept  # not kept: nobody else holds it
    return ParsedFile(copy_graph(kept.graph), kept.syntax, kept.note)


_PARSED: TripleMemo[ParsedFile] = TripleMemo()
"""The files parsed in this process, by name and content: an unchanged file is parsed once, and every load
gets a copy of its graph (the same triples, its blank nodes too)."""


def _parse(path: Path, data: bytes, base: str) -> ParsedFile:
    from rdflib import Graph

    syntax, note = content_syntax(path, data[:SNIFF_BYTES])
    graph = Graph()
    try:
        if syntax == "owlxml":
            _parse_owl_xml(graph, data, base)
        else:
            graph.parse(source=io.BytesIO(data), format=syntax, publicID=base)
    except Exception as error:  # rdflib and owlready2 raise many types (BadSyntax, SAX, ValueError...)
        message, line = error_position(error, data)
        if note:
            message += f" ({note})"
        raise OntologyError(
            f"{SYNTAX_NAMES[syntax]} syntax error: {message}", file=str(path), line=line
        ) from error
    return ParsedFile(graph, syntax, note)


def error_position(error: Exception, data: bytes) -> tuple[str, int | None]:
    """A short message and the 1-based line of a parse error (Turtle's BadSyntax, a SAX or expat error)."""
    from rdflib.plugins.parsers.notation3 import BadSyntax

    if isinstance(error, BadSyntax):
        text: bytes = getattr(error, "_str", b"") or data
        index: int = getattr(error, "_i", 0)
        near = text[index : index + 40].decode("utf-8", "replace").split("\n")[0].strip()
        why = getattr(error, "_why", "bad syntax")
        line = text[:index].count(b"\n") + 1
        return (f"{why} (near {near!r})" if near else why), min(line, data.count(b"\n") + 1)
    if hasattr(error, "getLineNumber"):
        return str(getattr(error, "getMessage", lambda: error)()), error.getLineNumber()
    message = " ".join(str(error).split()).replace(" in file ???", "")
    cause = error.__cause__  # owlready2 wraps the error that says what is wrong
    if isinstance(cause, KeyError):
        message = f"{message} undeclared prefix or no base for {cause.args[0]!r} (add a <Prefix> element)"
    elif cause is not None:
        message = f"{message} {' '.join(str(cause).split())}"
    found = _LINE.search(message)
    return message[:300], int(found.group(1)) if found else None


def _parse_owl_xml(graph: Graph, data: bytes, base: str) -> None:
    """Add the triples of an OWL/XML document to ``graph`` (owlready2's parser, mapped to RDF as OWL 2
    specifies)."""
    from owlready2.owlxml_2_ntriples import parse
    from rdflib import BNode, Literal, URIRef

    def node(term: str) -> URIRef | BNode:
        return BNode(term[2:]) if term.startswith("_:") else URIRef(term)

    def add_object(subject: str, predicate: str, value: str) -> None:
        graph.add((node(subject), URIRef(predicate), node(value)))

    def add_data(subject: str, predicate: str, value: str, datatype: str | None) -> None:
        if datatype and datatype.startswith("@"):
            literal = Literal(value, lang=datatype[1:])
        else:
            literal = Literal(value, datatype=URIRef(datatype) if datatype else None)
        graph.add((node(subject), URIRef(predicate), literal))

    counter = iter(range(1, 2**62))
    parse(
        io.BytesIO(data),
        on_prepare_obj=add_object,
        on_prepare_data=add_data,
        new_blank=lambda: f"_:owlxml{next(counter)}",
        default_base=base,
    )


def syntax_notes(paths: list[Path]) -> tuple[str, ...]:
    """The notes :func:`parse_ontology_file` would give for ``paths``, from their first bytes only (for a
    knowledge base read from the cache, which parses nothing); an unreadable file gives none."""
    notes: list[str] = []
    for path in paths:
        try:
            with path.open("rb") as stream:
                head = stream.read(SNIFF_BYTES)
        except OSError:
            continue
        note = content_syntax(path, head)[1]
        if note:
            notes.append(note)
    return tuple(notes)
