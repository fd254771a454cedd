"""Every remaining traceback becomes a one-line error with exit status 2 (issue 13, section 6).

Input that is not UTF-8, nested thousands deep or gives a key twice; a run directory whose files were
edited; a disk that fills while a run finalises; a reader that leaves the pipe early; any OSError a command
meets. Each ends in ``kcf CMD: error: ...`` (one line, and at most a hint), never a traceback, and leaves
nothing corrupt behind. (Non-UTF-8 ``.rq`` files: ``test_query_sandbox.py``; a read-only report folder and
figures written atomically: ``test_report_names.py``; a MemoryError: ``test_memory_budget.py``.)
"""

from __future__ import annotations

import errno
import io
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from kcf.cli import main
from kcf.experiment.rundir import RunDirectory
from kcf.paths import EXPERIMENT_DIR
from tests.hostile.conftest import BUDGET, SELF_TRANSFER, experiment_named, folder_view, run_kcf

#: kcf run loads the shipped ontologies: the session's base stands in (tests/conftest.py, shared_kb_loader).
pytestmark = pytest.mark.usefixtures("shared_kb_loader")

NESTED = "".join(f"{' ' * level}k:\n" for level in range(1, 1000)) + " " * 1000 + "k: 1\n"
"""A mapping nested 1,000 deep: PyYAML's composer recurses once per level (a RecursionError)."""


def one_line_error(capsys: pytest.CaptureFixture[str], command: str) -> str:
    """The error kcf printed: one line starting ``kcf COMMAND: error:`` (and at most a hint line)."""
    err = capsys.readouterr().err
    lines = err.splitlines()
    assert "Traceback" not in err and 1 <= len(lines) <= 2, err
    assert lines[0].startswith(f"kcf {command}: error: "), err
    assert len(lines) == 1 or lines[1].startswith("  hint: ")
    return lines[0]


# --- input that is not UTF-8, nested too deeply, or gives a key twice ---------------------------------------


@pytest.mark.parametrize("where", ["experiment", "source"])
def test_an_experiment_or_source_that_is_not_utf8_is_one_line(tmp_path: Path, capsys, where: str) -> None:
    path = experiment_named(tmp_path, "latin")
    if where == "source":
        source = tmp_path / "source.yaml"
        source.write_bytes((EXPERIMENT_DIR / "source_2v1.yaml").read_bytes() + b"# caf\xe9\n")
        text = path.read_text().replace(str(EXPERIMENT_DIR / "source_2v1.yaml"), str(source))
        path.write_text(text)
    else:
        path.write_bytes(path.read_bytes() + b"description: caf\xe9\n")
    assert run_kcf("run", "--dry-run", path) == 2
    assert "not a UTF-8 text file" in one_line_error(capsys, "run")


@pytest.mark.parametrize("where", ["experiment", "source"])
def test_deep_nesting_in_kcf_run_is_one_line(tmp_path: Path, capsys, where: str) -> None:
    path = experiment_named(tmp_path, "deep")
    if where == "source":
        source = tmp_path / "source.yaml"
        source.write_text((EXPERIMENT_DIR / "source_2v1.yaml").read_text() + "description:\n" + NESTED)
        path.write_text(path.read_text().replace(str(EXPERIMENT_DIR / "source_2v1.yaml"), str(source)))
    else:
        path.write_text(path.read_text() + "description:\n" + NESTED)
    assert run_kcf("run", "--dry-run", path) == 2
    assert "nested too deeply" in one_line_error(capsys, "run")


def test_a_key_given_twice_is_an_error_naming_both_lines(tmp_path: Path, capsys) -> None:
    # the later value won silently: `episodes` twice ran 7 episodes, or failed on the window, far away
    path = experiment_named(tmp_path, "twice")
    path.write_text(path.read_text() + "episodes: 7\n")
    assert run_kcf("run", "--dry-run", path) == 2
    line = one_line_error(capsys, "run")
    assert f"{path}:23: episodes: invalid YAML: key 'episodes' is given twice, at lines 15 and 23" in line


@pytest.mark.parametrize(
    "text",
    ["learning:\n  alpha: 0.1\n  alpha: 0.2\n", "seeds: 2\nseeds: 3\n", "1: a\n0x1: b\n"],
    ids=["nested", "top", "same-int"],
)
def test_every_duplicate_key_is_refused_by_the_one_loader(text: str) -> None:
    from kcf.config.yamlfile import DuplicateKeyError, load_bounded

    with pytest.raises(DuplicateKeyError, match="is given twice"):
        load_bounded(text)


def test_a_merge_key_may_be_overridden() -> None:
    from kcf.config.yamlfile import load_bounded

    text = "base: &b {alpha: 0.1, gamma: 0.9}\nlearning:\n  <<: *b\n  alpha: 0.2\n"
    assert load_bounded(text)["learning"] == {"alpha": 0.2, "gamma": 0.9}


def test_a_document_libyaml_refuses_gets_pyyamls_own_message(capsys) -> None:
    """libyaml reads the files; what it refuses is read again by PyYAML's reader, whose messages name the
    character at fault, and text it cannot encode (a lone surrogate from a command line) is one line."""
    from kcf.config.yamlfile import load_bounded

    with pytest.raises(yaml.YAMLError, match=r"found character '\\t' that cannot start any token"):
        load_bounded("a:\n\tb: 1\n")
    argv = ["sweep", "experiments/heterogeneous.yaml", "--dry-run", "learning.alpha=\udcff"]
    assert main(argv) == 2
    assert one_line_error(capsys, "sweep").endswith("special characters are not allowed")


def test_no_yaml_is_read_outside_the_one_loader() -> None:
    """Every YAML read goes through kcf.config.yamlfile (its bounds, its duplicate-key check)."""
    offenders = [
        f"{path}: {word}"
        for path in sorted(Path("kcf").rglob("*.py"))
        if path.name != "yamlfile.py"
        for word in ("yaml.safe_load", "yaml.load(", "yaml.compose", "yaml.full_load", "SafeLoader")
        if word in path.read_text(encoding="utf-8")
    ]
    assert offenders == []


# --- a run directory whose files were edited ----------------------------------------------------------------


@pytest.mark.slow  # a finished run (a learning run)
@pytest.mark.parametrize(
    ("file", "content"),
    [("config.yaml", "name: x\ndescription:\n" + NESTED), ("metrics.json", "[" * 100_000 + "]" * 100_000)],
    ids=["config.yaml", "metrics.json"],
)
def test_a_run_file_nested_too_deeply_is_one_line_in_kcf_report(
    run_copy: Path, capsys, file, content
) -> None:
    (run_copy / file).write_text(content)
    assert run_kcf("report", run_copy) == 2
    assert "cannot read the run's results" in one_line_error(capsys, "report")


@pytest.mark.slow  # a finished run (a learning run)
def test_a_seed_curve_of_another_length_is_refused_from_its_header(run_copy: Path, capsys) -> None:
    """The curve is bounded by the run's episodes, not by the file's size: a seed file of another run (or
    edited) was stacked with the others and failed in numpy."""
    path = run_copy / "seeds" / "with_transfer-0.npz"
    with np.load(path) as data:
        members = {name: data[name] for name in data.files}
    members["steps"] = np.concatenate([members["steps"], members["steps"]])
    np.savez(path, **members)
    assert run_kcf("report", run_copy) == 2
    line = one_line_error(capsys, "report")
    assert (
        f"{path}: steps: cannot read a seed result: stored array is int64(40,), expected int64(20,)" in line
    )


@pytest.mark.slow  # a finished run (a learning run)
def test_read_seed_checks_the_episodes_it_is_given(run_copy: Path) -> None:
    from kcf.errors import ConfigError

    run = RunDirectory(run_copy)
    assert len(run.read_seed("with_transfer", 0, episodes=20).steps) == 20
    with pytest.raises(ConfigError, match=r"expected int64\(10,\)"):
        run.read_seed("with_transfer", 0, episodes=10)


# --- a disk that fills while the run finalises -----------------------------------------------------------


@pytest.mark.slow  # over 2 s: a run, a subprocess or a server
def test_a_full_disk_at_finalise_is_one_line_and_resume_finishes_the_run(
    finished_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    """ENOSPC while curves.csv and metrics.json are written: one line, exit 2; every seed result kept, no
    file half written, no temporary file left; a later --resume finishes the run, bit for bit."""
    finalize = RunDirectory.finalize

    def on_a_full_disk(self: RunDirectory, plan: object) -> object:
        def no_space(descriptor: int) -> None:
            raise OSError(errno.ENOSPC, "No space left on device")

        with monkeypatch.context() as disk:
            disk.setattr(os, "fsync", no_space)  # every atomic write flushes to disk before its rename
            return finalize(self, plan)

    monkeypatch.setattr(RunDirectory, "finalize", on_a_full_disk)
    out = tmp_path / "run"
    assert run_kcf("run", SELF_TRANSFER, "--out", out) == 2
    line = one_line_error(capsys, "run")
    assert f"{out}: cannot finish the run: " in line and "No space left on device" in line
    assert not (out / "metrics.json").exists() and not list(out.rglob("*.tmp"))
    assert sorted(p.name for p in (out / "seeds").iterdir()) == sorted(
        p.name for p in (finished_run / "seeds").iterdir()
    )
    manifest = json.loads((out / "manifest.json").read_text())  # whole
    assert "seeds/with_transfer-0.npz" in manifest["files"]
    assert run_kcf("report", out) == 2  # unfinished, said so
    capsys.readouterr()

    monkeypatch.setattr(RunDirectory, "finalize", finalize)  # space is free again
    assert run_kcf("run", SELF_TRANSFER, "--out", out, "--resume", "--no-report") == 0  # (figures: ~1 s)
    assert (out / "curves.csv").read_bytes() == (finished_run / "curves.csv").read_bytes()
    metrics = json.loads((out / "metrics.json").read_text())["self_transfer"]
    expected = json.loads((finished_run / "metrics.json").read_text())["self_transfer"]
    assert metrics["JS"] == expected["JS"] and metrics["RDCS"] == expected["RDCS"]


def test_an_os_error_no_check_foresaw_is_one_line(monkeypatch: pytest.MonkeyPatch, capsys) -> None:
    def full_disk(*args: object) -> int:
        raise OSError(errno.ENOSPC, "No space left on device", "runs/x/report.md")

    monkeypatch.setattr("kcf.commands.experiment._write_report", full_disk)
    assert main(["report", "runs/x"]) == 2
    assert one_line_error(capsys, "report") == "kcf report: error: No space left on device: runs/x/report.md"


# --- a reader that leaves early (`kcf run ... | head -1`) ---------------------------------------------------


class ClosedPipe(io.StringIO):
    """A stdout whose reader has gone: every write raises BrokenPipeError, as a pipe to `head` does."""

    def write(self, text: str) -> int:
        raise BrokenPipeError(errno.EPIPE, "Broken pipe")


@pytest.mark.slow  # over 2 s: a run, a subprocess or a server
def test_kcf_run_into_a_closed_pipe_finishes_and_exits_0(
    finished_run: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    monkeypatch.setattr(sys, "stdout", ClosedPipe())
    out = tmp_path / "run"
    assert run_kcf("run", SELF_TRANSFER, "--out", out) == 0
    assert (out / "curves.csv").read_bytes() == (finished_run / "curves.csv").read_bytes()
    assert (out / "report.md").is_file()
    assert capsys.readouterr().err == ""


@pytest.mark.slow  # over 2 s: a run, a subprocess or a server
@pytest.mark.parametrize(
    "argv", [["--version"], ["agents", "--json"], ["run", "--dry-run", str(SELF_TRANSFER)]]
)
def test_any_command_into_a_closed_pipe_keeps_its_exit_status(argv, monkeypatch, capsys) -> None:
    monkeypatch.setattr(sys, "stdout", ClosedPipe())
    assert main(argv) == 0
    assert capsys.readouterr().err == ""


@pytest.mark.slow  # a subprocess: the real pipe, the interpreter's last flush
def test_kcf_run_piped_to_a_reader_that_left_exits_0_quietly(tmp_path: Path) -> None:
    """`kcf run ... | head -1` where head has gone before the run prints: no BrokenPipeError traceback, no
    "Exception ignored" from the interpreter's last flush; the run is complete and the status is 0."""
    out = tmp_path / "run"
    command = [sys.executable, "-m", "kcf", "run", str(SELF_TRANSFER), "--out", str(out), *BUDGET, "--quiet"]
    environment = {**os.environ, "PYTHONPATH": str(Path.cwd())}
    with subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=environment
    ) as process:
        assert process.stdout is not None and process.stderr is not None
        process.stdout.close()  # the reader leaves before the first line
        err = process.stderr.read().decode()
        status = process.wait(timeout=300)
    assert (status, err) == (0, "")
    assert (out / "metrics.json").is_file() and (out / "report.md").is_file()


@pytest.mark.slow  # a learning run and its report
def test_a_finished_run_is_not_touched_by_a_second_look(finished_run: Path, tmp_path: Path) -> None:
    """Sanity: the session's finished run the tests above compare with is a complete run."""
    copy = tmp_path / "copy"
    shutil.copytree(finished_run, copy)
    assert run_kcf("report", copy) == 0
    assert set(folder_view(copy)) >= {"metrics.json", "curves.csv", "report.md", "manifest.json"}
