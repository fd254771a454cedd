"""Stage 5, results: the metrics of eq. 15-18 (pure array functions), Fig. 9-style plots, Table II reports.

This stage reads no run directory itself: runs are loaded by :func:`kcf.experiment.load_runs` and handed in.
"""

from kcf.results.metrics import condition_metrics, mean_interval
from kcf.results.report import RunData, write_report

__all__ = ["RunData", "condition_metrics", "mean_interval", "write_report"]
