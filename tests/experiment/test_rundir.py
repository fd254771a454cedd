"""The run directory (kcf.experiment.rundir): what a user finds on disk, and bad states on disk."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kcf.config.schema import load_experiment, with_overrides
from kcf.errors import ConfigError
from kcf.experiment.plan import build_plan
from kcf.experiment.rundir import RunDirectory, SeedResult, run_identity
from kcf.paths import EXPERIMENT_DIR
from tests.experiment.runs import mode


@pytest.fixture
def plan(kb):
    loaded = with_overrides(
        load_experiment(EXPERIMENT_DIR / "heterogeneous.yaml"), seeds=2, episodes=20, window=10
    )
    return build_plan(loaded, kb)


def test_run_files_get_the_usual_permissions_not_private_temp_file_ones(tmp_path, plan, umask_022) -> None:
    run = RunDirectory(tmp_path / "run")
    run.prepare(plan)
    run.write_seed(SeedResult("with_transfer", 0, 7, np.array([5, 4, 3]), 0, 0.1, 12))
    for name in ("config.yaml", "plan.json", "run.json", "seeds/with_transfer-0.npz"):
        assert mode(tmp_path / "run" / name) == 0o644, name
    assert sorted(p.name for p in (tmp_path / "run" / "seeds").iterdir()) == ["with_transfer-0.npz"]


def test_the_config_snapshot_is_an_experiment_file_of_the_same_run(tmp_path, plan, kb) -> None:
    RunDirectory(tmp_path / "run").prepare(plan)
    again = build_plan(load_experiment(tmp_path / "run" / "config.yaml"), kb)
    assert run_identity(again) == run_identity(plan)
    config = again.config
    assert config.source_episodes == 20 and config.source_game == plan.config.source_game
    assert config.game_preset == plan.config.game_preset and config.seed_values == (0, 1)
    assert config.game_preset is not None  # the shipped files name a preset: it survives the snapshot
    assert [(d.target, d.source) for d in config.transfer] == [(0, 1), (1, 0), (2, 0)]


def test_an_out_path_that_is_a_file_or_cannot_be_created_is_a_clear_error(tmp_path, plan) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="is a file"):
        RunDirectory(tmp_path / "notes.txt").prepare(plan)
    with pytest.raises(ConfigError, match="cannot write the run directory"):
        RunDirectory(tmp_path / "notes.txt" / "run").prepare(plan)
    assert (tmp_path / "notes.txt").read_text() == "mine"


@pytest.mark.slow  # learning runs
def test_a_corrupt_run_marker_is_an_error_on_resume_and_force_starts_over(tmp_path, plan) -> None:
    run = tmp_path / "run"
    RunDirectory(run).prepare(plan)
    (run / "run.json").write_text("{broken")
    with pytest.raises(ConfigError, match="not a kcf run marker") as caught:
        RunDirectory(run).prepare(plan, resume=True)
    assert "--force" in (caught.value.hint or "")
    (run / "run.json").write_text("[1, 2]")
    with pytest.raises(ConfigError, match="not a kcf run marker"):
        RunDirectory(run).prepare(plan, resume=True)
    RunDirectory(run).prepare(plan, force=True)
    assert json.loads((run / "run.json").read_text())["identity"] == run_identity(plan)


def test_a_truncated_seed_file_names_itself_and_how_to_recover(tmp_path, plan) -> None:
    run = RunDirectory(tmp_path / "run")
    run.prepare(plan)
    run.write_seed(SeedResult("without_transfer", 1, 7, np.arange(20), 0, 0.1, 12))
    path = run.seed_path("without_transfer", 1)
    path.write_bytes(path.read_bytes()[:40])
    with pytest.raises(ConfigError, match="cannot read a seed result") as caught:
        run.read_seed("without_transfer", 1)
    assert caught.value.file == str(path) and "--resume" in (caught.value.hint or "")
