"""A run directory under attack: names that leave ``runs/``, ``--force`` beside users' files, two writers.

Issue 13, section 1. Every case is what a user could do by mistake; the expectation is that kcf touches
nothing it did not write, and says so in one line with exit status 2.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from kcf.config.schema import load_experiment
from kcf.errors import ConfigError
from tests.hostile.conftest import SELF_TRANSFER, experiment_named, folder_view, run_kcf

#: kcf run loads the shipped ontologies: the session's base stands in (tests/conftest.py, shared_kb_loader).
pytestmark = pytest.mark.usefixtures("shared_kb_loader")


@pytest.mark.parametrize("name", [".", "..", "a/b", "../x", "a\\b", ""])
def test_a_name_is_one_path_component_and_not_dot_or_dot_dot(tmp_path: Path, name: str) -> None:
    with pytest.raises(ConfigError) as caught:
        load_experiment(experiment_named(tmp_path, name))
    assert caught.value.element == "name"


@pytest.mark.parametrize("name", ["self_transfer", "v1.2", "a-b", "..x"])
def test_ordinary_names_stay_valid(tmp_path: Path, name: str) -> None:
    assert load_experiment(experiment_named(tmp_path, name)).config.name == name


@pytest.mark.parametrize("force", [[], ["--force"]], ids=["plain", "force"])
def test_an_experiment_named_dot_dot_touches_nothing(tmp_path: Path, monkeypatch, capsys, force) -> None:
    # runs/.. is the current directory: today kcf writes report.md here, --force empties figures/ and the
    # knowledge store appears in the parent folder.
    work = tmp_path / "work"
    (work / "figures").mkdir(parents=True)
    (work / "report.md").write_text("my notes\n")
    (work / "figures" / "holiday.png").write_bytes(b"mine")
    experiment = experiment_named(tmp_path, "..")
    monkeypatch.chdir(work)
    before = folder_view(tmp_path)
    assert run_kcf("run", experiment, *force) == 2
    assert folder_view(tmp_path) == before
    assert "name" in capsys.readouterr().err


@pytest.mark.slow  # over 2 s: a run, a subprocess or a server
def test_force_deletes_only_the_files_kcf_wrote(run_copy: Path) -> None:
    out = run_copy  # a finished run with its report: kcf wrote every file in it
    assert (out / "figures" / "self_transfer.png").is_file() and (out / "report.md").is_file()
    mine = {"notes.txt": b"notes", "figures/holiday.png": b"photo", "seeds/README": b"readme"}
    for name, data in mine.items():
        (out / name).write_bytes(data)
    assert run_kcf("run", SELF_TRANSFER, "--out", out, "--force", "--no-report") == 0
    assert {name: (out / name).read_bytes() for name in mine} == mine
    assert not (out / "report.md").exists() and not (out / "figures" / "self_transfer.png").exists()
    assert (out / "metrics.json").is_file() and (out / "seeds" / "with_transfer-0.npz").is_file()


@pytest.mark.slow  # over 2 s: a run, a subprocess or a server
@pytest.mark.parametrize("entry", ["../precious.txt", "{outside}/precious.txt"], ids=["dot-dot", "absolute"])
def test_a_manifest_naming_a_file_outside_the_run_is_refused(run_copy: Path, capsys, entry: str) -> None:
    precious = run_copy.parent / "precious.txt"
    precious.write_text("keep me")
    manifest = json.loads((run_copy / "manifest.json").read_text())
    manifest["files"].append(entry.format(outside=run_copy.parent))
    (run_copy / "manifest.json").write_text(json.dumps(manifest))
    before = folder_view(run_copy.parent)
    assert run_kcf("run", SELF_TRANSFER, "--out", run_copy, "--force") == 2
    assert folder_view(run_copy.parent) == before
    assert "manifest.json" in capsys.readouterr().err


@pytest.mark.slow  # over 2 s: a run, a subprocess or a server
def test_force_does_not_follow_a_folder_replaced_by_a_link(run_copy: Path, tmp_path: Path) -> None:
    elsewhere = tmp_path / "photos"
    elsewhere.mkdir()
    (elsewhere / "self_transfer.png").write_bytes(b"a photo with the same name")
    for figure in (run_copy / "figures").iterdir():
        figure.unlink()
    (run_copy / "figures").rmdir()
    (run_copy / "figures").symlink_to(elsewhere)
    assert run_kcf("run", SELF_TRANSFER, "--out", run_copy, "--force") == 2
    assert (elsewhere / "self_transfer.png").read_bytes() == b"a photo with the same name"


@pytest.mark.slow  # a finished run (a learning run)
@pytest.mark.parametrize("option", ["--force", "--resume"])
def test_a_run_without_a_manifest_is_not_a_kcf_run_directory(run_copy: Path, capsys, option: str) -> None:
    (run_copy / "manifest.json").unlink()  # as an older kcf left it, or someone's own folder with a run.json
    before = folder_view(run_copy)
    assert run_kcf("run", SELF_TRANSFER, "--out", run_copy, option) == 2
    assert folder_view(run_copy) == before
    assert "not a kcf run directory" in capsys.readouterr().err


@pytest.mark.slow  # over 2 s: a run, a subprocess or a server
@pytest.mark.parametrize("option", ["--force", "--resume"])
def test_a_second_writer_is_refused_and_told_which_process_holds_the_run(run_copy: Path, capsys, option):
    with open(run_copy / "run.lock", "a+", encoding="utf-8") as held:  # another kcf run, mid-way
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        held.truncate(0)
        held.write("4242\n")
        held.flush()
        before = folder_view(run_copy)
        assert run_kcf("run", SELF_TRANSFER, "--out", run_copy, option) == 2
        assert folder_view(run_copy) == before
        assert run_kcf("report", run_copy) == 2  # the report goes into the run directory: refused too
    error = capsys.readouterr().err
    assert "process 4242" in error and "hint:" in error
    released = run_kcf("run", SELF_TRANSFER, "--out", run_copy, option, "--no-report")  # (no figures: ~1 s)
    assert released == 0  # released: the run proceeds


HOLDER = """
import os, sys, time
from concurrent.futures import ProcessPoolExecutor
from kcf.experiment.rundir import RunDirectory
with RunDirectory(sys.argv[1]).lock():
    pool = ProcessPoolExecutor(1)  # forked workers, as the local backend's
    print(pool.submit(os.getpid).result(), flush=True)
    time.sleep(120)
"""


def test_a_killed_run_releases_its_lock_though_its_workers_live_on(tmp_path: Path) -> None:
    # SIGKILL leaves the pool's forked workers orphaned; they must not keep the run locked (--resume works).
    out = tmp_path / "run"
    environment = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(out)], stdout=subprocess.PIPE, text=True, env=environment
    )
    worker = int(holder.stdout.readline())
    try:
        holder.send_signal(signal.SIGKILL)
        holder.wait(timeout=30)
        with open(out / "run.lock", "a+", encoding="utf-8") as lock:
            deadline = time.monotonic() + 10
            while True:
                try:
                    fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    break
                except BlockingIOError:
                    assert time.monotonic() < deadline, "the orphaned worker still holds the run's lock"
                    time.sleep(0.1)
    finally:
        holder.stdout.close()
        with contextlib.suppress(ProcessLookupError):
            os.kill(worker, signal.SIGKILL)
