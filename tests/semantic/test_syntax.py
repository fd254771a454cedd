"""Every way Protégé saves loads, with the same mappings: the content decides the parser, the catalog the
root.

The golden test loads the shipped ontologies as the OWL API (Protégé's library) saves them — RDF/XML under
``.owl`` names, RDF/XML under the old ``.ttl`` names, OWL/XML, and a mix of the three — and compares every
resolved mapping (all 64 agent/task pairs) with the Turtle folder's. The other tests are small files written
here by hand.
"""

from __future__ import annotations

import shutil
from itertools import product
from pathlib import Path

import pytest
from rdflib import Literal, URIRef
from rdflib.namespace import OWL, RDF, RDFS

from kcf.cli import main
from kcf.errors import OntologyError
from kcf.paths import ONTOLOGY_DIR, PROJECT_ROOT
from kcf.semantic.oitm import KnowledgeBase, load_knowledge_base, mapping_as_dict
from kcf.semantic.ontology import load_ontologies
from kcf.semantic.syntax import parse_ontology_file, sniff
from tests import NEEDS_OWL_API
from tests.semantic.conftest import FOLDERS

KCF = "https://w3id.org/kcf/core#"
TEST_IRI = "http://example.org/test"
XSD_INTEGER = URIRef("http://www.w3.org/2001/XMLSchema#integer")
RDF_XML = """<?xml version="1.0"?>
<!DOCTYPE rdf:RDF [
    <!ENTITY owl "http://www.w3.org/2002/07/owl#" >
]>
<rdf:RDF xmlns="http://example.org/test#" xml:base="http://example.org/test" xmlns:owl="http://www.w3.org/2002/07/owl#"
     xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">
    <owl:Ontology rdf:about="http://example.org/test"/>
    <owl:Class rdf:about="http://example.org/test#Move"/>
</rdf:RDF>
"""
OWL_XML = """<?xml version="1.0"?>
<Ontology xmlns="http://www.w3.org/2002/07/owl#" xml:base="http://example.org/test" ontologyIRI="http://example.org/test">
    <Prefix name="kcf" IRI="https://w3id.org/kcf/core#"/>
    <Prefix name="rdfs" IRI="http://www.w3.org/2000/01/rdf-schema#"/>
    <Declaration><Class IRI="http://example.org/test#Move"/></Declaration>
    <Declaration><NamedIndividual IRI="http://example.org/test#jump"/></Declaration>
    <SubClassOf><Class IRI="http://example.org/test#Move"/><Class abbreviatedIRI="kcf:Action"/></SubClassOf>
    <ClassAssertion><Class IRI="http://example.org/test#Move"/><NamedIndividual IRI="http://example.org/test#jump"/></ClassAssertion>
    <DataPropertyAssertion>
        <DataProperty abbreviatedIRI="kcf:dx"/><NamedIndividual IRI="http://example.org/test#jump"/>
        <Literal datatypeIRI="http://www.w3.org/2001/XMLSchema#integer">2</Literal>
    </DataPropertyAssertion>
    <AnnotationAssertion>
        <AnnotationProperty abbreviatedIRI="rdfs:label"/><IRI>http://example.org/test#jump</IRI>
        <Literal xml:lang="en">jump</Literal>
    </AnnotationAssertion>
</Ontology>
"""
TURTLE = "@prefix owl: <http://www.w3.org/2002/07/owl#> .\n<http://example.org/test> a owl:Ontology .\n"


@pytest.mark.parametrize(
    ("head", "syntax"),
    [
        (RDF_XML.encode(), "xml"),
        (b'<rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">', "xml"),
        (OWL_XML.encode(), "owlxml"),
        (b"\xef\xbb\xbf" + OWL_XML.encode(), "owlxml"),  # a byte-order mark, as Windows editors write
        (b'{"@context": {}}', "json-ld"),
        (TURTLE.encode(), None),
        (b"<https://w3id.org/kcf/core> a <http://www.w3.org/2002/07/owl#Ontology> .", None),  # N-Triples
        (b"# a comment\n@prefix a: <urn:a#> .", None),
    ],
    ids=["rdfxml", "rdfxml-bare", "owlxml", "owlxml-bom", "jsonld", "turtle", "ntriples", "turtle-comment"],
)
def test_sniff_tells_the_syntax_from_the_first_bytes(head: bytes, syntax: str | None) -> None:
    assert sniff(head) == syntax


@pytest.mark.parametrize(
    ("name", "text", "syntax", "note"),
    [
        ("a.owl", RDF_XML, "xml", None),
        ("a.ttl", RDF_XML, "xml", "a.ttl holds RDF/XML, not the Turtle its name suggests"),
        ("a.owx", OWL_XML, "owlxml", None),
        ("a.owl", OWL_XML, "owlxml", "a.owl holds OWL/XML, not the RDF/XML its name suggests"),
        ("a.ttl", TURTLE, "turtle", None),
        ("a.owl", TURTLE, "turtle", "a.owl holds Turtle, not the RDF/XML its name suggests"),
    ],
)
def test_the_content_decides_the_parser_and_a_mismatch_is_a_note(
    tmp_path: Path, name: str, text: str, syntax: str, note: str | None
) -> None:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    parsed = parse_ontology_file(path)
    assert parsed.syntax == syntax
    assert (URIRef("http://example.org/test"), RDF.type, OWL.Ontology) in parsed.graph
    assert (parsed.note is None) if note is None else (note in (parsed.note or ""))


def test_owl_xml_gives_the_triples_of_its_axioms(tmp_path: Path) -> None:
    path = tmp_path / "a.owx"
    path.write_text(OWL_XML, encoding="utf-8")
    graph = parse_ontology_file(path).graph
    move, jump = URIRef("http://example.org/test#Move"), URIRef("http://example.org/test#jump")
    assert (move, RDFS.subClassOf, URIRef(KCF + "Action")) in graph
    assert (jump, RDF.type, move) in graph
    assert (jump, URIRef(KCF + "dx"), Literal(2, datatype=XSD_INTEGER)) in graph
    assert (jump, RDFS.label, Literal("jump", lang="en")) in graph


@pytest.mark.parametrize(
    ("name", "text", "said"),
    [
        ("a.ttl", RDF_XML.replace("</rdf:RDF>", "</rdf:RD>"), "RDF/XML syntax error"),
        ("a.owl", OWL_XML.replace("</Ontology>", ""), "OWL/XML syntax error"),
        ("a.owl", TURTLE.replace(" .\n", "\n"), "Turtle syntax error"),
    ],
)
def test_a_file_that_does_not_parse_says_as_what_it_was_read(
    tmp_path: Path, name: str, text: str, said: str
) -> None:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    with pytest.raises(OntologyError) as caught:
        parse_ontology_file(path)
    assert said in caught.value.message and caught.value.file == str(path)
    assert "its name suggests" in caught.value.message  # the note explains why it was not read by its name


@pytest.fixture
def two_roots(tmp_path: Path) -> Path:
    """A copy of the shipped folder whose catalog also maps an ontology nothing imports."""
    copy = tmp_path / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, copy)
    (copy / "extra.ttl").write_text(TURTLE, encoding="utf-8")
    catalog = copy / "catalog-v001.xml"
    text = catalog.read_text(encoding="utf-8")
    entry = f'  <uri name="{TEST_IRI}" uri="extra.ttl"/>\n</catalog>'
    catalog.write_text(text.replace("</catalog>", entry))
    return copy


def test_the_root_is_the_ontology_no_other_imports_whatever_its_name(tmp_path: Path) -> None:
    copy = tmp_path / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, copy)
    (copy / "kcf.ttl").rename(copy / "umbrella.ttl")
    catalog = copy / "catalog-v001.xml"
    catalog.write_text(catalog.read_text(encoding="utf-8").replace('"kcf.ttl"', '"umbrella.ttl"'))
    ontologies = load_ontologies(copy)
    assert ontologies.root == (copy / "umbrella.ttl").resolve() and len(ontologies.graphs) == 5


def test_two_candidate_roots_ask_for_root_and_root_overrides(two_roots: Path) -> None:
    with pytest.raises(OntologyError) as caught:
        load_ontologies(two_roots)
    assert "extra.ttl" in caught.value.message and "kcf.ttl" in caught.value.message
    assert "--root" in (caught.value.hint or "")
    assert load_ontologies(two_roots, "kcf.ttl").root == (two_roots / "kcf.ttl").resolve()
    assert load_ontologies(two_roots, "extra.ttl").files == {TEST_IRI: (two_roots / "extra.ttl").resolve()}


@pytest.mark.slow  # over 2 s: a run, a subprocess or a server
def test_kcf_agents_takes_root(two_roots: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["agents", "--ontologies", str(two_roots), "--no-cache", "--json"]) == 2
    assert "--root" in capsys.readouterr().err
    assert main(["agents", "--ontologies", str(two_roots), "--root", "kcf.ttl", "--no-cache", "--json"]) == 0
    assert '"hunter3"' in capsys.readouterr().out


@pytest.fixture(scope="module")
def saved_bases(protege_folders: dict[str, Path]) -> dict[str, KnowledgeBase]:
    """Each saved folder loaded once (owlrl, no cache), every mapping resolved."""
    bases = {}
    for name in FOLDERS:
        bases[name] = load_knowledge_base(protege_folders[name])
        bases[name].resolve_all()
    return bases


@NEEDS_OWL_API
@pytest.mark.slow  # one OWL API run (a JVM) and four loads
@pytest.mark.parametrize("folder", FOLDERS)
def test_every_protege_format_gives_the_turtle_mappings(
    saved_bases: dict[str, KnowledgeBase], kb: KnowledgeBase, folder: str
) -> None:
    saved = saved_bases[folder]
    assert saved.agent_types == kb.agent_types and saved.tasks == kb.tasks
    keys = list(product(kb.agent_types, kb.agent_types, kb.tasks, kb.tasks))
    assert len(keys) == 64
    assert [mapping_as_dict(saved.resolve(*key)) for key in keys] == [
        mapping_as_dict(kb.resolve(*key)) for key in keys
    ]


@NEEDS_OWL_API
@pytest.mark.slow
@pytest.mark.parametrize(
    ("folder", "mismatched"),
    [
        ("rdfxml", []),
        ("owlxml", []),
        ("rdfxml-under-ttl-names", ["actions.ttl", "agents.ttl", "core.ttl", "kcf.ttl", "states.ttl"]),
        ("mixed", ["agents.ttl"]),
    ],
)
def test_a_name_that_does_not_say_the_format_is_a_note(
    saved_bases: dict[str, KnowledgeBase], folder: str, mismatched: list[str]
) -> None:
    assert sorted(note.split()[0] for note in saved_bases[folder].notes) == mismatched


@NEEDS_OWL_API
@pytest.mark.slow
def test_kcf_agents_and_validate_read_the_mixed_folder(
    protege_folders: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    from kcf.validate import validate

    mixed = protege_folders["mixed"]
    for _ in ("cold", "warm"):  # read from the cache, which parses nothing, the note is still given
        assert main(["agents", "--ontologies", str(mixed), "--json"]) == 0
        captured = capsys.readouterr()
        assert '"hunter3"' in captured.out and "note: agents.ttl holds OWL/XML" in captured.err
    report = validate([mixed], reasoner="owlrl", skip=("KCF-DL-PROFILE",))
    assert [f for f in report.findings if f.severity == "error"] == []
    notes = [f for f in report.findings if f.check == "KCF-SYNTAX"]
    assert [(f.severity, Path(f.file or "").name) for f in notes] == [("info", "agents.ttl")]


def test_validate_warns_when_the_loader_cannot_tell_the_root(two_roots: Path) -> None:
    from kcf.validate.loading import load_sources

    findings = load_sources([two_roots]).findings
    assert [(f.check, f.severity) for f in findings] == [("KCF-IMPORT", "warning")]
    message = findings[0].message
    assert "cannot tell this folder's root ontology" in message and "--root" in message


def parse_calls(path: Path) -> list[str]:
    """``RECEIVER.parse`` of every ``.parse(...)`` call in the module ``path`` (doctests aside)."""
    import ast

    calls = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "parse":
            calls.append(f"{ast.unparse(node.func.value)}.parse")
    return calls


def test_one_ontology_parser_and_one_catalog_reader_in_the_package() -> None:
    """Issue 9 §1: one loader. Every ontology file (``kcf resolve``, ``kcf validate``, the SHACL shapes, the
    Protégé round trip) is parsed by kcf.semantic.syntax, every catalog read by kcf.semantic.catalog; the
    other ``.parse`` calls of the package read no ontology (Python source, the knowledge store's triples)."""
    package = PROJECT_ROOT / "kcf"
    found = {
        path.relative_to(package).as_posix(): calls
        for path in sorted(package.rglob("*.py"))
        if (calls := parse_calls(path))
    }
    assert found == {
        "semantic/syntax.py": ["graph.parse"],
        "semantic/catalog.py": ["ElementTree.parse"],
        "experiment/fingerprint.py": ["ast.parse"],
        "knowledge/graphs.py": ["pyoxigraph.parse", "pyoxigraph.parse"],
        "knowledge/repository.py": ["pyoxigraph.parse"],
        "knowledge/staged.py": ["pyoxigraph.parse"],
    }
