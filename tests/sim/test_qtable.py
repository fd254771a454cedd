"""Saving and loading learned Q-tables (kcf.sim.qtable)."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from kcf.errors import KnowledgeError
from kcf.sim.qtable import load_q_table, read_metadata, save_q_table
from tests.sim.sim_specs import agent, task

N = 3  # 9 * 10 * 10 = 900 states for 2v1


@pytest.fixture()
def table():
    rng = np.random.default_rng(0)
    return rng.random((900, 5), dtype=np.float32)


def test_round_trip_keeps_every_bit(tmp_path, table):
    path = tmp_path / "knowledge" / "hunter1.npz"
    save_q_table(path, table, agent=agent("hunter1"), task=task(2), grid_size=N, meta={"seed": 3})
    loaded = load_q_table(path, agent=agent("hunter1"), task=task(2), grid_size=N)
    assert loaded.dtype == np.float32
    np.testing.assert_array_equal(loaded, table)
    meta = read_metadata(path)
    assert meta["agent"] == "hunter1" and meta["task"] == "2v1" and meta["grid_size"] == N
    assert meta["actions"][2] == "https://w3id.org/kcf/actions#hunter1_right"
    assert meta["slots"][0].endswith("s2v1_self") and meta["meta"] == {"seed": 3}


def test_the_write_is_atomic_and_leaves_no_temporary(tmp_path, table):
    path = tmp_path / "h.npz"
    save_q_table(path, table, agent=agent("hunter1"), task=task(2), grid_size=N)
    save_q_table(path, table * 2, agent=agent("hunter1"), task=task(2), grid_size=N)  # overwrite
    assert sorted(os.listdir(tmp_path)) == ["h.npz"]
    np.testing.assert_array_equal(
        load_q_table(path, agent=agent("hunter1"), task=task(2), grid_size=N), table * 2
    )


def test_a_failed_write_keeps_the_old_file(tmp_path, table):
    path = tmp_path / "h.npz"
    save_q_table(path, table, agent=agent("hunter1"), task=task(2), grid_size=N)
    with pytest.raises(KnowledgeError, match="JSON"):
        save_q_table(path, table, agent=agent("hunter1"), task=task(2), grid_size=N, meta={"bad": object()})
    np.testing.assert_array_equal(
        load_q_table(path, agent=agent("hunter1"), task=task(2), grid_size=N), table
    )
    assert sorted(os.listdir(tmp_path)) == ["h.npz"]


def test_saving_a_table_of_the_wrong_shape(tmp_path):
    with pytest.raises(KnowledgeError, match=r"\(900, 4\) does not fit hunter1"):
        save_q_table(
            tmp_path / "x.npz",
            np.zeros((900, 4), np.float32),
            agent=agent("hunter1"),
            task=task(2),
            grid_size=N,
        )


@pytest.mark.parametrize(
    ("load_as", "key"),
    [
        ({"agent": agent("hunter2")}, "agent"),  # same shape, another agent type
        ({"agent": agent("hunter3")}, "agent"),
        ({"task": task(3)}, "task"),
        ({"grid_size": 4}, "grid_size"),
    ],
)
def test_loading_for_other_spaces_is_refused(tmp_path, table, load_as, key):
    path = tmp_path / "h1.npz"
    save_q_table(path, table, agent=agent("hunter1"), task=task(2), grid_size=N)
    spec = {"agent": agent("hunter1"), "task": task(2), "grid_size": N, **load_as}
    with pytest.raises(KnowledgeError, match=f"{key} mismatch") as info:
        load_q_table(path, **spec)
    assert str(path) in str(info.value)


def test_renamed_actions_are_detected(tmp_path, table):
    path = tmp_path / "h1.npz"
    save_q_table(path, table, agent=agent("hunter1"), task=task(2), grid_size=N)
    moves = [("front", 0, 1), ("back", 0, -1), ("left", -1, 0), ("right", 1, 0), ("stop", 0, 0)]  # swapped
    with pytest.raises(KnowledgeError, match="actions mismatch"):
        load_q_table(path, agent=agent("hunter1", moves), task=task(2), grid_size=N)


def test_a_tampered_array_shape(tmp_path):
    path = tmp_path / "h1.npz"
    meta = {
        "format": "kcf-q-table",
        "version": 1,
        "agent": "hunter1",
        "actions": [a.iri for a in agent("hunter1").actions],
        "task": "2v1",
        "slots": [s.iri for s in task(2).slots],
        "grid_size": N,
        "shape": [900, 5],
    }
    np.savez(path, q_table=np.zeros((10, 5), np.float32), metadata=np.array(json.dumps(meta)))
    with pytest.raises(KnowledgeError, match=r"stored array is float32\(10, 5\)"):
        load_q_table(path, agent=agent("hunter1"), task=task(2), grid_size=N)


@pytest.mark.parametrize("content", [b"not a zip", b""])
def test_corrupt_or_missing_files(tmp_path, content):
    path = tmp_path / "broken.npz"
    path.write_bytes(content)
    with pytest.raises(KnowledgeError, match="cannot read") as info:
        load_q_table(path, agent=agent("hunter1"), task=task(2), grid_size=N)
    assert "broken.npz" in str(info.value)
    with pytest.raises(KnowledgeError, match="no such Q-table file"):
        load_q_table(tmp_path / "missing.npz", agent=agent("hunter1"), task=task(2), grid_size=N)


def test_an_npz_that_is_not_a_q_table(tmp_path):
    path = tmp_path / "other.npz"
    np.savez(path, weights=np.zeros(3))
    with pytest.raises(KnowledgeError, match="not a kcf Q-table"):
        load_q_table(path, agent=agent("hunter1"), task=task(2), grid_size=N)


def test_a_saved_file_gets_the_permissions_of_any_new_file(tmp_path, table):
    # a shared knowledge folder: others must be able to read the tables (not 0600 like a private temp file)
    old = os.umask(0o022)
    try:
        save_q_table(tmp_path / "h.npz", table, agent=agent("hunter1"), task=task(2), grid_size=N)
    finally:
        os.umask(old)
    assert (tmp_path / "h.npz").stat().st_mode & 0o777 == 0o644


def test_a_write_that_fails_midway_keeps_the_old_file(tmp_path, table, monkeypatch):
    path = tmp_path / "h.npz"
    save_q_table(path, table, agent=agent("hunter1"), task=task(2), grid_size=N)

    def disk_full(stream, **entries):
        stream.write(b"PK partial")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez", disk_full)
    with pytest.raises(KnowledgeError, match="cannot write the Q-table: No space left on device"):
        save_q_table(path, table * 3, agent=agent("hunter1"), task=task(2), grid_size=N)
    monkeypatch.undo()
    assert sorted(os.listdir(tmp_path)) == ["h.npz"]
    np.testing.assert_array_equal(
        load_q_table(path, agent=agent("hunter1"), task=task(2), grid_size=N), table
    )


def test_an_unwritable_destination_is_a_knowledge_error(tmp_path, table):
    (tmp_path / "plain_file").write_text("x")
    with pytest.raises(KnowledgeError, match="cannot write the Q-table") as info:
        save_q_table(
            tmp_path / "plain_file" / "h.npz", table, agent=agent("hunter1"), task=task(2), grid_size=N
        )
    assert "plain_file" in str(info.value)


@pytest.mark.parametrize("bad", [np.nan, np.inf, 1e300])  # 1e300 overflows float32 to inf
def test_a_table_with_nan_or_infinity_is_not_saved(tmp_path, table, bad):
    spoiled = table.astype(np.float64)
    spoiled[7, 2] = bad
    with pytest.raises(KnowledgeError, match=r"holds 1 value\(s\) that are NaN or infinite"):
        save_q_table(tmp_path / "h.npz", spoiled, agent=agent("hunter1"), task=task(2), grid_size=N)
    assert not (tmp_path / "h.npz").exists()


def test_a_stored_table_with_nan_is_not_loaded(tmp_path, table):
    path = tmp_path / "h1.npz"
    save_q_table(path, table, agent=agent("hunter1"), task=task(2), grid_size=N)
    with np.load(path) as archive:
        metadata = archive["metadata"]
    spoiled = table.copy()
    spoiled[0, 0] = spoiled[5, 4] = np.nan
    np.savez(path, q_table=spoiled, metadata=metadata)
    with pytest.raises(KnowledgeError, match=r"holds 2 value\(s\) that are NaN"):
        load_q_table(path, agent=agent("hunter1"), task=task(2), grid_size=N)


def test_metadata_must_be_strict_json(tmp_path, table):
    with pytest.raises(KnowledgeError, match="not JSON-serialisable"):
        save_q_table(
            tmp_path / "h.npz", table, agent=agent("hunter1"), task=task(2), grid_size=N, meta={"x": np.nan}
        )
