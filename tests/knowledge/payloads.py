"""What a pusher sends, without pytest: run as a script, :mod:`tests.knowledge.pusher` imports it from its own
folder (``tests/__init__.py`` imports pytest, which costs each pushing process a fifth of a second of CPU).
The tests import it through :mod:`tests.knowledge.conftest`."""

from __future__ import annotations

import io
import json
from typing import Any

import numpy as np

GRID = 3
"""A 3x3 grid: a hunter 1 table in 2-vs-1 is 900 x 5 (18 KB)."""


def table_bytes(kb: Any, agent: str, task: str, value: float = 0.0, grid: int = GRID) -> bytes:
    """A Q-table file (``save_q_table``'s format) of ``agent`` in ``task``, every entry ``value``."""
    from kcf.sim.qtable import FORMAT, VERSION, describe

    spaces = describe(kb.agent(agent), kb.task(task), grid)
    metadata = json.dumps({"format": FORMAT, "version": VERSION, **spaces, "meta": {}})
    stream = io.BytesIO()
    np.savez(stream, q_table=np.full(spaces["shape"], value, np.float32), metadata=np.array(metadata))
    return stream.getvalue()


def description(agent: str, task: str, **fields: Any) -> dict[str, Any]:
    """A description as a pusher sends it (JSON data)."""
    return {
        "agent": agent,
        "task": task,
        "grid_size": GRID,
        "seed": 1,
        "episodes": 100,
        "mean_steps_last_100": 40.0,
        "episodes_learned": 100,
        "learning": {"alpha": 0.1, "gamma": 0.9},
        "game": {"grid_size": GRID},
        "code_fingerprint": "c0de",
        **fields,
    }
