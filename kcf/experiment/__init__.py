"""Stage 4, experiment: plans resolved from experiment files, seeds, the runner and its backends, run
directories and the knowledge store; also the convenience entry points that need both the ontologies and the
simulator.
"""

from kcf.experiment.plan import ExperimentPlan, build_plan, load_plans
from kcf.experiment.rundir import RunDirectory, load_runs
from kcf.experiment.runner import run_experiments
from kcf.experiment.simulate import make_env, simulate
from kcf.experiment.store import KnowledgeStore, content_key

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
