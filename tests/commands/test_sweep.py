"""``kcf sweep`` in-process: a 2×2 sweep on a tiny budget, its table and figures, a point equal to the
single ``kcf run`` bit for bit, resume, and the refusals."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest

from kcf.cli import main
from kcf.paths import EXPERIMENT_DIR

SELF = str(EXPERIMENT_DIR / "self_transfer.yaml")
BUDGET = ["--seeds", "2", "--episodes", "20", "--source-episodes", "20", "--window", "10", "--jobs", "1"]
AXES = ["-m", "learning.tau=0.5,0.2", "-m", "game.preset=closest-levels,calibrated"]


def test_unknown_key_is_a_usage_error_naming_the_near_match(tmp_path: Path, capsys) -> None:
    assert main(["sweep", SELF, "-m", "learning.tua=0.1,0.5", "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err
    assert "self_transfer.yaml: learning.tua (override learning.tua=0.1): unknown key; did you mean" in err
    assert "Traceback" not in err and not (tmp_path / "s").exists()
    assert main(["sweep", SELF, "--bogus", "-m", "learning.tau=0.1"]) == 2


def test_dry_run_lists_the_points_and_runs_nothing(tmp_path: Path, capsys) -> None:
    out = tmp_path / "s"
    assert main(["sweep", SELF, *AXES, "episodes=300", "--out", str(out), "--dry-run"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"sweep of self_transfer: 4 points into {out}"
    assert lines[1:] == [
        "  00-tau=0.5_preset=closest-levels", "  01-tau=0.5_preset=calibrated",
        "  02-tau=0.2_preset=closest-levels", "  03-tau=0.2_preset=calibrated",
    ]  # fmt: skip
    assert not out.exists()


@pytest.mark.slow  # five tiny experiments (four points and the single run)
def test_two_by_two_sweep_table_figures_single_run_and_resume(tmp_path: Path, capsys) -> None:
    out = tmp_path / "sweep"
    assert main(["sweep", SELF, *AXES, "--out", str(out), *BUDGET, "--quiet"]) == 0
    with (out / "points.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert [(row["learning.tau"], row["game.preset"]) for row in rows] == [
        ("0.5", "closest-levels"), ("0.5", "calibrated"), ("0.2", "closest-levels"), ("0.2", "calibrated")
    ]  # fmt: skip
    for row in rows:
        for metric in ("JS", "RJS", "DCS", "RDCS"):
            assert float(row[f"{metric}_low"]) <= float(row[metric]) <= float(row[f"{metric}_high"])
    assert {p.name for p in out.glob("sensitivity-*.png")} == {
        "sensitivity-learning.tau.png", "sensitivity-game.preset.png"
    }  # fmt: skip
    text = (out / "sweep.md").read_text()
    assert "| learning.tau | game.preset | JS | RJS | DCS | RDCS |" in text
    assert "(sensitivity-game.preset.png)" in text
    # the point at the file's own values is `kcf run` of the file, bit for bit
    single = tmp_path / "single"
    assert main(["run", SELF, "--out", str(single / "run"), *BUDGET, "--quiet", "--no-report"]) == 0
    first = out / rows[0]["point"] / "curves.csv"
    assert first.read_bytes() == (single / "run" / "curves.csv").read_bytes()
    other = out / rows[2]["point"] / "curves.csv"  # τ = 0.2: another curve
    assert other.read_bytes() != first.read_bytes()
    # a second sweep into the same folder is refused; with --resume the finished points are reused
    capsys.readouterr()
    assert main(["sweep", SELF, *AXES, "--out", str(out), *BUDGET, "--quiet"]) == 2
    assert "already holds a run" in capsys.readouterr().err
    kept = {path: path.stat().st_mtime_ns for path in out.glob("0[0-2]-*/seeds/*.npz")}
    shutil.rmtree(out / rows[3]["point"])  # as if interrupted before the last point
    assert main(["sweep", SELF, *AXES, "--out", str(out), *BUDGET, "--quiet", "--resume"]) == 0
    assert kept and {path: path.stat().st_mtime_ns for path in kept} == kept
    assert (out / rows[3]["point"] / "metrics.json").is_file()
    with (out / "points.csv").open() as stream:
        assert list(csv.DictReader(stream)) == rows


@pytest.mark.slow  # two tiny points, interrupted, then continued
def test_ctrl_c_in_a_sweep_prints_the_command_that_continues(tmp_path: Path, capsys, monkeypatch) -> None:
    import shlex

    from kcf.experiment import rundir

    original, written = rundir.RunDirectory.write_seed, []

    def interrupt_in_the_second_point(self, result):
        if len(written) == 5:  # point 0 holds 2 arms x 2 seeds
            raise KeyboardInterrupt
        written.append(result)
        original(self, result)

    monkeypatch.setattr(rundir.RunDirectory, "write_seed", interrupt_in_the_second_point)
    out = tmp_path / "sweep"
    args = ["sweep", SELF, "-m", "learning.tau=0.5,0.2", "--out", str(out), *BUDGET, "--quiet"]
    assert main(args) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "Traceback" not in err and not (out / "points.csv").exists()
    monkeypatch.setattr(rundir.RunDirectory, "write_seed", original)
    command = shlex.split(err.split("continue with `")[1].split("`")[0])
    assert command[:2] == ["kcf", "sweep"] and command[-1] == "--resume" and str(out) in command
    assert "learning.tau=0.5,0.2" in command
    assert main([*command[1:], "--quiet", "--jobs", "1"]) == 0
    with (out / "points.csv").open() as stream:
        assert [row["learning.tau"] for row in csv.DictReader(stream)] == ["0.5", "0.2"]


@pytest.mark.slow  # two tiny experiments
def test_evaluate_two_ontology_folders(tmp_path: Path, capsys) -> None:
    from kcf.paths import ONTOLOGY_DIR

    copy = Path(shutil.copytree(ONTOLOGY_DIR, tmp_path / "copy"))
    out = tmp_path / "evaluate"
    args = ["evaluate", SELF, "--ontology", str(ONTOLOGY_DIR), "--ontology", str(copy), "--out", str(out)]
    assert main([*args, *BUDGET, "--quiet"]) == 0
    text = (out / "evaluate.md").read_text()
    assert "| rank | ontology | JS | total_steps_ratio |" in text
    assert "No mapping entry differs between the variants." in text  # the same ontologies, copied
    # only the folder changes between the variants: the same seeds give the same curves
    shipped, copied = sorted(path for path in out.iterdir() if path.name[:2] in {"00", "01"})
    assert (shipped / "curves.csv").read_bytes() == (copied / "curves.csv").read_bytes()
    assert main(["evaluate", SELF, "--ontology", str(copy)]) == 2
    assert "two or more ontology folders" in capsys.readouterr().err


@pytest.mark.slow  # on Ray: the session's local instance (tests/conftest.py, ray_instance)
def test_a_sweep_on_ray_gives_the_points_of_a_local_sweep(tmp_path: Path, ray_instance) -> None:
    axis = ["-m", "learning.tau=0.5,0.2"]
    on_ray = [*BUDGET[:-1], "2", "--backend", "ray"]  # --jobs 2: the two points spread over two workers
    assert main(["sweep", SELF, *axis, "--out", str(tmp_path / "local"), *BUDGET, "--quiet"]) == 0
    ray_out = tmp_path / "ray"
    assert main(["sweep", SELF, *axis, "--out", str(ray_out), *on_ray, "--quiet"]) == 0
    points = sorted(path.name for path in ray_out.glob("0*-tau=*"))
    assert points == ["00-tau=0.5", "01-tau=0.2"]
    for point in points:
        local = (tmp_path / "local" / point / "curves.csv").read_bytes()
        assert (ray_out / point / "curves.csv").read_bytes() == local
    assert (ray_out / "points.csv").read_text() == (tmp_path / "local" / "points.csv").read_text().replace(
        str(tmp_path / "local"), str(ray_out)
    )


@pytest.mark.slow  # three tiny experiments and the short run of the data mapping
def test_evaluate_with_a_variant_and_the_data_mapping(tmp_path: Path) -> None:
    from kcf.paths import EXPERIMENT_DIR, ONTOLOGY_DIR

    out = tmp_path / "evaluate"
    experiment = str(EXPERIMENT_DIR / "different_action_space.yaml")
    variant = EXPERIMENT_DIR / "ontology_variants" / "extra_level"
    folders = ["--ontology", str(ONTOLOGY_DIR), "--ontology", str(variant)]
    args = ["evaluate", experiment, *folders, "--out", str(out)]
    budget = ["--seeds", "2", "--episodes", "30", "--source-episodes", "300", "--jobs", "1", "--window", "10"]
    assert main([*args, *budget, "--data-mapping", "--data-episodes", "150", "--quiet"]) == 0
    with (out / "points.csv").open() as stream:
        variants = {row["variant"] for row in csv.DictReader(stream)}
    assert variants == {"ontologies", "extra_level", "data-mapping"}
    text = (out / "evaluate.md").read_text()
    # the variant's changed entry beside the shipped one; the data mapping has one source per action
    assert "extra\\_level maps it to {hunter1\\_front}; data-mapping maps it to {hunter1\\_" in text
    page = (out / "evaluate.html").read_text()
    assert page.count("<tr>") == 1 + 3  # the header and the three variants
    assert "hunter2 &lt;- hunter1, hunter2_upper_right: ontologies maps" in page
    plan = json.loads((out / "02-data-mapping" / "plan.json").read_text())
    rows = plan["directions"][0]["mapping"]["actions"]
    assert [len(row["sources"]) for row in rows] == [1] * 5
    assert main([*args, "--data-mapping", "--data-episodes", "0"]) == 2


def test_evaluate_dry_run_lists_the_variants_and_runs_nothing(tmp_path: Path, capsys) -> None:
    from kcf.paths import EXPERIMENT_DIR, ONTOLOGY_DIR

    out, flat = tmp_path / "e", EXPERIMENT_DIR / "ontology_variants" / "flat"
    folders = ["--ontology", str(ONTOLOGY_DIR), "--ontology", str(flat)]
    assert main(["evaluate", SELF, *folders, "--data-mapping", "--out", str(out), "--dry-run"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"evaluation of self_transfer: 3 variants into {out}"
    assert lines[1:] == ["  00-ontologies", "  01-flat", "  02-data-mapping"]
    assert not out.exists()


@pytest.mark.slow  # a git repository of two commits and two tiny experiments
def test_evaluate_two_git_revisions_of_the_ontology_folder(tmp_path: Path, capsys, monkeypatch) -> None:
    import subprocess

    from kcf.paths import EXPERIMENT_DIR, ONTOLOGY_DIR

    repository = tmp_path / "repo"
    shutil.copytree(ONTOLOGY_DIR, repository / "ontologies")
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@127.0.0.1", "-c", "commit.gpgsign=false"]

    def commit(message: str) -> None:
        subprocess.run([*git, "add", "-A"], cwd=repository, check=True)
        subprocess.run([*git, "commit", "-qm", message], cwd=repository, check=True)

    subprocess.run(["git", "init", "-q"], cwd=repository, check=True)
    commit("shipped")
    flat = EXPERIMENT_DIR / "ontology_variants" / "flat" / "actions.ttl"
    shutil.copyfile(flat, repository / "ontologies" / "actions.ttl")  # the flat design: no diagonal classes
    commit("flat")
    monkeypatch.chdir(repository)
    experiment, out = str(EXPERIMENT_DIR / "different_action_space.yaml"), tmp_path / "evaluate"
    revisions = ["--git", "HEAD~1", "--git", "HEAD", "--out", str(out)]
    assert main(["evaluate", experiment, *revisions, "--dry-run"]) == 0
    assert capsys.readouterr().out.splitlines()[1:] == ["  00-git-HEAD_1", "  01-git-HEAD"]
    assert not out.exists()
    assert main(["evaluate", experiment, *revisions, *BUDGET, "--quiet"]) == 0
    page = (out / "evaluate.html").read_text()
    # the flat design's entry (experiments/ontology_variants/flat/README.md): three source moves, not one
    entry = "hunter3 &lt;- hunter2, hunter3_lower_right: git-HEAD_1 maps it to {hunter2_lower_right}; "
    assert entry + "git-HEAD maps it to {hunter2_" in page
    assert sorted(p.name for p in (out / "revisions").iterdir()) == ["git-HEAD", "git-HEAD_1"]
    capsys.readouterr()
    assert main(["evaluate", experiment, "--git", "HEAD", "--git", "no-such-rev", "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert "no-such-rev" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert main(["evaluate", experiment, "--git", "HEAD", "--git=--output=x", "--dry-run"]) == 2
    assert "not a git revision: '--output=x'" in capsys.readouterr().err and not Path("x").exists()
