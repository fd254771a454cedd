"""Stage 4, experiment: plans resolved from experiment files, seeds, the runner and its backends, run
directories and the knowledge store; also the convenience entry points that need both the ontologies and the
simulator.

The names below are imported on first use (:func:`kcf.lazy_export`). :func:`simulate` shares its name with
its module :mod:`kcf.experiment.simulate`; the package keeps the function under that name even when the
module is imported directly (the import system would otherwise set the attribute to the module).
"""

from __future__ import annotations

import sys
from types import ModuleType
from typing import TYPE_CHECKING, Any

from kcf import lazy_export

if TYPE_CHECKING:
    from kcf.experiment.plan import ExperimentPlan, build_plan, load_plans
    from kcf.experiment.rundir import RunDirectory
    from kcf.experiment.runner import run_experiments
    from kcf.experiment.runs import load_runs
    from kcf.experiment.simulate import make_env, simulate
    from kcf.experiment.store import KnowledgeStore, content_key

EXPORTS: dict[str, str] = {
    "ExperimentPlan": "kcf.experiment.plan",
    "build_plan": "kcf.experiment.plan",
    "load_plans": "kcf.experiment.plan",
    "RunDirectory": "kcf.experiment.rundir",
    "load_runs": "kcf.experiment.runs",
    "run_experiments": "kcf.experiment.runner",
    "make_env": "kcf.experiment.simulate",
    "simulate": "kcf.experiment.simulate",
    "KnowledgeStore": "kcf.experiment.store",
    "content_key": "kcf.experiment.store",
}
"""Public name -> the module defining it."""

__all__ = [
    "ExperimentPlan",
    "KnowledgeStore",
    "RunDirectory",
    "build_plan",
    "content_key",
    "load_plans",
    "load_runs",
    "make_env",
    "run_experiments",
    "simulate",
]


def __getattr__(name: str) -> Any:
    return lazy_export(__name__, EXPORTS, name)


class _Package(ModuleType):
    """This package's module type: importing the submodule ``simulate`` does not hide the function."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name == "simulate" and isinstance(value, ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package
