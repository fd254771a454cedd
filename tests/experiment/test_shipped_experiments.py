"""The shipped experiment files: each is an experiment or the source of one, the four paper conditions are
Table I's, and every experiment runs end to end with a tiny budget (a smoke test per file)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kcf.config.schema import load_experiment
from kcf.experiment.runner import run_experiments
from kcf.paths import EXPERIMENT_DIR
from tests.experiment.runs import curves, plan_of

EXPERIMENT_FILES = sorted(EXPERIMENT_DIR.glob("*.yaml"))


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


def smoke_params() -> list:
    """The experiment files; the 3v1 targets (a 3v1 Q-table is filled by eq. 8 for every state) are slow."""
    slow = {"heterogeneous", "different_state_space"}
    return [
        pytest.param(path, id=path.stem, marks=[pytest.mark.slow] if path.stem in slow else [])
        for path in EXPERIMENT_FILES
        if is_experiment(path)
    ]


@pytest.mark.parametrize("path", smoke_params())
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
