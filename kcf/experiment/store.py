"""A content-addressed store of learned knowledge (the paper's "repository", Fig. 1), on the local disk.

An entry is the result of learning one source task with one seed: one Q-table per hunter (saved with
:func:`kcf.sim.qtable.save_q_table`, readable on their own), the source learning curve, and ``meta.json`` with
the full description it was learned from. Its key is the SHA-256 of that description in canonical JSON: the
task and agent types as read from the ontologies (actions, displacements, sight), the game rules, the learning
parameters, the episodes, the run seed, the kcf version and the fingerprint of the simulator's whole import
closure (:func:`kcf.experiment.fingerprint.code_fingerprint`). Any
change to one of these gives a new key, so stale knowledge is never reused silently.

Layout: ``ROOT/<key[:2]>/<key>/{meta.json, steps.npy, hunter-0.npz, hunter-1.npz, ...}``. An entry is built
in a temporary directory beside it and renamed into place in one ``os.replace``: readers see a whole entry or
none, and two writers of the same key both succeed (the second keeps the first's files).

>>> content_key({"b": 1, "a": [1, 2]}) == content_key({"a": [1, 2], "b": 1})
True
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kcf import __version__
from kcf.errors import KnowledgeError
from kcf.fileio import atomic_write, atomic_write_text
from kcf.model import AgentType, TaskSpec

_CORRUPT = "delete this entry's directory: the source task is then learned again"


def content_key(description: Any) -> str:
    """SHA-256 (hex) of ``description`` as canonical JSON (sorted keys, no spaces)."""
    text = json.dumps(description, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@dataclass(frozen=True)
class StoredKnowledge:
    """One store entry: the learned Q-tables (one per hunter), the learning curve and the description."""

    key: str
    path: Path
    q_tables: tuple[NDArray[np.float32], ...]
    steps: NDArray[np.int64]
    meta: dict[str, Any]


class KnowledgeStore:
    """A directory of learned knowledge, addressed by :func:`content_key` of its description.

    Args:
        root: the store's directory (created on first write).
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    def entry_path(self, key: str) -> Path:
        return self.root / key[:2] / key

    def has(self, key: str) -> bool:
        """True when a complete entry with this key exists."""
        return (self.entry_path(key) / "meta.json").is_file()

    def get(
        self, key: str, *, hunters: Sequence[AgentType], task: TaskSpec, grid_size: int
    ) -> StoredKnowledge | None:
        """The entry with this key, its Q-tables checked against the agents and the task; None if absent."""
        from kcf.sim.qtable import ArraySpec, load_q_table, read_npy

        path = self.entry_path(key)
        if not (path / "meta.json").is_file():
            return None
        try:
            meta = json.loads((path / "meta.json").read_text(encoding="utf-8"))
        except (OSError, ValueError, RecursionError) as err:
            raise KnowledgeError(f"corrupt knowledge entry: {err}", file=str(path), hint=_CORRUPT) from None
        episodes = meta.get("episodes") if isinstance(meta, dict) else None
        length = (episodes,) if isinstance(episodes, int) and not isinstance(episodes, bool) else None
        try:  # the curve's header is checked against the entry's episodes before it is read
            steps = read_npy(path / "steps.npy", ArraySpec(("i8",), length), what="source curve")
            tables = tuple(
                load_q_table(path / f"hunter-{position}.npz", agent=agent, task=task, grid_size=grid_size)
                for position, agent in enumerate(hunters)
            )
        except KnowledgeError as err:
            raise KnowledgeError(err.message, file=err.file, element=err.element, hint=_CORRUPT) from None
        return StoredKnowledge(key, path, tables, steps, meta)

    def put(
        self,
        key: str,
        *,
        description: dict[str, Any],
        q_tables: Sequence[NDArray[np.float32]],
        hunters: Sequence[AgentType],
        task: TaskSpec,
        grid_size: int,
        steps: NDArray[np.int64],
        extra: dict[str, Any] | None = None,
    ) -> Path:
        """Write an entry atomically (temporary directory + ``os.replace``); returns its path."""
        from kcf.sim.qtable import save_q_table

        final = self.entry_path(key)
        if self.has(key):
            return final
        try:
            final.parent.mkdir(parents=True, exist_ok=True)
            staging = Path(tempfile.mkdtemp(prefix=f".tmp-{key[:12]}-", dir=final.parent))
        except OSError as err:
            message = f"cannot write the knowledge store: {err.strerror or err}"
            raise KnowledgeError(message, file=str(self.root)) from None
        try:
            for position, (agent, table) in enumerate(zip(hunters, q_tables, strict=True)):
                meta = {"store_key": key, "hunter_position": position}
                path = staging / f"hunter-{position}.npz"
                save_q_table(path, table, agent=agent, task=task, grid_size=grid_size, meta=meta)
            curve = np.asarray(steps, dtype=np.int64)
            atomic_write(staging / "steps.npy", lambda stream: np.save(stream, curve), binary=True)
            meta_text = json.dumps({"key": key, "kcf": __version__, **description, **(extra or {})}, indent=2)
            atomic_write_text(staging / "meta.json", meta_text)  # last: has() looks for it
            os.chmod(staging, 0o777 & ~_umask())  # mkdtemp makes it private; a store is shared
            _rename_into_place(staging, final, self.has)
        except OSError as err:
            message = f"cannot write a knowledge entry: {err.strerror or err}"
            raise KnowledgeError(message, file=str(final)) from None
        finally:
            if staging.exists():
                shutil.rmtree(staging, ignore_errors=True)
        return final


def _rename_into_place(staging: Path, final: Path, has: Callable[[str], bool]) -> None:
    """Move a staged entry into place; when another writer put the same key first, keep theirs."""
    try:
        os.replace(staging, final)
    except OSError:
        if not has(final.name):
            raise


def _umask() -> int:
    """The process umask (read by setting it and setting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
