"""Fixtures of the hostile-input tests: a tiny finished run, crafted experiment files, a view of a folder."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from kcf.cli import main
from kcf.paths import EXPERIMENT_DIR, ONTOLOGY_DIR

BUDGET = ["--seeds", "1", "--episodes", "20", "--source-episodes", "20", "--window", "5", "--jobs", "1"]
"""A few seconds of learning: enough to write every file of a run directory."""

SELF_TRANSFER = EXPERIMENT_DIR / "self_transfer.yaml"


def run_kcf(*words: str | Path) -> int:
    """``kcf WORDS...`` in this process, quiet, with the tiny budget when it runs an experiment."""
    argv = [str(word) for word in words]
    if argv[0] == "run":
        argv += [*BUDGET, "--quiet"]
    return main(argv)


def experiment_named(folder: Path, name: str) -> Path:
    """The shipped self-transfer experiment under another ``name``, written into ``folder``."""
    text = SELF_TRANSFER.read_text(encoding="utf-8")
    text = text.replace("name: self_transfer", f"name: {json.dumps(name)}")
    source = json.dumps(str(EXPERIMENT_DIR / "source_2v1.yaml"))
    text = text.replace("source: source_2v1.yaml", f"source: {source}")
    text = text.replace("ontology: ../ontologies", f"ontology: {json.dumps(str(ONTOLOGY_DIR))}")
    path = folder / "experiment.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def folder_view(folder: Path) -> dict[str, bytes | None]:
    """Every entry below ``folder``: a file's bytes, None for a folder (to compare before and after)."""
    return {
        path.relative_to(folder).as_posix(): None if path.is_dir() else path.read_bytes()
        for path in sorted(folder.rglob("*"))
    }


@pytest.fixture(scope="session")
def finished_run(tmp_path_factory) -> Path:
    """A finished self-transfer run (report included), read only: copy it before changing it."""
    out = tmp_path_factory.mktemp("finished") / "self_transfer"
    assert run_kcf("run", SELF_TRANSFER, "--out", out) == 0
    return out


@pytest.fixture
def run_copy(finished_run: Path, tmp_path: Path) -> Path:
    """A copy of the finished run, in this test's own folder."""
    copy = tmp_path / "runs" / "self_transfer"
    shutil.copytree(finished_run, copy)
    return copy
