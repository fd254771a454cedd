"""What the report reads from one finished run directory (:class:`RunData`), and which keys it needs.

Runs are loaded by :func:`kcf.experiment.load_runs`; this stage never reads a run directory itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kcf.results.markup import figure_stem, plain_text
from kcf.vocabulary import PAPER_TITLES


@dataclass(frozen=True)
class RunData:
    """What the report needs from one run directory."""

    path: Path
    name: str
    metrics: dict[str, Any]
    config: dict[str, Any]
    curves: dict[str, NDArray[np.int64]] = field(default_factory=dict)
    """Per arm (``with``, ``without``), a ``(n_seeds, episodes)`` array of steps per episode."""

    @property
    def paper_row(self) -> str | None:
        return self.metrics.get("paper_row")

    tag: str = ""
    """Set when several runs of one condition are reported together (their directories' parent)."""
    selected: dict[str, Any] | None = None
    """``selected_source.json``: the source knowledge chosen from the repository, and why."""

    @property
    def title(self) -> str:
        title = plain_text(PAPER_TITLES.get(self.paper_row or "", self.name))
        return f"{title} [{self.tag}]" if self.tag else title

    @property
    def figure_name(self) -> str:
        """The file name of this run's figure, without ``.png`` (:func:`figure_stem`)."""
        return figure_stem(f"{self.name}-{self.tag}" if self.tag else self.name)


REPORTED_KEYS = frozenset(
    {
        "JS",
        "RJS",
        "DCS",
        "RDCS",
        "early_with",
        "early_without",
        "asymptotic_with",
        "asymptotic_without",
        "total_steps_ratio",
        "time_to_threshold_with",
        "time_to_threshold_without",
        "pooled",
        "capped",
        "threshold_steps",
        "seeds",
        "episodes",
        "window",
        "confidence",
        "step_cap",
    }
)
"""The metrics.json keys the report needs (a run without them is not what ``kcf run`` writes). The keys
newer kcf versions add (``RJS_geometric``, ``RJS_pooled``, ``RDCS_geometric``, ``RDCS_pooled``, and the
prediction intervals inside each estimate) are optional: a run written before them is reported with ``–``."""
