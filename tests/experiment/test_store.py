"""The knowledge store (kcf.experiment.store): a source is learned once and shared, entries are written
atomically and readable by the team, and a corrupt or unwritable store is a clear error."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kcf.errors import KcfError, KnowledgeError
from kcf.experiment.runner import run_experiments
from kcf.experiment.store import KnowledgeStore, content_key
from kcf.paths import EXPERIMENT_DIR
from tests.experiment.runs import curves, mode, plan_of


@pytest.mark.slow  # three tiny runs
def test_the_source_is_learned_once_and_shared_between_conditions(tmp_path: Path, kb) -> None:
    # two conditions of source_2v1.yaml; both 2v1 targets (a 3v1 target's tables cost a second more to fill)
    names = ("self_transfer", "different_action_space")
    plans = [plan_of(kb, EXPERIMENT_DIR / f"{name}.yaml") for name in names]
    run_experiments(plans, [tmp_path / p.name for p in plans], jobs=1)
    store = KnowledgeStore(tmp_path / "knowledge")
    entries = sorted(p for p in (tmp_path / "knowledge").glob("*/*") if (p / "meta.json").is_file())
    assert len(entries) == 2  # one per seed, not one per condition and seed
    meta = json.loads((entries[0] / "meta.json").read_text())
    assert meta["episodes"] == 20 and [h["name"] for h in meta["hunters"]] == ["hunter1", "hunter2"]
    assert store.has(entries[0].name)
    # A third condition later reuses the stored knowledge: no source run, the same with-transfer curves.
    again = plan_of(kb, EXPERIMENT_DIR / "self_transfer.yaml")
    run_experiments([again], [tmp_path / "again"], jobs=1)
    assert curves(tmp_path / "again") == curves(tmp_path / "self_transfer")
    assert len([p for p in (tmp_path / "knowledge").glob("*/*") if (p / "meta.json").is_file()]) == 2


def test_knowledge_store_round_trip_is_atomic_and_first_writer_wins(tmp_path: Path, kb) -> None:
    hunters, task = (kb.agent("hunter1"), kb.agent("hunter2")), kb.task("2v1")
    n_states = task.n_states(7)
    tables = [np.full((n_states, 5), 0.25, dtype=np.float32), np.full((n_states, 5), 0.5, dtype=np.float32)]
    store = KnowledgeStore(tmp_path / "store")
    key = content_key({"anything": 1})
    common = {"description": {"anything": 1}, "hunters": hunters, "task": task, "grid_size": 7}
    store.put(key, q_tables=tables, steps=np.array([3, 2, 1]), **common)
    store.put(key, q_tables=[t * 0 for t in tables], steps=np.array([9]), **common)  # same key again
    entry = store.get(key, hunters=hunters, task=task, grid_size=7)
    assert entry is not None and entry.steps.tolist() == [3, 2, 1]
    assert float(entry.q_tables[1][0, 0]) == 0.5
    assert [p.name for p in entry.path.parent.iterdir()] == [key]  # no staging directory left behind
    assert store.get(content_key({"other": 2}), hunters=hunters, task=task, grid_size=7) is None
    with pytest.raises(KcfError):  # the stored tables do not fit hunter3's 6 actions
        store.get(key, hunters=(kb.agent("hunter3"), kb.agent("hunter2")), task=task, grid_size=7)


def store_entry(kb, root: Path) -> tuple[KnowledgeStore, str, dict]:
    hunters, task = (kb.agent("hunter1"), kb.agent("hunter2")), kb.task("2v1")
    tables = [np.full((task.n_states(7), 5), 0.25, dtype=np.float32) for _ in hunters]
    store, key = KnowledgeStore(root), content_key({"test": 1})
    common = {"hunters": hunters, "task": task, "grid_size": 7}
    store.put(key, description={"test": 1}, q_tables=tables, steps=np.array([3, 2]), **common)
    return store, key, common


def test_a_knowledge_entry_is_readable_by_the_team_sharing_the_store(tmp_path, kb, umask_022) -> None:
    store, key, _ = store_entry(kb, tmp_path / "store")
    entry = store.entry_path(key)
    assert mode(entry) == 0o755  # not mkdtemp's private 0o700
    assert {mode(p) for p in entry.iterdir()} == {0o644}
    expected = ["hunter-0.npz", "hunter-1.npz", "meta.json", "steps.npy"]
    assert sorted(p.name for p in entry.iterdir()) == expected


def test_a_corrupt_or_unwritable_store_is_a_knowledge_error_with_a_way_out(tmp_path, kb) -> None:
    store, key, common = store_entry(kb, tmp_path / "store")
    (store.entry_path(key) / "hunter-1.npz").write_bytes(b"not a table")
    with pytest.raises(KnowledgeError) as caught:
        store.get(key, **common)
    assert "delete this entry" in (caught.value.hint or "")
    (tmp_path / "file").write_text("")
    with pytest.raises(KnowledgeError, match="cannot write the knowledge store"):
        store_entry(kb, tmp_path / "file" / "store")
