"""Bad content is refused with a clear error and stores nothing: truncated or altered blobs, wrong shapes
and dtypes, oversize uploads, pickled or object arrays, zip bombs, bad descriptions; and the repository's
SPARQL refuses updates, SERVICE and FROM of a graph it does not hold."""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest

from kcf.errors import KcfError, KnowledgeError, QueryError
from tests.knowledge.conftest import description, table_bytes


def npz(**arrays) -> bytes:
    stream = io.BytesIO()
    np.savez(stream, **arrays)
    return stream.getvalue()


def metadata_of(blob: bytes) -> np.ndarray:
    with np.load(io.BytesIO(blob), allow_pickle=False) as archive:
        return archive["metadata"]


def assert_refused(repo, blob, desc, match):
    with pytest.raises(KcfError, match=match):
        repo.put(blob, desc)
    assert repo.list() == []
    assert repo.blobs.ids() == []


@pytest.fixture(scope="module")
def repo(tmp_path_factory, kb):
    """One repository for the module's refusals: each test asserts that it is still empty afterwards."""
    from kcf.knowledge import Repository

    with Repository(tmp_path_factory.mktemp("refusals") / "repo", kb=kb) as shared:
        yield shared


@pytest.fixture(scope="module")
def one_item(tmp_path_factory, kb):
    """One repository holding one item, for the query tests (each asserts that it still holds just that)."""
    from kcf.knowledge import Repository

    with Repository(tmp_path_factory.mktemp("one-item") / "repo", kb=kb) as shared:
        item = shared.put(table_bytes(kb, "hunter1", "2v1"), description("hunter1", "2v1"))
        yield shared, item


def test_a_truncated_blob(repo, tables):
    blob = tables("hunter1", "2v1")
    assert_refused(repo, blob[: len(blob) // 2], description("hunter1", "2v1"), "cannot read the kcf Q-table")


def test_an_altered_blob(repo, tables):
    blob = bytearray(tables("hunter1", "2v1"))
    blob[200] ^= 0xFF  # inside the table's data: the zip member's CRC no longer matches
    assert_refused(repo, bytes(blob), description("hunter1", "2v1"), "cannot read|CRC|Bad")


def test_a_table_of_another_agent(repo, tables):
    assert_refused(repo, tables("hunter3", "2v1"), description("hunter1", "2v1"), "agent mismatch")


def test_a_table_of_another_shape(repo, tables, kb):
    blob = tables("hunter1", "2v1")
    assert_refused(
        repo,
        npz(q_table=np.zeros((900, 4), np.float32), metadata=metadata_of(blob)),
        description("hunter1", "2v1"),
        "expected float32",
    )


def test_a_table_of_another_grid(repo, tables):
    assert_refused(repo, tables("hunter1", "2v1"), description("hunter1", "2v1", grid_size=4), "mismatch")


@pytest.mark.parametrize("dtype", [np.float64, np.int32, np.float16])
def test_a_table_of_another_dtype(repo, tables, dtype):
    blob = tables("hunter1", "2v1")
    assert_refused(
        repo,
        npz(q_table=np.zeros((900, 5), dtype), metadata=metadata_of(blob)),
        description("hunter1", "2v1"),
        "expected float32",
    )


def test_an_object_array_is_never_unpickled(repo, tables):
    blob = tables("hunter1", "2v1")
    stream = io.BytesIO()
    np.savez(
        stream, q_table=np.array([{"a": 1}] * 4500, dtype=object).reshape(900, 5), metadata=metadata_of(blob)
    )
    assert_refused(repo, stream.getvalue(), description("hunter1", "2v1"), "expected float32")


def test_a_pickle_is_not_an_npz(repo):
    import pickle

    assert_refused(repo, pickle.dumps({"q_table": [1, 2]}), description("hunter1", "2v1"), "cannot read")


def test_a_zip_bomb_is_refused_before_inflating(repo, tables):
    stream = io.BytesIO()
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f4", "fortran_order": False, "shape": (8 * 2**20,)}
    )
    with zipfile.ZipFile(stream, "w", zipfile.ZIP_DEFLATED) as archive:
        meta = io.BytesIO()
        np.lib.format.write_array(meta, metadata_of(tables("hunter1", "2v1")))
        archive.writestr("metadata.npy", meta.getvalue())
        with archive.open("q_table.npy", "w") as member:
            member.write(header.getvalue())
            for _ in range(32):
                member.write(bytes(2**20))
    assert len(stream.getvalue()) < 200_000
    assert_refused(repo, stream.getvalue(), description("hunter1", "2v1"), "inflates to 32.0 MiB")


def test_an_upload_over_the_limit(make_repo, tables):
    small = make_repo("small", max_upload_bytes=10_000)
    assert_refused(small, tables("hunter1", "2v1"), description("hunter1", "2v1"), "over the upload limit")


def test_nan_values_are_not_knowledge(repo, tables):
    blob = tables("hunter1", "2v1")
    table = np.zeros((900, 5), np.float32)
    table[3, 3] = np.nan
    assert_refused(repo, npz(q_table=table, metadata=metadata_of(blob)), description("hunter1", "2v1"), "NaN")


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"agent": "hunter9"}, "unknown agent type 'hunter9'"),
        ({"grid_size": "7"}, "grid_size: expected an integer"),
        ({"seed": -1}, "seed: must be a non-negative"),
        ({"colour": "red"}, "unknown field"),
        ({"derived_from": [{"item": "x"}]}, r"derived_from\[0\]"),
        ({"episodes": True}, "episodes: expected an integer"),
    ],
)
def test_bad_descriptions(repo, tables, changes, match):
    assert_refused(repo, tables("hunter1", "2v1"), {**description("hunter1", "2v1"), **changes}, match)


def test_a_stored_blob_that_was_replaced_is_not_read(make_repo, tables):
    repo = make_repo()
    item = repo.put(tables("hunter1", "2v1", 1.0), description("hunter1", "2v1"))
    repo.blobs.path(item.id).write_bytes(tables("hunter1", "2v1", 2.0))  # a valid table, but not this one
    with pytest.raises(KnowledgeError, match="SHA-256 is not its id"):
        repo.blob(item.id)


@pytest.mark.parametrize(
    ("query", "match"),
    [
        ("INSERT DATA { <urn:a> <urn:b> <urn:c> }", "INSERT is an update, refused"),
        ("DROP ALL", "DROP is an update"),
        ("LOAD <file:///etc/passwd>", "LOAD is an update"),
        ("SELECT * FROM <file:///etc/passwd> { ?s ?p ?o }", "FROM <file:///etc/passwd> is refused"),
        ("SELECT * FROM NAMED <http://127.0.0.1:9/g> { GRAPH ?g { ?s ?p ?o } }", "FROM NAMED .* is refused"),
        ("SELECT * { SERVICE <http://127.0.0.1:9/sparql> { ?s ?p ?o } }", "SERVICE .* is refused"),
        ("SELECT * { ?s ?p ", "query failed"),
    ],
)
def test_the_repository_query_is_sandboxed(one_item, query, match):
    repo, item = one_item
    with pytest.raises(QueryError, match=match):
        repo.query(query)
    assert [summary.id for summary in repo.list()] == [item.id]


def test_a_query_has_a_result_limit(one_item):
    repo, _ = one_item
    with pytest.raises(QueryError, match="more than 10 solutions"):
        repo.query("SELECT * { ?s ?p ?o }", limit=10)


def test_from_may_name_an_item_graph(one_item):
    repo, item = one_item
    rows = repo.query(f"SELECT ?seed FROM <urn:kcf:item:{item.id}> {{ ?run kcf:seed ?seed }}")
    assert [row["seed"]["value"] for row in rows["results"]["bindings"]] == ["1"]
    assert json.dumps(rows)  # plain JSON data
