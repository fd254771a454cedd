"""A run directory under attack: names that leave ``runs/``, ``--force`` beside users' files, two writers.

Issue 13, section 1. Every case is what a user could do by mistake; the expectation is that kcf touches
nothing it did not write, and says so in one line with exit status 2.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from kcf.config.schema import load_experiment
from kcf.errors import ConfigError
from tests.hostile.conftest import experiment_named, folder_view, run_kcf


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
