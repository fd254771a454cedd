"""``kcf run``, ``kcf report`` and ``kcf reproduce``, in-process through kcf.cli.main: the dry run's tables,
refusals and usage errors, Ctrl-C, and the report of finished runs."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from kcf.cli import main
from kcf.paths import EXPERIMENT_DIR, ONTOLOGY_DIR
from tests.commands.conftest import MISNAMED_NOTE
from tests.experiment.runs import curves


def test_dry_run_prints_the_mapping_tables(capsys) -> None:
    assert main(["run", "--dry-run", str(EXPERIMENT_DIR / "different_action_space.yaml")]) == 0
    text = capsys.readouterr().out
    # The brief's table for hunter2 <- hunter1 (source hunter1, target hunter2)
    assert "hunter2_upper_right <- hunter1_front, hunter1_right" in text
    assert "hunter2_stop        <- hunter1_stop" in text
    # hunter3 <- hunter2: long_front -> {upper_right, upper_left}
    assert "hunter3_long_front  <- hunter2_upper_right, hunter2_upper_left" in text


@pytest.mark.slow  # three runs, one with its report and figures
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


@pytest.mark.slow  # three runs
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


def test_a_bad_count_on_the_command_line_says_what_is_expected(capsys) -> None:
    assert main(["run", "x.yaml", "--seeds", "abc"]) == 2
    err = capsys.readouterr().err
    assert "--seeds: expected a whole number, got 'abc'" in err and "_positive" not in err


def test_a_ray_address_without_the_ray_backend_is_refused(capsys) -> None:
    experiment = str(EXPERIMENT_DIR / "self_transfer.yaml")
    assert main(["run", experiment, "--address", "127.0.0.1:6379", "--dry-run"]) == 2
    assert "--backend ray" in capsys.readouterr().err


@pytest.mark.slow  # the report's figures
def test_cli_report_defaults_to_the_common_parent(finished_runs: Path, tmp_path: Path, capsys) -> None:
    runs = Path(shutil.copytree(finished_runs, tmp_path / "runs"))  # the report is written beside them
    assert main(["report", str(runs / "self_transfer"), str(runs / "different_state_space")]) == 0
    assert (runs / "report.md").is_file() and "wrote" in capsys.readouterr().out


@pytest.mark.slow  # four conditions and their figures
def test_reproduce_runs_the_four_conditions_with_the_preset_and_writes_the_comparison(
    tmp_path: Path, monkeypatch
) -> None:
    from kcf.results import plots

    drawn, save_figure = [], plots.save_figure
    monkeypatch.setattr(
        plots, "save_figure", lambda path, figure: drawn.append(path) or save_figure(path, figure)
    )
    budget = ["--seeds", "1", "--episodes", "12", "--source-episodes", "12", "--window", "4", "--jobs", "1"]
    assert main(["reproduce", "--preset", "text", "--out", str(tmp_path), *budget, "--quiet"]) == 0
    text = (tmp_path / "report.md").read_text()
    for title in ("Self-transfer", "Different action space", "Different state space", "Heterogeneous"):
        assert f"| {title} |" in text
    for name in ("self_transfer", "different_action_space", "different_state_space", "heterogeneous"):
        import yaml

        config = yaml.safe_load((tmp_path / name / "config.yaml").read_text())
        assert config["game"]["preset"] == "text" and config["game"]["prey_policy"] == "flee"
        assert config["source"]["game"]["preset"] == "text"
    # one source learning per seed, shared by the four conditions
    assert len(list((tmp_path / "knowledge").glob("*/*/meta.json"))) == 1
    assert (tmp_path / "figures" / "overview.png").is_file()
    # each condition's figure is drawn once, for its own report, and copied into its overview and the
    # comparison; only the comparison's overview of the four is drawn besides
    names = ("self_transfer", "different_action_space", "different_state_space", "heterogeneous")
    figures = [tmp_path / name / "figures" / f"{name}.png" for name in names]
    assert sorted(drawn) == sorted([*figures, tmp_path / "figures" / "overview.png"])
    for name, figure in zip(names, figures, strict=True):
        assert (tmp_path / "figures" / f"{name}.png").read_bytes() == figure.read_bytes()
        assert (figure.parent / "overview.png").read_bytes() == figure.read_bytes()


@pytest.fixture
def misnamed_experiment(misnamed_folder: Path, tmp_path: Path) -> Path:
    """self_transfer.yaml on the ontologies of ``misnamed_folder`` (agents.ttl holds RDF/XML)."""
    text = (EXPERIMENT_DIR / "self_transfer.yaml").read_text()
    text = text.replace("source: source_2v1.yaml", f"source: {EXPERIMENT_DIR / 'source_2v1.yaml'}")
    experiment = tmp_path / "misnamed.yaml"
    experiment.write_text(text.replace("ontology: ../ontologies", f"ontology: {misnamed_folder}"))
    return experiment


@pytest.mark.slow  # two loads of the edited copy (reasoned afresh) and a tiny run
def test_kcf_run_and_its_dry_run_print_the_loaders_format_note(
    misnamed_experiment: Path, tmp_path: Path, capsys
) -> None:
    note = f"note: {MISNAMED_NOTE}"
    assert main(["run", "--dry-run", str(misnamed_experiment)]) == 0
    captured = capsys.readouterr()
    assert "hunter1_stop" in captured.out and captured.err.count(note) == 1
    budget = ["--seeds", "1", "--episodes", "12", "--source-episodes", "12", "--window", "4", "--jobs", "1"]
    run = ["run", str(misnamed_experiment), *budget, "--out", str(tmp_path / "run"), "--quiet", "--no-report"]
    assert main(run) == 0
    assert capsys.readouterr().err.count(note) == 1


TINY_SOURCE = """\
name: tiny_repo
source: {task: 2v1, hunters: [hunter1, hunter2], episodes: 20}
target: {task: 2v1, hunters: [hunter2, hunter3]}
transfer: [{target: 0, source: 0}, {target: 1, source: 1}]
episodes: 20
seeds: 1
window: 10
game: {preset: closest-levels, grid_size: 3, step_cap: 200}
"""


@pytest.mark.slow  # two tiny runs and their pushes
def test_kcf_run_repo_publishes_and_a_second_run_reuses_the_stored_source(tmp_path, kb, monkeypatch) -> None:
    from kcf.experiment import runner
    from kcf.knowledge import Repository

    path = tmp_path / "tiny_repo.yaml"
    path.write_text(TINY_SOURCE, encoding="utf-8")
    executed: list[str] = []
    real = runner.execute
    monkeypatch.setattr(runner, "execute", lambda job: executed.append(type(job).__name__) or real(job))
    command = ["run", str(path), "--repo", str(tmp_path / "repo"), "--jobs", "1", "--lanes", "1", "--quiet"]
    assert main([*command, "--no-report", "--out", str(tmp_path / "first")]) == 0
    assert sorted(executed) == ["SourceJob", "TargetJob", "TargetJob"]
    with Repository(tmp_path / "repo", kb=kb) as repo:
        first = {item.id: item for item in repo.list()}
    sources = sorted((i for i in first.values() if i.label.startswith("source")), key=lambda i: i.position)
    assert [(i.agent, i.task, i.episodes) for i in sources] == [
        ("hunter1", "2v1", 20),
        ("hunter2", "2v1", 20),
    ]
    reused = sorted((i for i in first.values() if "with_transfer" in i.label), key=lambda i: i.position)
    expected = [("hunter2", (sources[0].id,)), ("hunter3", (sources[1].id,))]
    assert [(i.agent, i.derived_from) for i in reused] == expected
    assert len(first) == 6  # 2 source tables, 2 target hunters x 2 arms

    executed.clear()
    assert main([*command, "--no-report", "--out", str(tmp_path / "second")]) == 0
    assert executed == ["TargetJob", "TargetJob"]  # the source is pulled from the repository, not relearned
    with Repository(tmp_path / "repo", kb=kb) as repo:
        assert {item.id for item in repo.list()} == set(first)  # the same seeds learn the same tables
    assert curves(tmp_path / "first") == curves(tmp_path / "second")
