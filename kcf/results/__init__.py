"""Stage 5, results: the metrics of eq. 15-18 (pure array functions), Fig. 9-style plots, Table II reports.

This stage reads no run directory itself: runs are loaded by :func:`kcf.experiment.load_runs` and handed in.
The names below are imported on first use (:func:`kcf.lazy_export`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from kcf import lazy_export

if TYPE_CHECKING:
    from kcf.results.intervals import geometric_interval, mean_interval, pooled_interval
    from kcf.results.metrics import condition_metrics
    from kcf.results.report import RunData, write_report

EXPORTS: dict[str, str] = {
    "condition_metrics": "kcf.results.metrics",
    "mean_interval": "kcf.results.intervals",
    "geometric_interval": "kcf.results.intervals",
    "pooled_interval": "kcf.results.intervals",
    "RunData": "kcf.results.report",
    "write_report": "kcf.results.report",
}
"""Public name -> the module defining it."""

__all__ = [
    "RunData",
    "condition_metrics",
    "geometric_interval",
    "mean_interval",
    "pooled_interval",
    "write_report",
]


def __getattr__(name: str) -> Any:
    return lazy_export(__name__, EXPORTS, name)
