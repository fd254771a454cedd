"""τ schedules: the weight of eq. 8 as a function of the episode, instead of a constant.

``learning.tau`` is a number (the paper's constant 0.5) or one of the mappings below; the schedule is
evaluated once per learning run into one float64 per episode (:meth:`LinearTau.values`), which the
kernel and the pure-Python reference both read at the start of each selection (episode 0 first).

>>> LinearTau(start=0.5, end=0.0, episodes=4).values(6).tolist()
[0.5, 0.375, 0.25, 0.125, 0.0, 0.0]
>>> ExponentialTau(start=0.8, floor=0.2, rate=0.5).values(4).tolist()
[0.8, 0.4, 0.2, 0.2]
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import Field, StrictInt, model_validator

from kcf.config.strict import StrictModel


class LinearTau(StrictModel):
    """``τ(e) = start + (end - start) · min(e, episodes) / episodes``: from ``start`` at episode 0 to
    ``end`` at episode ``episodes``, then ``end``."""

    schedule: Literal["linear"] = "linear"
    """The schedule's name."""
    start: float = Field(gt=0.0, lt=1.0)
    """τ at episode 0, 0 < start < 1."""
    end: float = Field(ge=0.0, lt=1.0)
    """τ from episode ``episodes`` on, 0 <= end < 1 (0: the target's own values alone)."""
    episodes: StrictInt = Field(ge=1, le=10**9)
    """Episodes the change takes."""

    @property
    def peak(self) -> float:
        """The largest τ of the schedule (what eq. 8's Σ τ < 1 is checked with)."""
        return max(self.start, self.end)

    def values(self, n_episodes: int) -> NDArray[np.float64]:
        """τ of episodes ``0 .. n_episodes - 1``."""
        done = np.minimum(np.arange(n_episodes, dtype=np.float64), float(self.episodes))
        return self.start + (self.end - self.start) * (done / float(self.episodes))


class ExponentialTau(StrictModel):
    """``τ(e) = max(floor, start · rate^e)``: decay by ``rate`` each episode down to ``floor``."""

    schedule: Literal["exponential"] = "exponential"
    """The schedule's name."""
    start: float = Field(gt=0.0, lt=1.0)
    """τ at episode 0, 0 < start < 1."""
    floor: float = Field(0.0, ge=0.0, lt=1.0)
    """The least τ, 0 <= floor <= start."""
    rate: float = Field(gt=0.0, lt=1.0)
    """The factor applied each episode, 0 < rate < 1."""

    @model_validator(mode="after")
    def _check_floor(self) -> ExponentialTau:
        if self.floor > self.start:
            raise ValueError(f"floor {self.floor} is above start {self.start}: τ would never decay")
        return self

    @property
    def peak(self) -> float:
        """The largest τ of the schedule (its start)."""
        return self.start

    def values(self, n_episodes: int) -> NDArray[np.float64]:
        """τ of episodes ``0 .. n_episodes - 1``."""
        decayed = self.start * np.power(self.rate, np.arange(n_episodes, dtype=np.float64))
        return np.maximum(decayed, self.floor)


TauSchedule = LinearTau | ExponentialTau
"""A τ that changes with the episode; ``schedule: linear`` or ``schedule: exponential`` picks the form."""
SCHEDULES: dict[str, type[TauSchedule]] = {"linear": LinearTau, "exponential": ExponentialTau}
"""The schedules by the name their ``schedule`` key gives."""


def tau_peak(tau: Any) -> Any:
    """The largest value τ takes: a schedule its peak, anything else itself (for :func:`check_tau`)."""
    return tau.peak if isinstance(tau, LinearTau | ExponentialTau) else tau
