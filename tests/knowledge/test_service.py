"""``kcf serve`` as a real process on 127.0.0.1: the push -> list -> select -> pull round trip through
``Repository.open(URL)``, tokens, bad content over HTTP, and the read-only SPARQL endpoint."""

from __future__ import annotations

import json
import time
import urllib.parse

import pytest

from kcf.errors import KnowledgeError, QueryError
from kcf.knowledge import Repository, mapping_hash, web
from tests.knowledge.conftest import GRID, SERVER_TOKEN, SERVER_UPLOAD_LIMIT, description
from tests.knowledge.servers import kcf_serve

# the session's API server, and one of its own; they read the knowledge base from the cache
pytestmark = [pytest.mark.slow, pytest.mark.usefixtures("warm_kb_cache")]
TOKEN, LIMIT = SERVER_TOKEN, SERVER_UPLOAD_LIMIT


@pytest.fixture
def served(api_server):
    return api_server  # the session's API server (tests/knowledge/conftest.py), shared with test_fuzz


def request(url, path, **options):
    return web.request(url + path, limit=10**7, **options)


def test_push_list_select_pull_round_trip_and_lineage(served, tables, kb):
    repo = Repository.open(served, token=TOKEN, kb=kb)
    source = repo.put(tables("hunter1", "2v1", 1.5), description("hunter1", "2v1", seed=11))
    assert source.id in {summary.id for summary in repo.list()}
    assert repo.get(source.id).description.seed == 11
    assert repo.blob(source.id) == tables("hunter1", "2v1", 1.5)
    assert float(repo.load(source.id)[0, 0]) == 1.5
    step = {
        "item": source.id,
        "mapping": mapping_hash(kb.resolve("hunter1", "hunter3", "2v1", "3v1")),
        "source_agent": "hunter1",
        "target_agent": "hunter3",
        "source_task": "2v1",
        "target_task": "3v1",
    }
    target = repo.put(
        tables("hunter3", "3v1", 0.5, grid=2), description("hunter3", "3v1", grid_size=2, derived_from=[step])
    )
    ((edge, parent),) = repo.lineage(target.id).sources
    assert parent.item.id == source.id and edge.mapping == step["mapping"]
    known = repo.select("hunter1", "2v1", GRID)
    assert known[0].known and known[0].item.id == source.id
    unknown = repo.select("hunter3", "3v1", GRID)
    assert unknown and not unknown[0].known and "through OITM" in unknown[0].reason


def test_writes_need_the_token(served, tables, kb):
    before = len(Repository.open(served).list())
    for token, status in ((None, 401), ("wrong-token", 403), ("", 403)):
        with pytest.raises(KnowledgeError, match=f"HTTP {status}"):
            Repository.open(served, token=token).put(
                tables("hunter2", "2v1", 7.0), description("hunter2", "2v1")
            )
    assert len(Repository.open(served).list()) == before


@pytest.mark.parametrize(
    ("blob", "changes", "status", "match"),
    [
        (b"not a zip", {}, 400, "cannot read"),
        ("hunter3", {}, 400, "agent mismatch"),
        ("hunter1", {"agent": "hunter9"}, 404, "unknown agent type"),
        ("hunter1", {"grid_size": 4}, 400, "mismatch"),
        (b"\0" * (LIMIT + 10), {}, 413, "over the upload limit"),
        (b"\0" * (LIMIT + 2**21), {}, 413, "the request is over"),
    ],
)
def test_bad_content_is_a_4xx_with_a_json_body_and_stores_nothing(
    served, tables, blob, changes, status, match
):
    data = tables(blob, "2v1", 9.0) if isinstance(blob, str) else blob
    before = len(Repository.open(served).list())
    with pytest.raises(KnowledgeError, match=f"HTTP {status}: .*{match}"):
        Repository.open(served, token=TOKEN).put(data, {**description("hunter1", "2v1"), **changes})
    assert len(Repository.open(served).list()) == before


def test_a_body_far_over_the_limit_is_cut_off_with_a_clear_error(served):
    """Past the drained margin the server answers and closes at once: the client says so, or reads the 413."""
    with pytest.raises(KnowledgeError, match="HTTP 413|closed the connection while the request"):
        Repository.open(served, token=TOKEN).put(b"\0" * (LIMIT + 12 * 2**20), description("hunter1", "2v1"))


def test_errors_are_json(served):
    answer = request(served, "/items/" + "e" * 64)
    assert answer.status == 404 and "no such item" in answer.json()["error"]
    answer = request(served, "/items/not-an-id")
    assert answer.status == 400 and "SHA-256" in answer.json()["error"]
    answer = request(
        served,
        "/items",
        method="POST",
        body=b"x",
        headers={"Authorization": f"Bearer {TOKEN}", "Content-Type": "text/plain"},
    )
    assert answer.status == 415 and answer.json()["error"]


def test_the_openapi_document_lists_the_endpoints(served):
    paths = request(served, "/openapi.json").json()["paths"]
    assert {
        "/items",
        "/items/{item_id}",
        "/items/{item_id}/blob",
        "/items/{item_id}/lineage",
        "/select",
        "/sparql",
    } <= set(paths)
    assert "multipart/form-data" in paths["/items"]["post"]["requestBody"]["content"]


def sparql_get(url, **parameters):
    return request(url, "/sparql?" + urllib.parse.urlencode(parameters))


def test_the_sparql_endpoint_answers_queries(served, tables, kb):
    Repository.open(served, token=TOKEN).put(tables("hunter2", "2v1", 3.0), description("hunter2", "2v1"))
    answer = sparql_get(served, query="SELECT ?item WHERE { ?item a kcf:KnowledgeItem }")
    assert answer.status == 200 and answer.content_type.startswith("application/sparql-results+json")
    assert answer.json()["results"]["bindings"]
    posted = request(
        served,
        "/sparql",
        method="POST",
        body=b"ASK { ?s a prov:Plan }",
        headers={"Content-Type": "application/sparql-query"},
    )
    assert posted.status == 200 and json.loads(posted.body)["boolean"] is True


@pytest.mark.parametrize(
    ("parameters", "status", "match"),
    [
        ({"update": "INSERT DATA { <urn:a> <urn:b> <urn:c> }"}, 403, "read only"),
        ({"query": "DELETE WHERE { ?s ?p ?o }"}, 400, "update, refused"),
        (
            {"query": "SELECT * FROM <file:///etc/passwd> { ?s ?p ?o }"},
            400,
            "FROM <file:///etc/passwd> is refused",
        ),
        ({"query": "SELECT * { SERVICE <http://127.0.0.1:9/q> { ?s ?p ?o } }"}, 400, "SERVICE .* is refused"),
        ({"query": "SELECT * { ?s ?p ?o . ?a ?b ?c }"}, 400, "more than 10000 solutions"),
        ({}, 400, "no query"),
    ],
)
def test_the_sparql_endpoint_refuses(served, parameters, status, match):
    answer = sparql_get(served, **parameters)
    assert answer.status == status
    assert pytest.importorskip("re").search(match, answer.json()["error"])


def test_the_sparql_endpoint_refuses_an_update_by_post(served):
    answer = request(
        served,
        "/sparql",
        method="POST",
        body=b"CLEAR ALL",
        headers={"Content-Type": "application/sparql-update"},
    )
    assert answer.status == 403
    with pytest.raises(QueryError, match="update"):
        Repository.open(served).query("DROP ALL")


def test_a_runaway_query_is_answered_503_at_its_deadline_and_the_rest_keeps_working(tmp_path, tables):
    # A COUNT over a cube of the ontology graph computes for minutes before its one solution.
    runaway = "SELECT (COUNT(*) AS ?n) { ?a ?b ?c . ?d ?e ?f . ?g ?h ?i }"
    (tmp_path / "token").write_text(TOKEN)
    # a short deadline, and the server killed at the end: its threads compute the runaway queries until then
    timeout = 0.1
    with kcf_serve(
        tmp_path / "repo", tmp_path / "log", "--token-file", str(tmp_path / "token"), "--query-timeout",
        str(timeout), grace=0,
    ) as url:
        Repository.open(url, token=TOKEN).put(tables("hunter1", "2v1"), description("hunter1", "2v1"))
        for query, refusal in ((runaway, "time limit"), (runaway, "time limit"), ("ASK {}", "too many")):
            start = time.monotonic()  # both query slots end up held by a runaway query, then none is free
            answer = sparql_get(url, query=query)
            assert answer.status == 503 and refusal in answer.json()["error"]
            assert time.monotonic() - start < 2 * timeout + 0.4  # within twice the limit (and an HTTP trip)
        assert len(Repository.open(url).list()) == 1  # the REST endpoints still answer
