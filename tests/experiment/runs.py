"""Tiny experiment plans and what their runs leave on disk, for the experiment and command tests."""

from __future__ import annotations

import stat
from pathlib import Path

from kcf.config.schema import load_experiment, with_overrides
from kcf.experiment.plan import build_plan

#: A budget small enough for a test: 2 seeds of 20 episodes (the source too), a 10-episode window.
TINY = {"seeds": 2, "episodes": 20, "source_episodes": 20, "window": 10}


def plan_of(kb, path: Path, **overrides):
    """The plan of the experiment file ``path`` with the TINY budget, changed by ``overrides``."""
    return build_plan(with_overrides(load_experiment(path), **{**TINY, **overrides}), kb)


def curves(run_dir: Path) -> str:
    """The learning curves a run wrote (``curves.csv``)."""
    return (run_dir / "curves.csv").read_text(encoding="utf-8")


def mode(path: Path) -> int:
    """The permission bits of ``path``."""
    return stat.S_IMODE(path.stat().st_mode)


def planned_jobs(plans) -> list:
    """The jobs the runner plans for ``plans`` with no seed written yet and nothing stored."""
    from kcf.experiment.runner import _plan_jobs

    class Empty:
        def has_seed(self, arm, seed):
            return False

    class NoStore:
        def get(self, *args, **kwargs):
            return None

    return _plan_jobs(plans, [Empty() for _ in plans], NoStore()).jobs
