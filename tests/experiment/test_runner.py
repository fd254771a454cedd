"""Running experiments: smoke runs of every shipped file, transfer that works, resume, jobs, backends."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kcf.cli import main
from kcf.config.schema import load_experiment, with_overrides
from kcf.errors import ConfigError, KcfError
from kcf.experiment.plan import build_plan
from kcf.experiment.rundir import RunDirectory
from kcf.experiment.runner import run_experiments
from kcf.experiment.store import KnowledgeStore
from kcf.paths import EXPERIMENT_DIR, ONTOLOGY_DIR

EXPERIMENT_FILES = sorted(EXPERIMENT_DIR.glob("*.yaml"))
TINY = {"seeds": 2, "episodes": 20, "source_episodes": 20, "window": 10}


def plan_of(kb, path: Path, **overrides):
    return build_plan(with_overrides(load_experiment(path), **{**TINY, **overrides}), kb)


def curves(run_dir: Path) -> str:
    return (run_dir / "curves.csv").read_text(encoding="utf-8")


def is_experiment(path: Path) -> bool:
    import yaml

    return "target" in yaml.safe_load(path.read_text(encoding="utf-8"))


def test_every_yaml_file_is_an_experiment_or_the_source_of_one() -> None:
    experiments = [path for path in EXPERIMENT_FILES if is_experiment(path)]
    sources = {load_experiment(path).origin.source_path for path in experiments}
    assert len(experiments) >= 4
    assert {path.resolve() for path in EXPERIMENT_FILES} == {p.resolve() for p in experiments} | sources - {
        None
    }


@pytest.mark.parametrize("path", [p for p in EXPERIMENT_FILES if is_experiment(p)], ids=lambda p: p.stem)
def test_smoke_run_of_every_experiment_file(path: Path, tmp_path: Path, kb) -> None:
    plan = plan_of(kb, path)
    (run_dir,) = run_experiments([plan], [tmp_path / plan.name], jobs=1)
    metrics = json.loads((run_dir / "metrics.json").read_text())[plan.name]
    assert set(metrics) >= {"JS", "RJS", "DCS", "RDCS"}
    assert len(metrics["RJS"]["per_seed"]) == 2
    lines = curves(run_dir).splitlines()
    assert lines[0] == "condition,arm,seed,episode,steps"
    assert len(lines) == 1 + 2 * 2 * 20  # arms x seeds x episodes
    assert lines[1].startswith(f"{plan.name},with_transfer,0,1,")


def test_the_paper_conditions_match_table_i(kb) -> None:
    expected = {
        "self_transfer": ("2v1", ["hunter1", "hunter2"], [(0, 0), (1, 1)]),
        "different_action_space": ("2v1", ["hunter2", "hunter3"], [(0, 0), (1, 1)]),
        "different_state_space": ("3v1", ["hunter1", "hunter1", "hunter2"], [(0, 0), (1, 0), (2, 1)]),
        "heterogeneous": ("3v1", ["hunter1", "hunter2", "hunter3"], [(0, 1), (1, 0), (2, 0)]),
    }
    for name, (task, hunters, directions) in expected.items():
        config = load_experiment(EXPERIMENT_DIR / f"{name}.yaml").config
        assert (config.target.task, config.target.hunters) == (task, hunters)
        assert [(d.target, d.source) for d in config.transfer] == directions
        assert (config.source.task, config.source.hunters) == ("2v1", ["hunter1", "hunter2"])
        assert (config.episodes, config.seed_values, config.window) == (10_000, tuple(range(20)), 100)
        assert (config.learning.alpha, config.learning.gamma, config.learning.temperature) == (
            0.1,
            0.99,
            0.01,
        )
        assert config.learning.tau == 0.5 and config.paper_row == name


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


def test_self_transfer_from_a_trained_source_shortens_the_early_episodes(tmp_path: Path, kb) -> None:
    trained = run_self_transfer(tmp_path, kb, source_episodes=1500)
    assert trained["RJS"]["mean"] < 0.8 and trained["pooled"]["RJS"] < 0.8
    assert all(value < 1.0 for value in trained["RJS"]["per_seed"])
    assert trained["JS"]["mean"] > 0
    # The control: a source that has learned (almost) nothing transfers (almost) nothing.
    untrained = run_self_transfer(tmp_path, kb, source_episodes=1)
    assert untrained["pooled"]["RJS"] > 0.8


def test_same_results_with_one_and_two_jobs(tmp_path: Path, kb) -> None:
    plan = plan_of(kb, EXPERIMENT_DIR / "different_action_space.yaml")
    (serial,) = run_experiments([plan], [tmp_path / "one" / plan.name], jobs=1)
    (parallel,) = run_experiments([plan], [tmp_path / "two" / plan.name], jobs=2)
    assert curves(serial) == curves(parallel)
    assert (serial / "metrics.json").read_text() != ""  # written
    one = json.loads((serial / "metrics.json").read_text())
    two = json.loads((parallel / "metrics.json").read_text())
    one[plan.name].pop("elapsed_s"), two[plan.name].pop("elapsed_s")
    assert one == two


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


def test_the_source_is_learned_once_and_shared_between_conditions(tmp_path: Path, kb) -> None:
    plans = [plan_of(kb, EXPERIMENT_DIR / f"{name}.yaml") for name in ("self_transfer", "heterogeneous")]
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


def test_dry_run_prints_the_mapping_tables(capsys) -> None:
    assert main(["run", "--dry-run", str(EXPERIMENT_DIR / "different_action_space.yaml")]) == 0
    text = capsys.readouterr().out
    # The brief's table for hunter2 <- hunter1 (source hunter1, target hunter2)
    assert "hunter2_upper_right <- hunter1_front, hunter1_right" in text
    assert "hunter2_stop        <- hunter1_stop" in text
    # hunter3 <- hunter2: long_front -> {upper_right, upper_left}
    assert "hunter3_long_front  <- hunter2_upper_right, hunter2_upper_left" in text


def test_cli_run_and_refusal(tmp_path: Path, capsys) -> None:
    args = [
        "run",
        str(EXPERIMENT_DIR / "self_transfer.yaml"),
        "--seeds",
        "1",
        "--episodes",
        "20",
        "--source-episodes",
        "20",
        "--out",
        str(tmp_path / "run"),
        "--jobs",
        "1",
        "--quiet",
    ]
    assert main([*args, "--no-report"]) == 2  # window 100 > 20 episodes: a clear error, no traceback
    assert "window" in capsys.readouterr().err
    with_window = tmp_path / "w.yaml"
    text = (EXPERIMENT_DIR / "self_transfer.yaml").read_text().replace("window: 100", "window: 10")
    text = text.replace("source: source_2v1.yaml", f"source: {EXPERIMENT_DIR / 'source_2v1.yaml'}")
    with_window.write_text(text.replace("ontology: ../ontologies", f"ontology: {ONTOLOGY_DIR}"))
    args[1] = str(with_window)
    assert main(args) == 0
    assert (tmp_path / "run" / "report.md").is_file()
    assert main(args) == 2
    assert "already holds a run" in capsys.readouterr().err
    assert main([*args, "--resume"]) == 0


def test_ray_backend_gives_the_local_results(tmp_path: Path, kb) -> None:
    pytest.importorskip("ray")
    plan = plan_of(kb, EXPERIMENT_DIR / "different_state_space.yaml", episodes=15, window=5)
    (local,) = run_experiments([plan], [tmp_path / "local" / plan.name], jobs=1)
    import signal

    def as_kcf_run_does(signum, frame):  # kcf run handles SIGTERM like Ctrl-C; ray.init must not undo it
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, as_kcf_run_does)
    try:
        (ray_run,) = run_experiments(
            [plan], [tmp_path / "ray" / plan.name], backend="ray", jobs=2
        )
        assert signal.getsignal(signal.SIGTERM) is as_kcf_run_does
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert curves(ray_run) == curves(local)


def test_a_killed_run_resumes_to_the_uninterrupted_results(tmp_path: Path, kb, capsys) -> None:
    import signal
    import subprocess
    import sys
    import time

    experiment = EXPERIMENT_DIR / "self_transfer.yaml"
    killed = tmp_path / "killed" / "self"
    budget = ["--seeds", "2", "--episodes", "3000", "--source-episodes", "500", "--jobs", "1", "--quiet"]
    command = [sys.executable, "-c", "from kcf.cli import run; run()", "run", str(experiment), *budget]
    process = subprocess.Popen([*command, "--out", str(killed), "--no-report"])
    deadline = time.monotonic() + 120
    while (
        not list((killed / "seeds").glob("*.npz")) and process.poll() is None and time.monotonic() < deadline
    ):
        time.sleep(0.02)
    exited_by_itself = process.poll()
    process.send_signal(signal.SIGKILL)
    process.wait()
    finished = len(list((killed / "seeds").glob("*.npz")))
    state = f"{finished} seed files, subprocess exit status before the kill: {exited_by_itself}"
    assert exited_by_itself is None and 1 <= finished < 4, state  # it really was interrupted
    assert not (killed / "metrics.json").exists()
    resumed = main(["run", str(experiment), *budget, "--out", str(killed), "--resume", "--no-report"])
    assert resumed == 0, capsys.readouterr().err
    assert (
        main(["run", str(experiment), *budget, "--out", str(tmp_path / "whole" / "het"), "--no-report"]) == 0
    )
    assert curves(killed) == curves(tmp_path / "whole" / "het")


def test_an_unreachable_ray_address_fails_fast_before_writing(tmp_path: Path, kb) -> None:
    plan = plan_of(kb, EXPERIMENT_DIR / "self_transfer.yaml", seeds=1)
    with pytest.raises(ConfigError, match="cannot reach a Ray cluster"):
        run_experiments([plan], [tmp_path / "run"], backend="ray", address="127.0.0.1:1")
    assert not (tmp_path / "run").exists()


def test_knowledge_store_round_trip_is_atomic_and_first_writer_wins(tmp_path: Path, kb) -> None:
    from kcf.experiment.store import content_key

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


def test_ctrl_c_keeps_the_written_seeds_and_prints_the_command_that_continues(
    tmp_path: Path, capsys, monkeypatch
) -> None:
    import shlex

    from kcf.experiment import rundir

    experiment = str(EXPERIMENT_DIR / "self_transfer.yaml")
    budget = ["--seeds", "2", "--episodes", "30", "--source-episodes", "30", "--window", "5", "--jobs", "1"]
    original, written = rundir.RunDirectory.write_seed, []

    def interrupt_after_two(self, result):
        if len(written) == 2:
            raise KeyboardInterrupt  # what Ctrl-C raises in the main process
        written.append(result)
        original(self, result)

    monkeypatch.setattr(rundir.RunDirectory, "write_seed", interrupt_after_two)
    out = tmp_path / "run"
    assert main(["run", experiment, *budget, "--out", str(out), "--quiet", "--no-report"]) == 130
    err = capsys.readouterr().err
    assert "interrupted; 2 seed results are kept in" in err and "Traceback" not in err
    assert len(list((out / "seeds").glob("*.npz"))) == 2 and not (out / "metrics.json").exists()
    monkeypatch.setattr(rundir.RunDirectory, "write_seed", original)
    command = shlex.split(err.split("continue with `")[1].split("`")[0])
    assert command[:2] == ["kcf", "run"] and command[-1] == "--resume"
    assert main([*command[1:], "--quiet", "--jobs", "1", "--no-report"]) == 0
    whole = tmp_path / "whole"
    assert main(["run", experiment, *budget, "--out", str(whole), "--quiet", "--no-report"]) == 0
    assert curves(out) == curves(whole)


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


def test_a_bad_count_on_the_command_line_says_what_is_expected(capsys) -> None:
    assert main(["run", "x.yaml", "--seeds", "abc"]) == 2
    err = capsys.readouterr().err
    assert "--seeds: expected a whole number, got 'abc'" in err and "_positive" not in err


def test_sigterm_stops_the_worker_pool_and_keeps_the_written_seeds(tmp_path: Path) -> None:
    import contextlib
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "run"
    budget = ["--seeds", "3", "--episodes", "3000", "--source-episodes", "500", "--jobs", "2", "--quiet"]
    experiment = str(EXPERIMENT_DIR / "different_state_space.yaml")
    command = [sys.executable, "-c", "from kcf.cli import run; run()", "run", experiment, *budget]
    process = subprocess.Popen([*command, "--out", str(out)], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not list((out / "seeds").glob("*.npz")) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    children = Path(f"/proc/{process.pid}/task/{process.pid}/children").read_text().split()
    assert process.poll() is None and children, "the run ended before it could be stopped"
    process.send_signal(signal.SIGTERM)  # what `kill` and batch schedulers send
    try:
        _, err = process.communicate(timeout=30)
        time.sleep(0.5)
        alive = [pid for pid in children if Path(f"/proc/{pid}").exists()]
    finally:  # never leave this test's processes behind, whatever happened
        process.kill()
        for pid in children:
            with contextlib.suppress(ProcessLookupError):
                os.kill(int(pid), signal.SIGKILL)
    assert process.returncode == 130 and "interrupted" in err and "--resume" in err, err
    assert not alive, f"worker processes left running: {alive}"  # Python's default left them hanging
    assert list((out / "seeds").glob("*.npz")) and not list(out.rglob(".*.tmp"))


def test_a_ray_address_without_the_ray_backend_is_refused(capsys) -> None:
    experiment = str(EXPERIMENT_DIR / "self_transfer.yaml")
    assert main(["run", experiment, "--address", "127.0.0.1:6379", "--dry-run"]) == 2
    assert "--backend ray" in capsys.readouterr().err
