"""An item's learning curve: the steps to capture in each episode of the run that learned its table, bounded.

A published blob (a kcf Q-table file, :mod:`kcf.sim.qtable`) holds it as the optional member ``curve``
(float64, one value per point) and, in its metadata, ``meta.curve`` = ``{"episodes": N, "bin": B}``:
point ``i`` is the mean steps of episodes ``i*B + 1`` to ``min((i+1)*B, N)`` (episodes from 1). A run of at
most :data:`~kcf.vocabulary.CURVE_POINTS` episodes is kept whole (``B = 1``); a longer one is binned to at
most that many points, so a curve adds at most 16 KB (2,000 float64) to an item, whatever the run's length.

A stored curve is untrusted input: :func:`read_curve` checks the member's dtype, shape and size from the zip
directory and its ``.npy`` header before reading it (:func:`kcf.sim.qtable.read_npz`), then its metadata
(whole numbers, a point count that fits ``N`` and ``B``, within the bound) and its values (finite, not
negative).

>>> curve = binned([10, 20, 30, 40, 50], max_points=2)
>>> curve.bin, curve.steps.tolist(), curve.episodes_at().tolist()
(3, [20.0, 45.0], [2.0, 4.5])
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kcf.errors import KnowledgeError
from kcf.sim.qtable import CURVE_MEMBER, METADATA, OPTIONAL_MEMBERS, ArraySpec, read_npz
from kcf.vocabulary import CURVE_POINTS

MEMBER = CURVE_MEMBER
SPEC = ArraySpec(("f8",), None, max_bytes=CURVE_POINTS * 8)
"""The stored curve: float64, one dimension, at most :data:`CURVE_POINTS` values (checked before reading)."""


@dataclass(frozen=True)
class Curve:
    """A learning curve, binned: ``steps[i]`` is the mean steps of the ``i``-th run of ``bin`` episodes.

    Attributes:
        episodes: the episodes the run learned.
        bin: episodes per point (the last point may hold fewer).
        steps: the mean steps to capture of each point.
    """

    episodes: int
    bin: int
    steps: NDArray[np.float64]

    def episodes_at(self) -> NDArray[np.float64]:
        """The episode in the middle of each point's bin (episodes from 1)."""
        first = np.arange(len(self.steps), dtype=np.float64) * self.bin + 1
        last = np.minimum(first + self.bin - 1, self.episodes)
        return (first + last) / 2

    def metadata(self) -> dict[str, int]:
        """What the blob's metadata says of the curve (``meta.curve``)."""
        return {"episodes": self.episodes, "bin": self.bin}


def binned(steps: Sequence[float] | NDArray[Any], max_points: int = CURVE_POINTS) -> Curve:
    """The curve of a run's ``steps`` per episode: whole up to ``max_points`` episodes, else the means of
    bins of ``ceil(episodes / max_points)`` episodes (the last bin holds what is left)."""
    values = np.asarray(steps, dtype=np.float64).reshape(-1)
    if not len(values):
        return Curve(0, 1, values)
    size = max(1, math.ceil(len(values) / max_points))
    starts = np.arange(0, len(values), size)
    counts = np.diff(np.append(starts, len(values)))
    return Curve(len(values), size, np.add.reduceat(values, starts) / counts)


def read_curve(path: Path) -> Curve | None:
    """The learning curve stored in the Q-table file ``path``; None when it holds none (an older item).

    Raises:
        KnowledgeError: naming the file and ``curve``: a curve over the bound, of another dtype or shape,
            whose metadata is missing or does not fit its length, or with a value not finite or negative.
    """
    where = str(path)
    data = read_npz(
        path,
        {"metadata": METADATA, MEMBER: SPEC},
        what="kcf Q-table",
        allowed=("q_table",),
        optional=OPTIONAL_MEMBERS,
    )
    if MEMBER not in data:
        return None
    try:
        described = json.loads(str(data["metadata"])).get("meta", {}).get(MEMBER)
    except (ValueError, RecursionError, AttributeError):
        described = None
    if not isinstance(described, dict) or sorted(described) != ["bin", "episodes"]:
        raise KnowledgeError(
            "the metadata does not describe the curve (meta.curve)", file=where, element=MEMBER
        )
    episodes, size = described["episodes"], described["bin"]
    if not all(isinstance(n, int) and not isinstance(n, bool) and 1 <= n < 2**63 for n in (episodes, size)):
        raise KnowledgeError(
            "the curve's episodes and bin must be whole numbers >= 1", file=where, element=MEMBER
        )
    steps = np.asarray(data[MEMBER], dtype=np.float64)
    if len(steps) != math.ceil(episodes / size):
        raise KnowledgeError(
            f"the curve has {len(steps)} points; {episodes} episodes in bins of {size} make "
            f"{math.ceil(episodes / size)}",
            file=where,
            element=MEMBER,
        )
    if not (np.isfinite(steps).all() and (steps >= 0).all()):
        raise KnowledgeError(
            "the curve holds a value that is not a finite step count", file=where, element=MEMBER
        )
    return Curve(episodes, size, steps)


def curve_members(steps: Sequence[float] | NDArray[Any] | None) -> tuple[dict[str, Any], dict[str, Any]]:
    """What :func:`kcf.sim.qtable.save_q_table` writes for a run's ``steps`` (None: no curve): the metadata
    (``meta``) and the members."""
    if steps is None or not len(steps):
        return {}, {}
    curve = binned(steps)
    return {MEMBER: curve.metadata()}, {MEMBER: curve.steps}
