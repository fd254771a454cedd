"""What the runner tells about its work as it goes (:class:`Progress`), and the seeds counted as done."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from kcf.experiment.plan import ARMS, ExperimentPlan
from kcf.experiment.rundir import RunDirectory


class Progress(Protocol):
    """Told about the work as it goes (the CLI draws a rich progress bar).

    A seed is done when both arms of its condition are written (``seeds_done`` counts over conditions).
    """

    def start(self, total_runs: int, total_episodes: int, total_seeds: int, seeds_done: int) -> None: ...

    def advance(self, label: str, episodes: int, seeds_done: int) -> None: ...


def seeds_done(plans: Sequence[ExperimentPlan], run_dirs: Sequence[RunDirectory]) -> int:
    """Seeds (over all conditions) whose two arms are both written."""
    return sum(
        all(run_dir.has_seed(arm, seed) for arm in ARMS)
        for plan, run_dir in zip(plans, run_dirs, strict=True)
        for seed in plan.seeds
    )
