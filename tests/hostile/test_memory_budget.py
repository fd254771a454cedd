"""Runs that cannot fit in memory are refused before their run directory is created (issue 13, section 3).

The available memory is passed in, or the reader replaced; creating a run directory fails the test, so that
no test starts learning where the check is missing.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from kcf.cli import main
from kcf.config import GameConfig, LearningConfig
from kcf.config.schema import parse_experiment
from kcf.errors import ConfigError, ExitStatus
from kcf.experiment.budget import CURVE_ROW_BYTES, PlanNeeds, check_plans
from kcf.experiment.plan import ExperimentPlan, SourcePlan, Team
from kcf.experiment.rundir import RunDirectory
from kcf.sim import memory
from kcf.sim.memory import Memory
from tests.sim.sim_specs import agent, task

GIB = 2**30
TEAM = "{task: 2v1, hunters: [hunter1, hunter2]}"
SOURCE = "{task: 2v1, hunters: [hunter1, hunter2], episodes: 10}"
EXPERIMENT = f"name: tiny\nsource: {SOURCE}\ntarget: {TEAM}\nepisodes: 100\nseeds: 20\nwindow: 10\n"


def plan_4v1(seeds: int = 1, episodes: int = 10) -> ExperimentPlan:
    """2v1 -> 4v1 on the 7x7 grid, four hunter1 (5 actions), built by hand (the ontology has no 4v1)."""
    text = EXPERIMENT.replace("seeds: 20", f"seeds: {seeds}")
    config = parse_experiment(text.replace("episodes: 100", f"episodes: {episodes}")).config
    prey = agent("prey")
    source = SourcePlan("source", Team(task(2), (agent("hunter1"), agent("hunter2")), prey), GameConfig(),
                        LearningConfig(), 10)
    return ExperimentPlan(config, source, Team(task(4), (agent("hunter1"),) * 4, prey), ())


def test_the_needs_of_a_4v1_plan_written_from_the_state_counts():
    needs = PlanNeeds.of(plan_4v1(seeds=20, episodes=10_000))
    assert needs.job == 4 * 49 * 50**4 * 5 * 4 + 8 * 10_000  # 22.8 GiB of Q-tables and a curve
    assert needs.kept == 20 * 4 * 49 * 50**2 * (5 + 5)  # every seed's 2v1 source tables
    assert needs.results == 2 * 20 * 10_000 * CURVE_ROW_BYTES


def test_4v1_on_7x7_is_refused_against_what_is_available():
    with pytest.raises(ConfigError) as caught:
        check_plans([plan_4v1()], jobs=1, available=Memory(21 * GIB, "MemAvailable in /proc/meminfo"))
    message = str(caught.value)
    assert caught.value.element == "game.grid_size" and "task 4v1 on a 7x7 grid" in message
    assert "22.8 GiB" in message and "21.0 GiB is available (MemAvailable in /proc/meminfo)" in message


def test_parallel_runs_count_once_per_worker():
    plan = plan_4v1()
    check_plans([plan], jobs=1, available=Memory(30 * GIB, "x"))
    with pytest.raises(ConfigError, match="2 at a time, --jobs 2") as caught:
        check_plans([plan], jobs=2, available=Memory(30 * GIB, "x"))
    assert "--jobs" in (caught.value.hint or "")


def test_a_ray_cluster_s_runs_do_not_count_against_this_machine():
    check_plans([plan_4v1()], backend="ray", jobs=8, available=Memory(2 * GIB, "x"))


def test_the_results_of_many_episodes_are_refused():
    with pytest.raises(ConfigError, match=r"the results of tiny \(40 curves\) need 5\.8 TiB") as caught:
        check_plans([plan_4v1(seeds=20, episodes=10**9)], backend="ray", available=Memory(64 * GIB, "x"))
    assert caught.value.element == "episodes"


@pytest.fixture()
def no_run_directory(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("a run directory was created")

    monkeypatch.setattr(RunDirectory, "prepare", refuse)


@pytest.mark.slow  # plans a run over the shipped ontologies
@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("episodes: 100", "episodes: 10000000000"), "episodes: Input should be less than or equal to"),
        (("episodes: 100", "episodes: 500000000"), "episodes: the results of tiny (40 curves) need 2.9 TiB"),
    ],
)
def test_kcf_run_refuses_before_the_run_directory_exists(tmp_path, capsys, no_run_directory, change, message):
    path = tmp_path / "tiny.yaml"
    path.write_text(EXPERIMENT.replace(*change))
    out = tmp_path / "runs" / "tiny"
    assert main(["run", str(path), "--out", str(out), "--jobs", "1", "--quiet"]) == ExitStatus.ERROR
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.slow  # over 2 s: a run, a subprocess or a server
def test_kcf_run_names_the_figures_when_the_machine_is_small(tmp_path, capsys, monkeypatch, no_run_directory):
    small = Memory(256 * 2**20, "MemAvailable in /proc/meminfo")
    monkeypatch.setattr(memory, "available_memory", lambda: small)
    path = Path(tmp_path / "tiny.yaml")
    path.write_text(EXPERIMENT)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--jobs", "1"]) == ExitStatus.ERROR
    err = capsys.readouterr().err
    assert "game.grid_size: the learning runs of tiny" in err and "256.0 MiB is available" in err
