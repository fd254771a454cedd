"""Descriptions pushed to an embedded repository but not yet in its RocksDB store: ``ROOT/staged/``.

Opening the pyoxigraph store for writing costs 0.1 to 0.5 s (RocksDB opens every column family), and only one
process may hold it open, so a push that opened it for one description was slow. A push instead writes the
item's graph as one N-Quads file here (:meth:`StagedDescriptions.add`, atomically: a temporary file, fsync,
rename), under the repository's exclusive lock, and never opens the writer. The next read imports every staged
file into the store in one writer session (:meth:`StagedDescriptions.import_into`): up to
:data:`IMPORT_BATCH` graphs per transaction, then their files removed. A graph already in the store is not
added twice, so an import killed between a transaction and the files' removal is finished by the next one;
a push killed before its rename leaves only a temporary file, which the next writer removes
(:meth:`StagedDescriptions.discard_partial`).
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import pyoxigraph

from kcf.fileio import atomic_write

STAGED_FOLDER = "staged"
IMPORT_BATCH = 1000
"""Staged graphs imported per transaction."""


class StagedDescriptions:
    """The staged graphs of the repository in ``root`` (use under its lock; see the module docstring)."""

    def __init__(self, root: Path) -> None:
        self.path = root / STAGED_FOLDER

    def file(self, name: str) -> Path:
        """The staged file of the graph ``name``."""
        return self.path / (hashlib.sha256(name.encode("utf-8")).hexdigest()[:40] + ".nq")

    def has(self, name: str) -> bool:
        return self.file(name).is_file()

    def add(self, name: str, quads: list[Any]) -> None:
        """Stage the graph ``name`` (its quads all in that graph), atomically."""
        data = pyoxigraph.serialize(quads, format=pyoxigraph.RdfFormat.N_QUADS)
        atomic_write(self.file(name), lambda stream: stream.write(data), binary=True)

    def pending(self) -> list[Path]:
        """The staged files, oldest name first."""
        return sorted(self.path.glob("*.nq")) if self.path.is_dir() else []

    def import_into(self, store: Any, batch: int = IMPORT_BATCH) -> int:
        """Add the staged graphs the writable ``store`` lacks, ``batch`` files per transaction; remove them.

        Returns:
            how many graphs were added.
        """
        files, added = self.pending(), 0
        for first in range(0, len(files), batch):
            chosen, quads, seen = files[first : first + batch], [], set()
            for file in chosen:
                graph = list(pyoxigraph.parse(file.read_bytes(), format=pyoxigraph.RdfFormat.N_QUADS))
                name = graph[0].graph_name if graph else None
                if name is not None and name not in seen and not store.contains_named_graph(name):
                    quads += graph
                    seen.add(name)
            store.extend(quads)  # one transaction: all of the batch or, killed midway, none
            added += len(seen)
            for file in chosen:
                file.unlink()
        return added

    def discard_partial(self) -> None:
        """Remove the temporary files of pushes killed before their rename (call under the exclusive lock:
        no push is under way, so every temporary file here is a leftover)."""
        for temporary in self.path.glob(".*.tmp") if self.path.is_dir() else []:
            temporary.unlink(missing_ok=True)
