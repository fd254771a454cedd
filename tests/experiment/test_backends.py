"""Where runs execute (kcf.experiment.backends): one job or two give the same results, Ray gives the local
results, and an unreachable Ray cluster is refused before anything is written."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kcf.errors import ConfigError
from kcf.experiment.runner import run_experiments
from kcf.paths import EXPERIMENT_DIR
from tests.experiment.runs import curves, plan_of


@pytest.mark.slow  # a pool of two worker processes
def test_same_results_with_one_and_two_jobs(tmp_path: Path, kb) -> None:
    plan = plan_of(kb, EXPERIMENT_DIR / "different_action_space.yaml")
    (serial,) = run_experiments([plan], [tmp_path / "one" / plan.name], jobs=1)
    (parallel,) = run_experiments([plan], [tmp_path / "two" / plan.name], jobs=2)
    assert curves(serial) == curves(parallel)
    assert (serial / "metrics.json").read_text() != ""  # written
    one = json.loads((serial / "metrics.json").read_text())
    two = json.loads((parallel / "metrics.json").read_text())
    one[plan.name].pop("elapsed_s"), two[plan.name].pop("elapsed_s")
    assert one == two


@pytest.mark.slow  # on Ray: the session's local instance (tests/conftest.py, ray_instance)
def test_ray_backend_gives_the_local_results(tmp_path: Path, kb, ray_instance) -> None:
    import signal

    # kcf run handles SIGTERM like Ctrl-C: kcf's ray.init (of the session's instance) must not undo it
    assert ray_instance.kept_sigterm is True
    plan = plan_of(kb, EXPERIMENT_DIR / "different_state_space.yaml", episodes=15, window=5)
    (local,) = run_experiments([plan], [tmp_path / "local" / plan.name], jobs=1)

    def as_kcf_run_does(signum, frame):  # nor may a backend on a Ray already up
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, as_kcf_run_does)
    try:
        (ray_run,) = run_experiments(
            [plan], [tmp_path / "ray" / plan.name], backend="ray", jobs=2
        )
        assert signal.getsignal(signal.SIGTERM) is as_kcf_run_does
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert curves(ray_run) == curves(local)
    with pytest.raises(ConfigError, match="cannot reach a Ray cluster"):  # though this process holds Ray
        run_experiments([plan], [tmp_path / "elsewhere"], backend="ray", address="127.0.0.1:1")
    assert not (tmp_path / "elsewhere").exists()


def test_an_unreachable_ray_address_fails_fast_before_writing(tmp_path: Path, kb) -> None:
    plan = plan_of(kb, EXPERIMENT_DIR / "self_transfer.yaml", seeds=1)
    with pytest.raises(ConfigError, match="cannot reach a Ray cluster"):
        run_experiments([plan], [tmp_path / "run"], backend="ray", address="127.0.0.1:1")
    assert not (tmp_path / "run").exists()
