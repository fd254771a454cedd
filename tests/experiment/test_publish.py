"""``kcf run --repo``: every learned table is published with its lineage, and a second run of the same source
configuration reuses the stored knowledge instead of learning it again."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import pytest

from kcf.experiment import runner
from kcf.experiment.runner import run_experiments
from kcf.knowledge import Repository, mapping_hash
from kcf.knowledge.curve import read_curve
from kcf.paths import EXPERIMENT_DIR
from tests.experiment.runs import curves, plan_of


@pytest.mark.slow  # two tiny runs and six pushes of 2.4 MB tables
def test_a_run_publishes_sources_and_targets_with_lineage_and_a_second_run_reuses_them(
    tmp_path: Path, kb, monkeypatch
) -> None:
    # different_action_space: hunter1 and hunter2 learn 2v1 (the source); hunter2 <- hunter1 and
    # hunter3 <- hunter2 learn it again with transfer, and alone (the control arm).
    plan = plan_of(kb, EXPERIMENT_DIR / "different_action_space.yaml", seeds=1)
    with Repository(tmp_path / "repo", kb=kb) as repo:
        run_experiments([plan], [tmp_path / "first"], jobs=1, repository=repo)
        items = repo.list()
        sources = sorted((i for i in items if i.label.startswith("source")), key=lambda i: i.position)
        assert [(i.agent, i.position) for i in sources] == [("hunter1", 0), ("hunter2", 1)]
        with_transfer = sorted((i for i in items if "with_transfer" in i.label), key=lambda i: i.position)
        alone = [i for i in items if "without_transfer" in i.label]
        assert [i.agent for i in with_transfer] == ["hunter2", "hunter3"] and len(alone) == 2
        assert len(items) == 6 and all(not i.derived_from for i in alone)
        assert [i.derived_from for i in with_transfer] == [(sources[0].id,), (sources[1].id,)]
        lineage = repo.lineage(with_transfer[1].id)
        (step, parent), = lineage.sources
        assert parent.item.id == sources[1].id
        assert step.mapping == mapping_hash(kb.resolve("hunter2", "hunter3", "2v1", "2v1"))
        assert repo.get(sources[0].id).description.episodes == plan.source.episodes
        assert repo.verify() == []
        # every item carries the curve of the run that learned it: a target's is its arm's in curves.csv
        rows = list(csv.DictReader(io.StringIO(curves(tmp_path / "first"))))
        for arm, published in (("with_transfer", with_transfer), ("without_transfer", alone)):
            expected = [float(row["steps"]) for row in rows if row["arm"] == arm]
            assert len(expected) == 20  # one seed of 20 episodes: at most 2,000 points, so kept whole
            for item in published:
                curve = read_curve(repo.blobs.path(item.id))
                assert curve is not None and (curve.episodes, curve.bin) == (20, 1), item.label
                assert curve.steps.tolist() == expected, item.label
        for item in sources:
            curve = read_curve(repo.blobs.path(item.id))
            assert curve is not None and curve.episodes == plan.source.episodes == len(curve.steps)

        executed: list[str] = []
        real = runner.execute
        monkeypatch.setattr(runner, "execute", lambda job: executed.append(type(job).__name__) or real(job))
        run_experiments([plan], [tmp_path / "second"], jobs=1, repository=repo)
        assert "SourceJob" not in executed and executed.count("TargetJob") == 2
        assert len(repo.list()) == 6  # the same seeds learn the same tables: nothing new to store
    assert (tmp_path / "first" / "curves.csv").read_text() == (tmp_path / "second" / "curves.csv").read_text()
