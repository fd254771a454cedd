"""The report's table of source knowledge selected from the repository (``source: {select: repository}``).

Read from each run directory's ``selected_source.json`` (:func:`kcf.experiment.runs.load_run`): per target
hunter type, the item chosen, where it came from (its agent type and task) and why it was chosen.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

TITLE = "Source knowledge selected from the repository"


def selection_table(runs: Sequence[Any]) -> tuple[list[str], list[list[str]]]:
    """One row per pick of every run that selected its source: experiment, hunters, item, origin, reason."""
    header = ["Experiment", "target hunters", "item", "learned by / in", "mean steps (last 100)", "reason"]
    rows = []
    for run in runs:
        selected = run.selected or {}
        for pick in selected.get("picks", []):
            item = pick.get("item", {})
            positions = ", ".join(f"#{position}" for position in pick.get("positions", []))
            rows.append(
                [
                    run.title,
                    f"{pick.get('agent', '?')} {positions}".strip(),
                    str(item.get("id", "?"))[:12],
                    f"{item.get('agent', '?')} / {item.get('task', '?')}",
                    f"{float(item.get('mean_steps_last_100', float('nan'))):.1f}",
                    str(pick.get("reason", "")),
                ]
            )
    return header, rows
