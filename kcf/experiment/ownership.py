"""What in a run directory kcf wrote (its manifest), and which process is writing it (its lock).

``manifest.json`` lists every file kcf wrote into the run directory, as paths relative to it. A name is
recorded *before* its file is written, and the manifest is itself replaced atomically, so a crash at any
moment leaves no file of kcf's unlisted. ``kcf run --force`` deletes exactly the listed files and nothing
else: a user's notes or photos beside the results survive, and a manifest that names a file outside the
run directory (``../x``, an absolute path, a path through a symbolic link) is refused before anything is
deleted. A non-empty directory without a manifest is not a kcf run directory and is never written to.

``run.lock`` is held with an exclusive ``flock`` for as long as a command writes the run directory; it
holds the writer's process id, which a second writer is told when it is refused. The operating system
releases the lock when the process ends, however it ends, so a run killed with SIGKILL can be resumed at
once. Two details make that true:

- A forked child (a worker of the local process pool) shares its parent's open file description, and a
  ``flock`` belongs to the description: workers orphaned by a killed parent would keep the run locked.
  Every child therefore closes its copy of the lock right after the fork (``os.register_at_fork``).
- The lock file is never deleted (deleting a held lock file would let a second writer lock a new file of
  the same name); it stays in the directory, listed in the manifest, and ``--force`` keeps it.

On a platform without ``fcntl`` (Windows) the lock is not taken: a second writer is not refused there.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterator
from pathlib import Path, PurePosixPath

from kcf.errors import ConfigError
from kcf.fileio import atomic_write_text

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

MANIFEST = "manifest.json"
LOCK = "run.lock"
OWN_FILES = frozenset({MANIFEST, LOCK})
"""The manifest and the lock: in every run directory, never deleted by ``--force``."""

_HELD_LOCKS: set[int] = set()
"""File descriptors of the run locks this process holds (process-wide, as file descriptors are): a forked
child closes them at once (see the module docstring)."""


def _close_inherited_locks() -> None:
    for descriptor in _HELD_LOCKS:
        with contextlib.suppress(OSError):
            os.close(descriptor)
    _HELD_LOCKS.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_close_inherited_locks)


HAND_EDITED = "the run directory was changed by hand: delete it yourself, or choose another --out"


def _refuse(message: str, path: Path, hint: str = HAND_EDITED) -> ConfigError:
    return ConfigError(message, file=str(path), hint=hint)


def _os_error(err: OSError, path: Path, doing: str) -> ConfigError:
    return ConfigError(f"cannot {doing}: {err.strerror or err}", file=str(path))


def check_owned(path: Path, manifest: Manifest) -> None:
    """Refuse a file, or a non-empty folder without a manifest: not kcf's to write (``runs/..`` included).

    Raises:
        ConfigError: naming the path, with a hint.
    """
    resolved = path.resolve()  # "missing/.." is the current folder, though "missing" does not exist
    if resolved.exists() and not resolved.is_dir():
        raise _refuse("the run directory is a file", path, "choose another --out")
    if not resolved.is_dir() or manifest.exists():
        return
    if any(entry.name != LOCK for entry in resolved.iterdir()):
        raise _refuse(
            "the directory exists and is not a kcf run directory (it has no manifest.json)",
            path,
            "choose another --out (an older kcf's run has none: delete it yourself to start over)",
        )


class Manifest:
    """``RUN_DIR/manifest.json``: the files kcf wrote into ``root`` (see the module docstring)."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self.path = root / MANIFEST
        self._files: list[str] | None = None

    def exists(self) -> bool:
        return self.path.is_file()

    def forget(self) -> None:
        """Read the manifest again on next use (another process may have changed it before we locked)."""
        self._files = None

    def files(self) -> list[str]:
        """The recorded files (none when there is no manifest yet); a manifest kcf did not write -> error."""
        if self._files is None:
            self._files = self._read() if self.exists() else []
        return list(self._files)

    def _read(self) -> list[str]:
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as err:
            raise _refuse(f"the manifest is unreadable: {err}", self.path) from None
        files = data.get("files") if isinstance(data, dict) else None
        if not isinstance(files, list) or not all(isinstance(name, str) for name in files):
            raise _refuse("the manifest is not what kcf writes", self.path)
        for name in files:
            pure = PurePosixPath(name)
            if pure.is_absolute() or not pure.parts or ".." in pure.parts or "\\" in name:
                message = f"the manifest names a file outside the run directory: {name!r}"
                raise _refuse(message, self.path)
        return files

    def record(self, path: Path) -> None:
        """Add ``path`` (inside the run directory) before it is written."""
        name = Path(path).relative_to(self.root).as_posix()
        files = self.files()
        if name in files:
            return
        self._write([*files, name])

    def _write(self, files: list[str]) -> None:
        try:
            atomic_write_text(self.path, json.dumps({"kcf": "run manifest", "files": files}, indent=1) + "\n")
        except OSError as err:
            raise _os_error(err, self.path, "write the run's manifest") from None
        self._files = files

    def holds_results(self) -> bool:
        """True when a recorded file other than the manifest and the lock exists."""
        return any((self.root / name).exists() for name in self.files() if name not in OWN_FILES)

    def delete_recorded(self) -> None:
        """Delete every recorded file but the manifest and the lock; all are checked before any is deleted."""
        root = self.root.resolve()
        doomed = [self.root / name for name in self.files() if name not in OWN_FILES]
        for path in doomed:
            if not path.parent.resolve().is_relative_to(root):
                message = f"the manifest names {path}, which a symbolic link leads out of the run directory"
                raise _refuse(message, self.path)
        for path in doomed:
            if path.is_dir() and not path.is_symlink():
                continue  # a folder where kcf wrote a file: not kcf's, left alone
            try:
                path.unlink(missing_ok=True)
            except OSError as err:
                raise _os_error(err, path, "delete a file of the previous run") from None
        self._write([name for name in self.files() if name in OWN_FILES])


class RunLock:
    """The exclusive lock ``RUN_DIR/run.lock`` (see the module docstring); ``root`` must exist."""

    def __init__(self, root: Path) -> None:
        self.path = root / LOCK
        self._descriptor: int | None = None

    @property
    def held(self) -> bool:
        return self._descriptor is not None

    def acquire(self) -> None:
        """Take the lock and write this process's id into it; held by another process -> ConfigError."""
        if fcntl is None:  # pragma: no cover - Windows
            return
        try:
            descriptor = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as err:
            raise _os_error(err, self.path, "create the run's lock file") from None
        _lock_or_refuse(descriptor, self.path)
        os.ftruncate(descriptor, 0)
        os.pwrite(descriptor, f"{os.getpid()}\n".encode("ascii"), 0)
        self._descriptor = descriptor
        _HELD_LOCKS.add(descriptor)

    def probe(self) -> None:
        """Refuse now if another process holds the lock, taking nothing and creating no file."""
        if fcntl is None or self.held:
            return
        try:
            descriptor = os.open(self.path, os.O_RDWR)
        except OSError:
            return  # no lock file yet: nobody holds it (or acquire() will say why it cannot be made)
        _lock_or_refuse(descriptor, self.path)
        os.close(descriptor)  # releases the lock just taken

    def release(self) -> None:
        """Let go of the lock (the file stays: see the module docstring)."""
        descriptor, self._descriptor = self._descriptor, None
        if descriptor is None:
            return
        _HELD_LOCKS.discard(descriptor)
        with contextlib.suppress(OSError):
            os.ftruncate(descriptor, 0)
        os.close(descriptor)


def _lock_or_refuse(descriptor: int, path: Path) -> None:
    """``flock`` the open lock file; held elsewhere -> close it and raise a ConfigError naming the holder."""
    try:
        fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        holder = os.pread(descriptor, 64, 0).decode("ascii", "replace").strip()
        os.close(descriptor)
        who = f"process {holder}" if holder.isdigit() else "another process"
        raise ConfigError(
            f"the run directory is in use by {who} (it holds {LOCK})",
            file=str(path.parent),
            hint="wait until that kcf command ends, or choose another --out",
        ) from None


@contextlib.contextmanager
def holding(lock: RunLock) -> Iterator[None]:
    """Hold ``lock`` for the ``with`` block; a no-op when this object already holds it (re-entrant)."""
    if lock.held:
        yield
        return
    lock.acquire()
    try:
        yield
    finally:
        lock.release()
