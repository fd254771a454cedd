"""Atomic file writes, shared by every module that writes a file users keep.

A file is written to a temporary file in the same folder, flushed to disk, given the permissions of any new
file (``mkstemp`` makes it private) and moved into place with one ``os.replace``: a reader sees the old file
or the new one, never half of one, and a failed write leaves no temporary file behind.

>>> import tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> atomic_write_text(folder / "sub" / "a.txt", "hello")
>>> (folder / "sub" / "a.txt").read_text(), sorted(p.name for p in (folder / "sub").iterdir())
('hello', ['a.txt'])
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any


def atomic_write(path: Path, write: Callable[[IO[Any]], object], *, binary: bool = False) -> None:
    """Call ``write(stream)`` on a temporary file beside ``path``, then move it into place.

    Args:
        path: the file to create or replace; missing parent folders are created.
        write: writes the content to the open stream it is given.
        binary: open the stream in binary mode (else UTF-8 text).

    Raises:
        OSError: the folder or the file cannot be written (nothing is left behind).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        mode, encoding = ("wb", None) if binary else ("w", "utf-8")
        with os.fdopen(handle, mode, encoding=encoding) as stream:
            write(stream)
            stream.flush()
            os.fsync(stream.fileno())
        os.chmod(temporary, new_file_mode())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically; see :func:`atomic_write`."""
    atomic_write(path, lambda stream: stream.write(text))


def new_file_mode() -> int:
    """The permissions of a new file under the process umask (``mkstemp`` makes files private)."""
    return 0o666 & ~_umask()


def _umask() -> int:
    """The process umask (``os.umask`` can only be read by setting it, so set it back at once)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
