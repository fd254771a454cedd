"""``kcf run`` as a real process, where only a real process will do: a run killed with SIGKILL resumes to the
uninterrupted results, and SIGTERM stops the worker pool and keeps the written seeds."""

from __future__ import annotations

from pathlib import Path

import pytest

from kcf.cli import main
from kcf.paths import EXPERIMENT_DIR
from tests import subprocess_environment
from tests.experiment.runs import curves

pytestmark = pytest.mark.slow  # a real kcf run process, and the runs it is compared with


def test_a_killed_run_resumes_to_the_uninterrupted_results(tmp_path: Path, kb, capsys) -> None:
    import signal
    import subprocess
    import sys
    import time

    experiment = EXPERIMENT_DIR / "self_transfer.yaml"
    killed = tmp_path / "killed" / "self"
    budget = ["--seeds", "2", "--episodes", "1500", "--source-episodes", "500", "--jobs", "1", "--quiet"]
    command = [sys.executable, "-c", "from kcf.cli import run; run()", "run", str(experiment), *budget]
    process = subprocess.Popen([*command, "--out", str(killed), "--no-report"], env=subprocess_environment())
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


def test_sigterm_stops_the_worker_pool_and_keeps_the_written_seeds(tmp_path: Path) -> None:
    import contextlib
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "run"
    budget = ["--seeds", "4", "--episodes", "1500", "--source-episodes", "500", "--jobs", "2", "--quiet"]
    experiment = str(EXPERIMENT_DIR / "self_transfer.yaml")  # 2v1: small tables, 8 short runs
    command = [sys.executable, "-c", "from kcf.cli import run; run()", "run", experiment, *budget]
    process = subprocess.Popen(
        [*command, "--out", str(out)], stderr=subprocess.PIPE, text=True, env=subprocess_environment()
    )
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
