"""The embedded repository: push, list, get, pull, select, lineage, verify, and its PROV/DCAT/ML-Schema
description, against the shipped ontologies."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from kcf.errors import KnowledgeError
from kcf.knowledge import mapping_hash
from tests.knowledge.conftest import GRID, description


def test_push_list_get_pull_round_trip(make_repo, tables):
    repo = make_repo()
    blob = tables("hunter1", "2v1", 0.5)
    item = repo.put(blob, description("hunter1", "2v1", seed=7))
    assert item.id == hashlib.sha256(blob).hexdigest()
    assert [summary.id for summary in repo.list()] == [item.id]
    stored = repo.get(item.id)
    assert (stored.description.agent, stored.description.task, stored.description.seed) == (
        "hunter1",
        "2v1",
        7,
    )
    assert stored.description.learning == {"alpha": 0.1, "gamma": 0.9}
    assert stored.byte_size == len(blob)
    assert stored.actions[0].endswith("#hunter1_front") and len(stored.actions) == 5  # column order
    assert repo.blob(item.id) == blob
    table = repo.load(item.id)
    assert table.shape == (900, 5) and table.dtype == np.float32 and float(table[3, 2]) == 0.5
    assert repo.verify() == []


def test_a_second_push_of_the_same_blob_changes_nothing(make_repo, tables):
    repo = make_repo()
    first = repo.put(tables("hunter1", "2v1"), description("hunter1", "2v1", seed=1))
    again = repo.put(tables("hunter1", "2v1"), description("hunter1", "2v1", seed=99))
    assert again.id == first.id and repo.get(first.id).description.seed == 1
    assert len(repo.list()) == 1


def test_the_description_uses_prov_dcat_and_ml_schema(make_repo, tables):
    repo = make_repo()
    item = repo.put(tables("hunter1", "2v1"), description("hunter1", "2v1", seed=7, mean_steps_last_100=12.5))
    query = """
    SELECT ?agent ?seed ?size ?checksum ?value ?alpha WHERE {
      GRAPH ?item {
        ?item prov:wasAttributedTo ?agent ; prov:wasGeneratedBy ?run ; dcat:distribution ?d .
        ?d a dcat:Distribution ; dcat:byteSize ?size ; spdx:checksum/spdx:checksumValue ?checksum .
        ?run a mls:Run ; kcf:seed ?seed ;
             mls:hasOutput [ a mls:ModelEvaluation ; mls:specifiedBy kcf:meanStepsLast100 ;
                            mls:hasValue ?value ] ;
             mls:hasInput [ a mls:HyperParameterSetting ;
                           mls:specifiedBy <https://w3id.org/kcf/core#learning/alpha> ;
                            mls:hasValue ?alpha ] .
      }
    }"""
    rows = repo.query(query)["results"]["bindings"]
    assert len(rows) == 1
    row = {name: binding["value"] for name, binding in rows[0].items()}
    assert row == {
        "agent": "https://w3id.org/kcf/agents#hunter1",
        "seed": "7",
        "size": str(item.byte_size),
        "checksum": item.id,
        "value": "12.5",
        "alpha": "0.1",
    }


def test_queries_see_the_ontologies_too(make_repo, tables):
    repo = make_repo()
    repo.put(tables("hunter3", "2v1"), description("hunter3", "2v1"))
    query = "SELECT ?label WHERE { ?item kcf:agentType ?agent . ?agent rdfs:label ?label }"
    rows = repo.query("PREFIX rdfs: <http://www.w3.org/2000/01/rdf-schema#>\n" + query)["results"]["bindings"]
    assert rows and all("3" in row["label"]["value"] for row in rows)


def test_a_push_is_staged_and_the_next_read_from_any_process_imports_it_once(make_repo, tables, tmp_path):
    repo = make_repo()
    first = repo.put(tables("hunter1", "2v1", 1.0), description("hunter1", "2v1", seed=1))  # + the ontologies
    second = repo.put(tables("hunter1", "2v1", 2.0), description("hunter1", "2v1", seed=2))
    (staged,) = (tmp_path / "repo" / "staged").glob("*.nq")  # the second push did not open the store
    text = staged.read_bytes()
    other = make_repo()  # another repository object on the folder: what another process sees
    assert sorted(summary.id for summary in other.list()) == sorted([first.id, second.id])
    assert not staged.exists()
    triples = len(other.graphs.triples(f"urn:kcf:item:{second.id}"))
    staged.write_bytes(text)  # an import killed after its transaction, before it removed the file
    repo.put(tables("hunter1", "2v1", 3.0), description("hunter1", "2v1", seed=3))
    assert len(repo.list()) == 3 and not list(staged.parent.glob("*.nq"))
    assert len(repo.graphs.triples(f"urn:kcf:item:{second.id}")) == triples  # not added twice
    assert repo.verify() == []


@pytest.mark.slow  # a query thread left running, and the slow query twice (~0.2 s each, 4x its limit)
def test_a_query_slow_before_its_first_solution_fails_at_its_timeout_while_it_runs_on(make_repo, tables):
    import threading

    from kcf.errors import QueryError

    repo = make_repo()
    item = repo.put(tables("hunter1", "2v1"), description("hunter1", "2v1"))
    # one solution, after a COUNT over the cube of the item's ~60 triples, four times: ~0.8 million rows
    graph = f"GRAPH <urn:kcf:item:{item.id}>"
    patterns = " . ".join(f"?s{n} ?p{n} ?o{n}" for n in range(3))
    slow = f"SELECT (COUNT(*) AS ?n) {{ VALUES ?k {{ 1 2 3 4 }} {graph} {{ {patterns} }} }}"
    with pytest.raises(QueryError, match=r"ran over its time limit \(0.05 s\); it was abandoned"):
        repo.query(slow, timeout=0.05)
    running = [thread for thread in threading.enumerate() if thread.name == "kcf-query"]
    assert running and running[0].is_alive()  # the caller was answered before the query ended
    running[0].join(600)
    count = f"SELECT (COUNT(*) AS ?n) {{ {graph} {{ ?s ?p ?o }} }}"
    triples = int(repo.query(count)["results"]["bindings"][0]["n"]["value"])
    rows = repo.query(slow, timeout=600)["results"]["bindings"]  # waited for, the same query completes
    assert int(rows[0]["n"]["value"]) == 4 * triples**3


def test_lineage_of_an_item_learned_with_transfer(make_repo, tables, kb):
    repo = make_repo()
    source = repo.put(tables("hunter1", "2v1", 1.0), description("hunter1", "2v1"))
    mapping = kb.resolve("hunter1", "hunter3", "2v1", "3v1")
    derived = {
        "item": source.id,
        "mapping": mapping_hash(mapping),
        "source_agent": "hunter1",
        "target_agent": "hunter3",
        "source_task": "2v1",
        "target_task": "3v1",
    }
    target = repo.put(tables("hunter3", "3v1"), description("hunter3", "3v1", derived_from=[derived]))
    lineage = repo.lineage(target.id)
    assert lineage.item.id == target.id
    found = [(step.mapping, node.item.id) for step, node in lineage.sources]
    assert found == [(mapping_hash(mapping), source.id)]
    assert repo.get(target.id).description.derived_from[0].target_task == "3v1"
    query = "ASK { ?target prov:qualifiedDerivation [ prov:entity ?source ; prov:hadPlan [ a prov:Plan ] ] }"
    assert repo.query(query)["boolean"] is True


def test_a_source_that_is_not_in_the_repository_is_refused(make_repo, tables):
    repo = make_repo()
    derived = {
        "item": "0" * 64,
        "mapping": "1" * 64,
        "source_agent": "hunter1",
        "target_agent": "hunter3",
        "source_task": "2v1",
        "target_task": "3v1",
    }
    with pytest.raises(KnowledgeError, match="source item is not in the repository"):
        repo.put(tables("hunter3", "3v1"), description("hunter3", "3v1", derived_from=[derived]))
    assert repo.list() == []


def test_select_for_a_known_environment_returns_the_agents_own_best(make_repo, tables):
    repo = make_repo()
    worse = repo.put(tables("hunter1", "2v1", 1.0), description("hunter1", "2v1", mean_steps_last_100=80.0))
    better = repo.put(tables("hunter1", "2v1", 2.0), description("hunter1", "2v1", mean_steps_last_100=20.0))
    repo.put(tables("hunter2", "2v1"), description("hunter2", "2v1", mean_steps_last_100=5.0))
    choices = repo.select("hunter1", "2v1", GRID)
    assert [choice.item.id for choice in choices] == [better.id, worse.id]
    assert choices[0].known and "own knowledge" in choices[0].reason


def test_select_for_an_unknown_environment_ranks_others_through_oitm(make_repo, tables):
    # hunter 3 in 3v1 has no knowledge. Both 2v1 sources cover all its actions and slots; hunter 3's lower
    # right and lower left meet hunter 2's diagonals at their own class (MoveBackRight, level 4) but hunter
    # 1's {back, right} only at level 3, the other rows alike: hunter 2's knowledge is the more specific.
    repo = make_repo()
    one = repo.put(tables("hunter1", "2v1"), description("hunter1", "2v1"))
    two = repo.put(tables("hunter2", "2v1"), description("hunter2", "2v1"))
    repo.put(
        tables("hunter1", "2v1", 3.0),
        description("hunter1", "2v1", grid_size=GRID, seed=5, mean_steps_last_100=99.0),
    )
    choices = repo.select("hunter3", "3v1", GRID)
    assert {choice.item.id for choice in choices} >= {one.id, two.id}
    assert not any(choice.known for choice in choices)
    assert all("through OITM" in choice.reason for choice in choices)
    by_id = {choice.item.id: choice for choice in choices}
    assert by_id[one.id].coverage == by_id[two.id].coverage == 1.0
    assert by_id[two.id].relative_level > by_id[one.id].relative_level
    assert choices[0].item.id == two.id


def test_select_ignores_items_of_another_grid(make_repo, tables):
    repo = make_repo()
    repo.put(tables("hunter1", "2v1", grid=2), description("hunter1", "2v1", grid_size=2))
    assert repo.select("hunter1", "2v1", GRID) == []


def test_verify_finds_an_altered_blob(make_repo, tables):
    repo = make_repo()
    item = repo.put(tables("hunter1", "2v1"), description("hunter1", "2v1"))
    path = repo.blobs.path(item.id)
    data = bytearray(path.read_bytes())
    data[-30] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(KnowledgeError, match="SHA-256 is not its id"):
        repo.load(item.id)
    assert len(repo.verify()) == 1 and item.id in repo.verify()[0]


def test_an_unknown_id_and_a_malformed_id(make_repo):
    repo = make_repo()
    with pytest.raises(KnowledgeError, match="no such item"):
        repo.get("a" * 64)
    with pytest.raises(KnowledgeError, match="SHA-256 in hex"):
        repo.get("../../etc/passwd")


def test_a_push_stopped_between_its_blob_and_its_description_is_undone(make_repo, tables, monkeypatch):
    repo = make_repo()
    kept = repo.put(tables("hunter1", "2v1", 1.0), description("hunter1", "2v1"))

    def stop(*args):
        raise KeyboardInterrupt  # as a kill would, after the blob is in place and before the description

    with monkeypatch.context() as patch:
        patch.setattr(repo.graphs, "add_graph", stop)
        with pytest.raises(KeyboardInterrupt):
            repo.put(tables("hunter1", "2v1", 2.0), description("hunter1", "2v1"))
    assert len(repo.blobs.ids()) == 2  # the blob of the stopped push is there, but no item names it
    dead = repo.blobs.staging / "999999999-x.npz"  # a staged file of a process that no longer runs
    dead.write_bytes(b"partial")
    removed = repo.recover()
    assert len(removed) == 2 and repo.blobs.ids() == [kept.id] and not dead.exists()
    assert [item.id for item in repo.list()] == [kept.id] and repo.verify() == []


def test_a_lineage_too_large_to_show_is_an_error(make_repo, tables, kb):
    repo = make_repo()
    source = repo.put(tables("hunter1", "2v1", 1.0), description("hunter1", "2v1"))
    step = {
        "item": source.id,
        "mapping": "0" * 64,
        "source_agent": "hunter1",
        "target_agent": "hunter2",
        "source_task": "2v1",
        "target_task": "2v1",
    }
    target = repo.put(tables("hunter2", "2v1"), description("hunter2", "2v1", derived_from=[step]))
    assert len(repo.lineage(target.id, max_nodes=2).sources) == 1
    with pytest.raises(KnowledgeError, match="too large"):
        repo.lineage(target.id, max_nodes=1)


def test_a_folder_held_by_a_server_is_refused_at_once(make_repo, tables):
    served = make_repo(resident=True)  # as kcf serve opens it
    served.put(tables("hunter1", "2v1"), description("hunter1", "2v1"))
    other = make_repo()  # another process would wait for the lock; it is told at once
    with pytest.raises(KnowledgeError, match="served by kcf serve"):
        other.list()
    served.close()
    assert len(other.list()) == 1
