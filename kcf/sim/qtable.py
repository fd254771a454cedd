"""Learned Q-tables as files: the "knowledge" that agents share (Sec. III-C, Fig. 4).

A file is a NumPy ``.npz`` archive with two entries: ``q_table`` (float32, ``(n_states, n_actions)``) and
``metadata`` (a JSON string) naming what the table belongs to: the agent type and its action IRIs in column
order, the task and its slot IRIs, the grid size and the shape. Loading checks every one of them against
the agent and task it is loaded for, so a table can never be silently reused with the wrong spaces.
Writes are atomic (:func:`kcf.fileio.atomic_write`: a temporary file in the same directory, then
``os.replace``); no pickle is involved. Only finite values are knowledge: a table holding NaN or infinity is
refused on saving and on loading.

>>> import tempfile, pathlib
>>> from kcf.model import ActionSpec, AgentType, StateSlot, TaskSpec
>>> stop = (ActionSpec("urn:a#stop", "stop", "stop", 0, 0, 0),)
>>> hunter = AgentType("urn:a#h", "h", "h", "hunter", stop, "chebyshev", 1)
>>> slots = tuple(StateSlot(f"urn:s#{k}", k, k, i, k, 0) for i, k in enumerate(["self", "hunter", "prey"]))
>>> task = TaskSpec("urn:t#2v1", "2v1", "2v1", 2, 1, slots)
>>> path = pathlib.Path(tempfile.mkdtemp()) / "h.npz"
>>> table = np.zeros((task.n_states(3), 1), dtype=np.float32)
>>> save_q_table(path, table, agent=hunter, task=task, grid_size=3, meta={"episodes": 10})
>>> load_q_table(path, agent=hunter, task=task, grid_size=3).shape
(900, 1)
>>> read_metadata(path)["meta"]
{'episodes': 10}
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from kcf.errors import KnowledgeError
from kcf.fileio import atomic_write
from kcf.model import AgentType, TaskSpec

FORMAT = "kcf-q-table"
VERSION = 1


def describe(agent: AgentType, task: TaskSpec, grid_size: int) -> dict[str, Any]:
    """What a Q-table of ``agent`` in ``task`` on an N x N grid is: the metadata a file must carry."""
    return {
        "agent": agent.name,
        "agent_iri": agent.iri,
        "actions": [action.iri for action in agent.actions],
        "task": task.name,
        "task_iri": task.iri,
        "slots": [slot.iri for slot in task.slots],
        "grid_size": grid_size,
        "shape": [task.n_states(grid_size), agent.n_actions],
    }


def save_q_table(
    path: str | Path,
    table: NDArray[np.float32],
    *,
    agent: AgentType,
    task: TaskSpec,
    grid_size: int,
    meta: dict[str, Any] | None = None,
) -> None:
    """Write ``table`` with its metadata to ``path`` atomically.

    Raises:
        KnowledgeError: the table's shape does not match the agent's and task's spaces, it holds a value that
            is not a finite float32, ``meta`` is not JSON-serialisable, or the file cannot be written.
    """
    path = Path(path)
    description = describe(agent, task, grid_size)
    if list(np.shape(table)) != description["shape"]:
        raise KnowledgeError(
            f"table shape {tuple(np.shape(table))} does not fit {agent.name} in {task.name} on a "
            f"{grid_size}x{grid_size} grid {tuple(description['shape'])}",
            file=str(path),
        )
    with np.errstate(over="ignore"):  # a float64 beyond float32's range becomes inf: refused just below
        values = np.ascontiguousarray(table, dtype=np.float32)
    _check_finite(values, path)
    try:
        text = json.dumps(
            {"format": FORMAT, "version": VERSION, **description, "meta": meta or {}}, allow_nan=False
        )
    except (TypeError, ValueError) as err:
        raise KnowledgeError(f"metadata is not JSON-serialisable: {err}", file=str(path)) from None

    def write(stream: IO[bytes]) -> None:
        np.savez(stream, q_table=values, metadata=np.array(text))

    try:
        atomic_write(path, write, binary=True)
    except OSError as err:
        raise KnowledgeError(f"cannot write the Q-table: {err.strerror or err}", file=str(path)) from None


def _check_finite(table: NDArray[np.float32], path: Path) -> None:
    """A KnowledgeError when ``table`` holds NaN or infinity (eq. 3 and eq. 8 would silently go wrong)."""
    bad = np.size(table) - int(np.count_nonzero(np.isfinite(table)))
    if bad:
        raise KnowledgeError(f"the Q-table holds {bad} value(s) that are NaN or infinite", file=str(path))


def _open(path: Path) -> tuple[NDArray[np.float32], dict[str, Any]]:
    if not path.is_file():
        raise KnowledgeError("no such Q-table file", file=str(path))
    try:
        with np.load(path, allow_pickle=False) as archive:
            if "q_table" not in archive or "metadata" not in archive:
                raise KnowledgeError("not a kcf Q-table (needs entries q_table and metadata)", file=str(path))
            metadata = json.loads(str(archive["metadata"]))
            table = archive["q_table"]
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile) as err:
        raise KnowledgeError(f"cannot read the Q-table: {err}", file=str(path)) from None
    if not isinstance(metadata, dict) or metadata.get("format") != FORMAT:
        raise KnowledgeError(f"metadata is not of format {FORMAT!r}", file=str(path))
    return table, metadata


def read_metadata(path: str | Path) -> dict[str, Any]:
    """The metadata of a Q-table file (to list a knowledge repository without loading the tables)."""
    return _open(Path(path))[1]


def load_q_table(
    path: str | Path, *, agent: AgentType, task: TaskSpec, grid_size: int
) -> NDArray[np.float32]:
    """Read a Q-table saved by :func:`save_q_table`, checking that it belongs to ``agent`` in ``task``.

    Raises:
        KnowledgeError: missing or corrupt file, or a mismatch, naming the file and what differs.
    """
    path = Path(path)
    table, metadata = _open(path)
    expected = describe(agent, task, grid_size)
    for key in ("agent", "actions", "task", "slots", "grid_size", "shape"):
        if metadata.get(key) != expected[key]:
            raise KnowledgeError(
                f"{key} mismatch: the file has {metadata.get(key)!r}, expected {expected[key]!r}",
                file=str(path),
                element=key,
            )
    if list(table.shape) != expected["shape"] or table.dtype != np.float32:
        raise KnowledgeError(
            f"stored array is {table.dtype}{tuple(table.shape)}, expected float32{tuple(expected['shape'])}",
            file=str(path),
            element="q_table",
        )
    _check_finite(table, path)
    return table
