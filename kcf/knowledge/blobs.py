"""Content-addressed blobs: learned Q-tables as ``.npz`` files named by their SHA-256.

``ROOT/blobs/<id[:2]>/<id>.npz``. A new blob is staged in a temporary file in that folder, checked there
(:func:`kcf.sim.qtable.load_q_table`: member names, each member's size in the zip directory before anything is
inflated, dtype float32, the shape of the agent's action space and the task's state space, finite values; a
learning curve, when the file holds one, :func:`kcf.knowledge.curve.read_curve`) and only then renamed into
place, so a blob in place is always a checked one. A blob is staged in ``ROOT/staging/<pid>-*.npz`` and,
while its description is being added, marked in ``ROOT/pending/<id>``: what a killed push leaves is removed
by the next push or ``verify`` (:meth:`BlobStore.recover`), so the repository is as it was. Every read
checks the SHA-256 again.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from kcf.errors import KnowledgeError
from kcf.fileio import new_file_mode
from kcf.knowledge.curve import read_curve
from kcf.knowledge.item import UploadTooLarge
from kcf.model import AgentType, TaskSpec
from kcf.sim.qtable import load_q_table


def digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


class BlobStore:
    """The blob folder of a repository.

    Args:
        root: the repository folder.
        max_bytes: the largest blob accepted.
    """

    def __init__(self, root: Path, max_bytes: int) -> None:
        self.folder = root / "blobs"
        self.staging = root / "staging"
        self.pending = root / "pending"
        self.max_bytes = max_bytes

    def path(self, item_id: str) -> Path:
        return self.folder / item_id[:2] / f"{item_id}.npz"

    def has(self, item_id: str) -> bool:
        return self.path(item_id).is_file()

    def stage(self, data: bytes, *, agent: AgentType, task: TaskSpec, grid_size: int) -> tuple[str, Path]:
        """Check ``data`` as a Q-table of ``agent`` in ``task``; returns its id and a staged temporary file.

        Raises:
            KnowledgeError: over the size limit, or not such a Q-table (naming what is wrong); nothing kept.
        """
        if len(data) > self.max_bytes:
            raise UploadTooLarge(f"the blob is {len(data)} bytes, over the upload limit of {self.max_bytes}")
        expected = task.n_states(grid_size) * agent.n_actions * 4
        if expected > self.max_bytes:
            raise UploadTooLarge(
                f"a {agent.name} table in {task.name} on a {grid_size}x{grid_size} grid holds "
                f"{expected} bytes, over the upload limit of {self.max_bytes}"
            )
        item_id = digest(data)
        folder = self.staging
        try:
            folder.mkdir(parents=True, exist_ok=True)
            handle, name = tempfile.mkstemp(prefix=f"{os.getpid()}-", suffix=".npz", dir=folder)
            with os.fdopen(handle, "wb") as stream:
                stream.write(data)
        except OSError as error:
            raise KnowledgeError(
                f"cannot write the blob: {error.strerror or error}", file=str(folder)
            ) from None
        staged = Path(name)
        try:
            load_q_table(staged, agent=agent, task=task, grid_size=grid_size)
            read_curve(staged)
        except KnowledgeError as error:
            staged.unlink(missing_ok=True)
            raise KnowledgeError(error.message, file="blob", element=error.element) from None
        return item_id, staged

    def commit(self, item_id: str, staged: Path) -> None:
        """Move a staged blob into place (the same bytes as any blob already there: content-addressed)."""
        final = self.path(item_id)
        if final.is_file():
            staged.unlink(missing_ok=True)
            return
        os.chmod(staged, new_file_mode())
        final.parent.mkdir(parents=True, exist_ok=True)
        self.pending.mkdir(parents=True, exist_ok=True)
        (
            self.pending / item_id
        ).touch()  # cleared once the item is described; else recover() removes the blob
        os.replace(staged, final)

    def described(self, item_id: str) -> None:
        """The push of ``item_id`` is complete: its description is stored."""
        (self.pending / item_id).unlink(missing_ok=True)

    def recover(self, is_described: Callable[[str], bool]) -> list[str]:
        """Undo what interrupted pushes left (call under the repository's write lock): a blob put in place
        whose description was never added, and staged files of processes that no longer run.

        Returns:
            one line per thing removed.
        """
        removed = []
        for marker in sorted(self.pending.glob("*")) if self.pending.is_dir() else []:
            if not is_described(marker.name):
                self.path(marker.name).unlink(missing_ok=True)
                removed.append(
                    f"blob {marker.name}: its push was interrupted before the description; removed"
                )
            marker.unlink(missing_ok=True)
        for staged in sorted(self.staging.glob("*.npz")) if self.staging.is_dir() else []:
            owner = staged.name.partition("-")[0]
            if not (owner.isdigit() and _alive(int(owner))):
                staged.unlink(missing_ok=True)
                removed.append(f"staged file {staged.name}: left by a stopped push; removed")
        return removed

    def read(self, item_id: str) -> bytes:
        """The blob's bytes, their SHA-256 checked.

        Raises:
            KnowledgeError: missing, or its bytes are not those the id names (altered, truncated).
        """
        path = self.path(item_id)
        try:
            size = path.stat().st_size
            if size > self.max_bytes:
                raise KnowledgeError(f"the blob is {size} bytes, over the limit", file=str(path))
            data = path.read_bytes()
        except OSError:
            raise KnowledgeError("the item's blob is missing", file=str(path)) from None
        if digest(data) != item_id:
            raise KnowledgeError(
                "the blob's SHA-256 is not its id: it was altered or truncated", file=str(path)
            )
        return data

    def load(self, item_id: str, *, agent: AgentType, task: TaskSpec, grid_size: int) -> NDArray[np.float32]:
        """The Q-table of a blob, its hash and its layout checked."""
        self.read(item_id)
        return load_q_table(self.path(item_id), agent=agent, task=task, grid_size=grid_size)

    def ids(self) -> list[str]:
        """The ids of every blob in place."""
        return sorted(path.stem for path in self.folder.glob("??/*.npz") if not path.name.startswith("."))


def _alive(pid: int) -> bool:
    """True when a process ``pid`` runs on this machine."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
