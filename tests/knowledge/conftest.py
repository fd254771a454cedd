"""Knowledge repository fixtures: Q-tables of the shipped agent types written by kcf's own writer, and
repositories in fresh folders on the session's knowledge base."""

from __future__ import annotations

import io
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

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


def table_with_curve(
    kb: Any, agent: str, task: str, steps: Any, value: float = 0.0, grid: int = GRID
) -> bytes:
    """A table as ``kcf run --repo`` publishes it: with the learning curve of ``steps`` per episode."""
    from kcf.experiment.publish import table_blob

    agent_type, task_spec = kb.agent(agent), kb.task(task)
    table = np.full((task_spec.n_states(grid), agent_type.n_actions), value, np.float32)
    return table_blob(table, agent_type, task_spec, grid, np.asarray(steps, np.int64))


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


@pytest.fixture
def make_repo(tmp_path: Path, kb: Any) -> Callable[..., Any]:
    """Repositories in fresh folders (closed after the test)."""
    from kcf.knowledge import Repository

    opened = []

    def make(name: str = "repo", **options: Any) -> Any:
        repo = Repository(tmp_path / name, kb=kb, **options)
        opened.append(repo)
        return repo

    yield make
    for repo in opened:
        repo.close()


@pytest.fixture
def tables(kb: Any) -> Callable[..., bytes]:
    return lambda agent, task, value=0.0, grid=GRID: table_bytes(kb, agent, task, value, grid)
