"""The experiment runner (kcf.experiment.runner): transfer from a trained source helps, a resumed run gives
the uninterrupted results, an existing run is refused without --resume or --force, progress is counted."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kcf.errors import ConfigError
from kcf.experiment.rundir import RunDirectory
from kcf.experiment.runner import run_experiments
from kcf.paths import EXPERIMENT_DIR
from tests.experiment.runs import curves, plan_of, planned_jobs


def run_self_transfer(tmp_path: Path, kb, source_episodes: int) -> dict:
    plan = plan_of(
        kb,
        EXPERIMENT_DIR / "self_transfer.yaml",
        seeds=3,
        episodes=100,
        window=100,
        source_episodes=source_episodes,
    )
    (run_dir,) = run_experiments([plan], [tmp_path / f"self-{source_episodes}"], jobs=1)
    return json.loads((run_dir / "metrics.json").read_text())["self_transfer"]


@pytest.mark.slow  # 1500 source episodes for each of 3 seeds
def test_self_transfer_from_a_trained_source_shortens_the_early_episodes(tmp_path: Path, kb) -> None:
    trained = run_self_transfer(tmp_path, kb, source_episodes=1500)
    assert trained["RJS"]["mean"] < 0.8 and trained["pooled"]["RJS"] < 0.8
    assert all(value < 1.0 for value in trained["RJS"]["per_seed"])
    assert trained["JS"]["mean"] > 0
    # The control: a source that has learned (almost) nothing transfers (almost) nothing.
    untrained = run_self_transfer(tmp_path, kb, source_episodes=1)
    assert untrained["pooled"]["RJS"] > 0.8


@pytest.mark.slow  # four tiny runs
def test_resume_after_an_interruption_gives_the_uninterrupted_results(tmp_path: Path, kb) -> None:
    path = EXPERIMENT_DIR / "self_transfer.yaml"
    (whole,) = run_experiments(
        [plan_of(kb, path, seeds=3)], [tmp_path / "whole" / "run"], jobs=1
    )
    # "Interrupted" after one seed: a run of seed 0 only, then a resumed run of all three seeds.
    target = tmp_path / "parts" / "run"
    run_experiments([plan_of(kb, path, seeds=1)], [target], jobs=1)
    first_seed = RunDirectory(target).read_seed("with_transfer", 0).steps
    run_experiments([plan_of(kb, path, seeds=3)], [target], jobs=2, resume=True)
    assert curves(target) == curves(whole)
    assert np.array_equal(RunDirectory(target).read_seed("with_transfer", 0).steps, first_seed)
    # A lost seed result (killed before it was written) is recomputed identically.
    RunDirectory(target).seed_path("without_transfer", 2).unlink()
    (target / "curves.csv").unlink()
    run_experiments([plan_of(kb, path, seeds=3)], [target], jobs=1, resume=True)
    assert curves(target) == curves(whole)


@pytest.mark.slow  # a learning run
def test_an_existing_run_is_refused_without_resume_or_force(tmp_path: Path, kb) -> None:
    plan = plan_of(kb, EXPERIMENT_DIR / "self_transfer.yaml", seeds=1)
    run_experiments([plan], [tmp_path / "run"], jobs=1)
    with pytest.raises(ConfigError, match="already holds a run") as caught:
        run_experiments([plan], [tmp_path / "run"], jobs=1)
    assert "--resume" in (caught.value.hint or "")
    other = plan_of(kb, EXPERIMENT_DIR / "self_transfer.yaml", seeds=1, episodes=30)
    with pytest.raises(ConfigError, match="different experiment"):
        run_experiments([other], [tmp_path / "run"], jobs=1, resume=True)
    run_experiments([other], [tmp_path / "run"], jobs=1, force=True)
    assert len(curves(tmp_path / "run").splitlines()) == 1 + 2 * 30


@pytest.mark.slow  # over 2 s: a run, a subprocess or a server
def test_progress_counts_runs_episodes_and_finished_seeds(tmp_path: Path, kb) -> None:
    class Recorder:
        def __init__(self) -> None:
            self.calls: list[tuple] = []

        def start(self, total_runs, total_episodes, total_seeds, seeds_done) -> None:
            self.calls.append(("start", total_runs, total_episodes, total_seeds, seeds_done))

        def advance(self, label, episodes, seeds_done) -> None:
            self.calls.append(("advance", label, episodes, seeds_done))

    plan = plan_of(kb, EXPERIMENT_DIR / "self_transfer.yaml", seeds=2, episodes=20, source_episodes=30)
    recorder = Recorder()
    run_experiments([plan], [tmp_path / "run"], jobs=1, progress=recorder)
    # 2 sources of 30 episodes + 2 seeds x 2 arms of 20 episodes = 6 runs, 140 episodes, 2 seeds
    assert recorder.calls[0] == ("start", 6, 140, 2, 0)
    advances = recorder.calls[1:]
    assert len(advances) == 6 and sum(call[2] for call in advances) == 140
    assert advances[-1][3] == 2 and [call[3] for call in advances] == sorted(call[3] for call in advances)
    # resumed with one seed more: only that seed's runs remain, two seeds already done
    more = plan_of(kb, EXPERIMENT_DIR / "self_transfer.yaml", seeds=3, episodes=20, source_episodes=30)
    recorder = Recorder()
    run_experiments([more], [tmp_path / "run"], jobs=1, progress=recorder, resume=True)
    assert recorder.calls[0] == ("start", 3, 70, 3, 2) and recorder.calls[-1][3] == 3


def without_timing(metrics: dict) -> dict:
    """metrics.json without the wall times (which differ between any two runs)."""
    return {name: {k: v for k, v in entry.items() if k != "elapsed_s"} for name, entry in metrics.items()}


@pytest.mark.slow  # two tiny experiments of 5 seeds
def test_lanes_give_the_metrics_of_single_runs(tmp_path: Path, kb) -> None:
    plan = plan_of(kb, EXPERIMENT_DIR / "self_transfer.yaml", seeds=5)
    (alone,) = run_experiments([plan], [tmp_path / "alone" / "run"], jobs=1, lanes=1)
    (lanes,) = run_experiments([plan], [tmp_path / "lanes" / "run"], jobs=2, lanes=3)
    metrics = [json.loads((path / "metrics.json").read_text()) for path in (alone, lanes)]
    assert without_timing(metrics[0]) == without_timing(metrics[1])
    assert curves(alone) == curves(lanes)


def test_lane_groups_keep_keys_apart_and_sizes_even(kb) -> None:
    from kcf.experiment.runner import lane_groups, lane_key

    plan = plan_of(kb, EXPERIMENT_DIR / "self_transfer.yaml", seeds=7)

    jobs = planned_jobs([plan])  # 7 sources, then 7 without-transfer targets
    groups = lane_groups(jobs, {plan.name: 3, lane_key(jobs[0]): 8})
    assert [len(group) for group in groups] == [7, 3, 2, 2]
    assert all(len({lane_key(job) for job in group}) == 1 for group in groups)
    assert [job for group in groups for job in group] == jobs  # every job once, sources first
    assert [len(group) for group in lane_groups(jobs, {})] == [1] * 14
