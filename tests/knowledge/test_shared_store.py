"""Descriptions in a real ``oxigraph serve`` (started on 127.0.0.1 by the fixture): the same repository API,
and two repositories on one store see each other's items."""

from __future__ import annotations

import pytest

from kcf.errors import KnowledgeError, QueryError
from kcf.knowledge import Repository, mapping_hash
from tests.knowledge.conftest import GRID, description
from tests.knowledge.servers import kcf_serve, oxigraph_serve

# server processes; they read the knowledge base from the cache
pytestmark = [pytest.mark.slow, pytest.mark.usefixtures("warm_kb_cache")]


@pytest.fixture
def store_url(tmp_path):
    with oxigraph_serve(tmp_path / "oxigraph", tmp_path / "oxigraph.log") as url:
        yield url


def test_the_repository_api_on_a_shared_store(store_url, tmp_path, tables, kb):
    repo = Repository(tmp_path / "repo", kb=kb, description_server=store_url)
    source = repo.put(tables("hunter1", "2v1", 2.0), description("hunter1", "2v1", seed=3))
    again = repo.put(tables("hunter1", "2v1", 2.0), description("hunter1", "2v1", seed=4))
    assert again.description.seed == 3  # nothing overwritten
    step = {
        "item": source.id,
        "mapping": mapping_hash(kb.resolve("hunter1", "hunter2", "2v1", "2v1")),
        "source_agent": "hunter1",
        "target_agent": "hunter2",
        "source_task": "2v1",
        "target_task": "2v1",
    }
    target = repo.put(tables("hunter2", "2v1"), description("hunter2", "2v1", derived_from=[step]))
    assert sorted(summary.id for summary in repo.list()) == sorted([source.id, target.id])
    assert repo.get(target.id).description.derived_from[0].item == source.id
    assert [node.item.id for _, node in repo.lineage(target.id).sources] == [source.id]
    assert repo.select("hunter1", "2v1", GRID)[0].item.id == source.id
    # hunter 3 has nothing in 2v1; hunter 2's diagonals meet its lower moves more specifically than hunter 1's
    assert [choice.item.id for choice in repo.select("hunter3", "2v1", GRID)] == [target.id, source.id]
    assert repo.query("ASK { ?item prov:wasDerivedFrom ?source }")["boolean"] is True
    rows = repo.query("SELECT ?agent { ?item kcf:agentType ?agent . ?agent a kcf:AgentType }")
    assert rows["results"]["bindings"]  # the ontologies are in the shared store too
    with pytest.raises(QueryError, match="SERVICE"):
        repo.query("SELECT * { SERVICE <http://127.0.0.1:9/q> { ?s ?p ?o } }")
    assert repo.verify() == []
    other = Repository(tmp_path / "repo", kb=kb, description_server=store_url)  # another process, machine
    assert {summary.id for summary in other.list()} == {source.id, target.id}
    assert other.blob(source.id) == tables("hunter1", "2v1", 2.0)


def test_kcf_serve_on_a_shared_store(store_url, tmp_path, tables, kb):
    (tmp_path / "token").write_text("shared-token")
    with kcf_serve(
        tmp_path / "repo",
        tmp_path / "serve.log",
        "--token-file",
        str(tmp_path / "token"),
        "--description-server",
        store_url,
    ) as url:
        item = Repository.open(url, token="shared-token").put(
            tables("hunter1", "2v1"), description("hunter1", "2v1")
        )
        with pytest.raises(KnowledgeError, match="HTTP 401"):
            Repository.open(url).put(tables("hunter2", "2v1"), description("hunter2", "2v1"))
    direct = Repository(tmp_path / "repo", kb=kb, description_server=store_url)
    assert [summary.id for summary in direct.list()] == [item.id]
