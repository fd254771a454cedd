"""Hostile queries (issue 13, section 4): a query reads the loaded graphs and nothing else.

Every query path is tried: ``kcf query``, the library's ``run_query`` (the loader queries), the check queries
of ``kcf validate`` and the Oxigraph path of the knowledge-base cache. Two witnesses stand guard:

- a canary file in the test's own folder, holding one triple that would show in the answer if it were read,
  and rdflib's ``QueryContext.load`` (how rdflib reads a ``FROM`` IRI) replaced by a recorder;
- a local HTTP server on 127.0.0.1 (port chosen by the system) that counts the requests it gets: a refused
  ``SERVICE`` must leave it at zero. It answers every request at once with one SPARQL JSON solution (status
  500 under ``/broken``), and is always shut down; no other address appears in any query here.
"""

from __future__ import annotations

import json
import shutil
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest
from rdflib import Dataset, Graph, Literal, URIRef
from rdflib.plugins.sparql import prepareQuery
from rdflib.plugins.sparql.sparql import QueryContext

from kcf.cli import main
from kcf.errors import QueryError
from kcf.paths import ONTOLOGY_DIR
from kcf.semantic.sandbox import enforce, reach_of_algebra, reach_of_text
from kcf.semantic.sparql import load_query, rows, run_query

CANARY = URIRef("urn:kcf-test:canary")
REMOTE = '{"head": {"vars": ["x"]}, "results": {"bindings": [{"x": {"type": "literal", "value": "remote"}}]}}'
FAST = ["--reasoner", "owlrl", "--skip", "KCF-DL-PROFILE"]  # no JVM: the check queries are the point here


@dataclass
class Endpoint:
    """The counting server: its SPARQL endpoint IRI and the path of every request it received."""

    iri: str
    requests: list[str] = field(default_factory=list)


@pytest.fixture(autouse=True, scope="module")
def user_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """``kcf query`` caches the closed ontologies in the user cache folder: a fresh one for this module."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg-cache")))
        yield


@pytest.fixture
def endpoint() -> Iterator[Endpoint]:
    """An HTTP server on 127.0.0.1 that counts its requests and answers each with one solution."""
    server_endpoint = Endpoint("")

    class Handler(BaseHTTPRequestHandler):
        timeout = 5  # a client that stops talking frees its thread

        def do_GET(self) -> None:
            server_endpoint.requests.append(self.path)
            body = REMOTE.encode("utf-8")
            self.send_response(500 if self.path.startswith("/broken") else 200)
            self.send_header("Content-Type", "application/sparql-results+json")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def do_POST(self) -> None:  # rdflib posts a long query (the shared prefixes make it long)
            self.rfile.read(min(int(self.headers.get("Content-Length") or 0), 1 << 20))
            self.do_GET()

        def log_message(self, *args: object) -> None:
            pass

    server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
    thread.start()
    server_endpoint.iri = f"http://127.0.0.1:{server.server_address[1]}/sparql"
    try:
        yield server_endpoint
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)


@pytest.fixture
def canary(tmp_path: Path) -> str:
    """The ``file:`` IRI of a Turtle file whose one triple would show in any answer that read it."""
    path = tmp_path / "canary.ttl"
    path.write_text(f'<{CANARY}> <{CANARY}> "read" .\n', encoding="utf-8")
    return path.as_uri()


@pytest.fixture
def loads(monkeypatch: pytest.MonkeyPatch) -> list[object]:
    """Every call of rdflib's ``QueryContext.load`` (FROM <iri> parsed from disk or network), refused."""
    calls: list[object] = []

    def recorder(self: QueryContext, source: object, *args: object, **kwargs: object) -> None:
        calls.append(source)
        raise AssertionError(f"rdflib was asked to load {source}")

    monkeypatch.setattr(QueryContext, "load", recorder)
    return calls


def small_graph() -> Graph:
    graph = Graph()
    graph.add((URIRef("urn:kcf-test:a"), URIRef("urn:kcf-test:p"), Literal("local")))
    return graph


def query_file(tmp_path: Path, text: str, name: str = "hostile.rq") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def within(seconds: float, call: Callable[[], int]) -> int:
    """``call()`` in a thread, failing the test if it has not returned within ``seconds`` (what it raises is
    raised here)."""
    outcome: list[int] = []
    raised: list[BaseException] = []

    def work() -> None:
        try:
            outcome.append(call())
        except BaseException as error:  # noqa: BLE001 - handed to the test's thread
            raised.append(error)

    worker = threading.Thread(target=work, daemon=True)
    worker.start()
    worker.join(timeout=seconds)
    if raised:
        raise raised[0]
    assert outcome, f"no answer within {seconds} s"
    return outcome[0]


# --- FROM and FROM NAMED ------------------------------------------------------------------------------------


def test_the_canary_is_within_reach_of_rdflib_alone(canary: str) -> None:
    """The control: rdflib itself parses a FROM IRI naming no graph of a dataset, so the canary can tell."""
    found = list(Dataset().query(f"SELECT ?o FROM <{canary}> WHERE {{ ?s ?p ?o }}"))
    assert [str(row[0]) for row in found] == ["read"]


@pytest.mark.parametrize("clause", ["FROM", "FROM NAMED"])
@pytest.mark.parametrize("graph", [small_graph, Dataset], ids=["graph", "dataset"])
def test_from_a_file_is_refused_and_never_read(
    tmp_path: Path, canary: str, loads: list[object], clause: str, graph: Callable[[], Graph]
) -> None:
    path = query_file(tmp_path, f"SELECT ?o\n{clause} <{canary}>\nWHERE {{ ?s ?p ?o }}\n")
    with pytest.raises(QueryError) as refused:
        rows(graph(), path)
    assert f"{clause} <{canary}> is refused: it names no loaded graph" in str(refused.value)
    assert (refused.value.file, refused.value.line) == (str(path), 2)
    assert loads == []


def test_an_empty_named_graph_is_not_loaded(tmp_path: Path, canary: str, loads: list[object]) -> None:
    """rdflib would parse the IRI of an empty graph named in FROM: an empty graph counts as not loaded."""
    dataset = Dataset()
    dataset.graph(URIRef(canary))
    with pytest.raises(QueryError, match="names no loaded graph"):
        rows(dataset, query_file(tmp_path, f"SELECT ?o FROM <{canary}> WHERE {{ ?s ?p ?o }}\n"))
    assert loads == []


def test_from_selects_among_the_loaded_graphs(tmp_path: Path, canary: str, loads: list[object]) -> None:
    dataset = Dataset()
    for name in ("one", "two"):
        dataset.graph(URIRef(f"urn:kcf-test:{name}")).add((CANARY, CANARY, Literal(name)))
    text = "SELECT ?o FROM <urn:kcf-test:two> WHERE { ?s ?p ?o }\n"
    assert [str(row["o"]) for row in rows(dataset, query_file(tmp_path, text))] == ["two"]
    text = "SELECT ?g ?o FROM NAMED <urn:kcf-test:one> WHERE { GRAPH ?g { ?s ?p ?o } }\n"
    assert [(str(row["g"]), str(row["o"])) for row in rows(dataset, query_file(tmp_path, text))] == [
        ("urn:kcf-test:one", "one")
    ]
    with pytest.raises(QueryError, match=r"loaded named graphs: <urn:kcf-test:one>, <urn:kcf-test:two>"):
        text = f"SELECT ?o FROM <urn:kcf-test:two> FROM <{canary}> {{ ?s ?p ?o }}"
        rows(dataset, query_file(tmp_path, text))
    assert loads == []


# --- SERVICE ------------------------------------------------------------------------------------------------

SERVICE_PLACES = {
    "plain": "SELECT ?x WHERE {{ SERVICE <{iri}> {{ ?x ?p ?o }} }}",
    "silent": "SELECT ?x WHERE {{ SERVICE SILENT <{iri}> {{ ?x ?p ?o }} }}",
    "optional": "SELECT ?s WHERE {{ ?s ?p ?o OPTIONAL {{ SERVICE <{iri}> {{ ?s ?q ?x }} }} }}",
    "exists": "ASK {{ ?s ?p ?o FILTER NOT EXISTS {{ SERVICE <{iri}> {{ ?s ?q ?x }} }} }}",
    "subquery": "SELECT ?x WHERE {{ {{ SELECT ?x WHERE {{ SERVICE <{iri}> {{ ?x ?p ?o }} }} }} }}",
    "construct": "CONSTRUCT {{ ?x ?p ?o }} WHERE {{ SERVICE <{iri}> {{ ?x ?p ?o }} }}",
    "prefixed": "PREFIX far: <{iri}#>\nSELECT ?x WHERE {{ SERVICE far:end {{ ?x ?p ?o }} }}",
}


@pytest.mark.parametrize("place", sorted(SERVICE_PLACES))
def test_service_is_refused_without_a_request(tmp_path: Path, endpoint: Endpoint, place: str) -> None:
    path = query_file(tmp_path, "# asks another machine\n" + SERVICE_PLACES[place].format(iri=endpoint.iri))
    with pytest.raises(QueryError, match="is refused: a query opens no connection unless --allow-service"):
        run_query(small_graph(), path)
    assert endpoint.requests == []


def test_service_is_refused_on_the_line_it_is_written(tmp_path: Path, endpoint: Endpoint) -> None:
    text = f'SELECT ?x WHERE {{\n  ?x ?p "SERVICE"\n  SERVICE <{endpoint.iri}> {{ }}\n}}\n'
    path = query_file(tmp_path, text)
    with pytest.raises(QueryError) as refused:
        run_query(small_graph(), path)
    assert refused.value.line == 3 and endpoint.requests == []


def test_an_allowed_service_asks_the_endpoint(tmp_path: Path, endpoint: Endpoint) -> None:
    path = query_file(tmp_path, SERVICE_PLACES["plain"].format(iri=endpoint.iri))
    found = within(30, lambda: len(list(run_query(small_graph(), path, allow_service=True))))
    assert found == 1 and len(endpoint.requests) == 1


@pytest.mark.parametrize(
    ("target", "message"),
    [("?endpoint", r"SERVICE \?endpoint is refused"), ("<{canary}>", "must be an http:// or https:// IRI")],
)
def test_an_allowed_service_still_reads_no_file(
    tmp_path: Path, canary: str, endpoint: Endpoint, target: str, message: str
) -> None:
    text = f"SELECT * WHERE {{ SERVICE {target.format(canary=canary)} {{ ?x ?p ?o }} }}\n"
    with pytest.raises(QueryError, match=message):
        run_query(small_graph(), query_file(tmp_path, text), allow_service=True)


def test_a_failing_service_is_a_query_error_raised_by_run_query(tmp_path: Path, endpoint: Endpoint) -> None:
    """rdflib evaluates lazily: the endpoint's error must come out of run_query (a QueryError), not later
    while the caller reads the rows (a urllib traceback)."""
    broken = endpoint.iri.replace("/sparql", "/broken")
    path = query_file(tmp_path, SERVICE_PLACES["plain"].format(iri=broken))
    failure: list[QueryError] = []

    def attempt() -> int:
        try:
            run_query(small_graph(), path, allow_service=True)
        except QueryError as error:
            failure.append(error)
        return len(failure)

    assert within(30, attempt) == 1
    assert "query failed: HTTP Error 500" in str(failure[0]) and len(endpoint.requests) == 1


# --- updates ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "form"),
    [
        ("LOAD <{canary}>", "LOAD"),
        ("LOAD SILENT <{canary}> INTO GRAPH <urn:kcf-test:g>", "LOAD"),
        ("INSERT DATA {{ <urn:kcf-test:a> <urn:kcf-test:p> 1 }}", "INSERT DATA"),
        ("DELETE DATA {{ <urn:kcf-test:a> <urn:kcf-test:p> 1 }}", "DELETE DATA"),
        ("DELETE WHERE {{ ?s ?p ?o }}", "DELETE WHERE"),
        ("DELETE {{ ?s ?p ?o }} INSERT {{ ?s ?p 2 }} WHERE {{ ?s ?p ?o }}", "DELETE/INSERT ... WHERE"),
        ("WITH <urn:kcf-test:g> INSERT {{ ?s ?p 2 }} WHERE {{ ?s ?p ?o }}", "INSERT ... WHERE"),
        ("CLEAR ALL", "CLEAR"),
        ("DROP GRAPH <urn:kcf-test:g>", "DROP"),
        ("CREATE GRAPH <urn:kcf-test:g>", "CREATE"),
        ("ADD DEFAULT TO <urn:kcf-test:g>", "ADD"),
        ("MOVE DEFAULT TO <urn:kcf-test:g>", "MOVE"),
        ("COPY DEFAULT TO <urn:kcf-test:g>", "COPY"),
    ],
)
def test_an_update_is_refused_by_name(
    tmp_path: Path, canary: str, loads: list[object], text: str, form: str
) -> None:
    path = query_file(tmp_path, "# changes things\n\n" + text.format(canary=canary) + "\n")
    with pytest.raises(QueryError) as refused:
        load_query(path)
    assert str(refused.value).startswith(f"{path}:3: {form} is an update, refused: kcf runs queries")
    assert "syntax" not in str(refused.value) and loads == []


def test_a_broken_update_is_still_a_syntax_error(tmp_path: Path) -> None:
    with pytest.raises(QueryError, match="SPARQL syntax error"):
        load_query(query_file(tmp_path, "LOAD\n"))


# --- the two readings of a query agree ----------------------------------------------------------------------

TRICKY = [
    'SELECT ?s WHERE { ?s ?p "FROM <urn:kcf-test:x> SERVICE <urn:kcf-test:y>" }',
    "SELECT ?s WHERE { ?s ?p ?o } # SERVICE <urn:kcf-test:y> in a comment",
    "PREFIX service: <urn:kcf-test:>\nSELECT ?from WHERE { ?from service:from ?service }",
    "SELECT ?s WHERE { ?s <urn:kcf-test:p#SERVICE> ?o FILTER(?o < 3 && ?o > 1) }",
    "SELECT ?s WHERE { ?s ?p '''a long\nstring with FROM <urn:kcf-test:x>''' }",
    'SELECT ?s WHERE { ?s ?p "x"@from }',
    "SELECT ?s FROM <urn:kcf-test:d> FROM NAMED <urn:kcf-test:n> WHERE { ?s ?p ?o }",
    "SELECT ?s WHERE { SERVICE ?where { ?s ?p ?o } FILTER EXISTS { SERVICE <urn:kcf-test:e> {} } }",
]


@pytest.mark.parametrize("text", TRICKY)
def test_the_tokens_and_the_algebra_find_the_same_reach(text: str) -> None:
    """The Oxigraph path reads a query's tokens, the rdflib path its algebra: they must agree."""
    by_text, by_algebra = reach_of_text(text), reach_of_algebra(prepareQuery(text).algebra)
    assert sorted(by_text.services) == sorted(by_algebra.services)
    assert (by_text.from_graphs, by_text.from_named) == (by_algebra.from_graphs, by_algebra.from_named)
    assert by_text.updates == ()


def test_the_cache_refuses_a_service_before_oxigraph_sees_it(
    tmp_path: Path, endpoint: Endpoint, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Oxigraph, which answers the mapping queries for the cache, would call the endpoint itself."""
    import pyoxigraph

    from kcf.semantic import cache

    text = SERVICE_PLACES["plain"].format(iri=endpoint.iri)
    assert within(30, lambda: len(list(pyoxigraph.Store().query(text)))) == 1  # type: ignore[arg-type]
    assert len(endpoint.requests) == 1  # the control: Oxigraph alone does ask
    monkeypatch.setattr(cache, "MAPPING_QUERIES", (str(query_file(tmp_path, text)),))
    with pytest.raises(QueryError, match="SERVICE <http://127.0.0.1:.*> is refused"):
        cache.mapping_rows(small_graph())
    assert len(endpoint.requests) == 1


def test_enforce_allows_a_plain_query() -> None:
    enforce(reach_of_text("SELECT ?s WHERE { ?s ?p ?o }"))


# --- kcf query and kcf validate -----------------------------------------------------------------------------


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    status = within(300, lambda: main(list(argv)))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


@pytest.mark.slow  # kcf query loads and closes the ontologies (and fills the disk cache)
def test_kcf_query_refuses_in_one_line_with_status_2(
    tmp_path: Path, canary: str, endpoint: Endpoint, loads: list[object], capsys: pytest.CaptureFixture[str]
) -> None:
    for text in (
        SERVICE_PLACES["plain"].format(iri=endpoint.iri),
        f"SELECT * FROM <{canary}> WHERE {{ ?s ?p ?o }}",
        f"LOAD <{canary}>",
    ):
        path = query_file(tmp_path, text + "\n")
        status, out, err = run(capsys, "query", str(path))
        assert (status, out) == (2, "")
        assert err.count("\n") == 1 and err.startswith(f"kcf query: error: {path}:1: ") and "refused" in err
    assert endpoint.requests == [] and loads == []


@pytest.mark.slow  # over 2 s: a run, a subprocess or a server
def test_kcf_query_with_allow_service_asks_only_the_local_endpoint(
    tmp_path: Path, endpoint: Endpoint, capsys: pytest.CaptureFixture[str]
) -> None:
    path = query_file(tmp_path, SERVICE_PLACES["plain"].format(iri=endpoint.iri) + "\n")
    status, out, err = run(capsys, "query", str(path), "--allow-service", "--json")
    assert (status, err) == (0, "")
    assert json.loads(out) == [{"x": "remote"}]
    assert [request.partition("?")[0] for request in endpoint.requests] == ["/sparql"]


def test_kcf_query_names_a_file_that_is_not_utf8(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "latin1.rq"
    path.write_bytes('# caf\u00e9\nSELECT * WHERE { ?s ?p "\u00e9t\u00e9" }\n'.encode("latin-1"))
    status, _, err = run(capsys, "query", str(path))
    assert status == 2
    assert err == f"kcf query: error: {path}:1: not UTF-8 text (byte 0xe9); save the query file as UTF-8\n"


@pytest.mark.slow  # a validation of an edited copy
def test_kcf_validate_turns_refused_check_queries_into_findings(
    tmp_path: Path, canary: str, endpoint: Endpoint, loads: list[object], capsys: pytest.CaptureFixture[str]
) -> None:
    shutil.copytree(ONTOLOGY_DIR, tmp_path / "ontologies")
    checks = tmp_path / "queries" / "checks"
    checks.mkdir(parents=True)
    hostile = {
        "service.rq": SERVICE_PLACES["exists"].format(iri=endpoint.iri),
        "from.rq": f"SELECT ?element\nFROM <{canary}>\nWHERE {{ ?element ?p ?o }}",
        "load.rq": f"# id: KCF-LOADER\nLOAD <{canary}>",
        "tasks.rq": '# severity: warning\nSELECT ?element WHERE { ?element kcf:taskName "2v1" }',
    }
    for name, text in hostile.items():
        (checks / name).write_text(text + "\n", encoding="utf-8")
    status, out, _ = run(capsys, "validate", str(tmp_path), *FAST, "--format", "json")
    assert status == 1
    findings = [f for f in json.loads(out)["findings"] if f["check"] == "KCF-USER-CHECK"]
    found = {Path(f["file"]).name: f for f in findings if f["severity"] == "error"}
    assert sorted(found) == ["from.rq", "load.rq", "service.rq"]
    assert "SERVICE <" in found["service.rq"]["message"]
    assert "--allow-service" in found["service.rq"]["message"]
    assert (found["from.rq"]["line"], found["load.rq"]["line"]) == (2, 2)
    assert "names no loaded graph" in found["from.rq"]["message"]
    assert "LOAD is an update, refused" in found["load.rq"]["message"]
    assert [f["message"] for f in findings if f["severity"] == "warning"] == ["tasks [tasks.rq]"]  # still ran
    assert endpoint.requests == [] and loads == []


def test_a_check_query_that_is_not_utf8_is_a_finding(tmp_path: Path) -> None:
    from kcf.validate.runner import run_query_checks
    from kcf.validate.sources import Sources

    shipped = tmp_path / "checks"
    shipped.mkdir()
    (shipped / "latin1.rq").write_bytes("# title: caf\u00e9\nASK { ?s ?p ?o }\n".encode("latin-1"))
    ran: list[str] = []
    [finding] = run_query_checks(Sources(), small_graph(), shipped, ran)
    assert (finding.check, finding.severity, finding.line) == ("KCF-USER-CHECK", "error", 1)
    assert "not UTF-8 text (byte 0xe9)" in finding.message and ran == ["KCF-USER-CHECK"]


# --- an allowed SERVICE is bounded in time and size ---------------------------------------------------------


@pytest.fixture
def silent_endpoint() -> Iterator[tuple[str, list[object]]]:
    """A TCP server on 127.0.0.1 that accepts every connection and never answers: the IRI, the connections."""
    import socket

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    server.settimeout(0.1)
    connections: list[object] = []
    stop = threading.Event()

    def accept() -> None:
        while not stop.is_set():
            try:
                connections.append(server.accept()[0])
            except OSError:
                continue

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.getsockname()[1]}/sparql", connections
    finally:
        stop.set()
        thread.join(timeout=5)
        for connection in connections:
            connection.close()  # type: ignore[attr-defined]
        server.close()


@pytest.mark.slow  # waits out a 1 s SERVICE timeout, rdflib's retry included
def test_an_allowed_service_that_never_answers_times_out(
    tmp_path: Path, silent_endpoint: tuple[str, list[object]], monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    """urllib has no timeout of its own: such an endpoint hung `kcf query --allow-service` forever."""
    monkeypatch.setattr("kcf.semantic.sandbox.SERVICE_TIMEOUT_S", 1.0)
    iri, connections = silent_endpoint
    path = query_file(tmp_path, SERVICE_PLACES["plain"].format(iri=iri) + "\n")
    status = within(20, lambda: main(["query", str(path), "--allow-service"]))
    err = capsys.readouterr().err
    assert status == 2 and connections
    assert err.count("\n") == 1 and f"SERVICE <{iri}> did not answer within 1 s" in err


def test_an_allowed_service_answer_is_bounded_in_size(
    tmp_path: Path, endpoint: Endpoint, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr("kcf.semantic.sandbox.SERVICE_MAX_BYTES", 10)
    path = query_file(tmp_path, SERVICE_PLACES["plain"].format(iri=endpoint.iri))
    with pytest.raises(QueryError, match=r"answered more than 10 bytes"):
        within(30, lambda: len(list(run_query(small_graph(), path, allow_service=True))))


def test_the_service_guard_is_removed_after_the_query(tmp_path: Path, endpoint: Endpoint) -> None:
    from rdflib.plugins.sparql import evaluate

    original = evaluate.urlopen
    path = query_file(tmp_path, SERVICE_PLACES["plain"].format(iri=endpoint.iri))
    assert within(30, lambda: len(list(run_query(small_graph(), path, allow_service=True)))) == 1
    assert evaluate.urlopen is original
