"""Waiting, bounded: the repository's inter-process lock and queries that cannot be cancelled.

:func:`file_lock` is an ``flock`` on ``ROOT/lock``, shared to read, exclusive to write. A ``kcf serve``
holding a repository writes its process id to ``ROOT/served``, so that another process waiting for the lock
is told at once to push through the server's URL instead. :func:`within` waits for a call in a worker thread
at most so long (pyoxigraph cannot cancel a query).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

from kcf.errors import KnowledgeError, QueryError

Result = TypeVar("Result")

LOCK_WAIT = 120.0
"""Seconds a process waits for the repository lock before it gives up (another writer, or a ``kcf serve``)."""
SERVED_FILE = "served"
"""Holds the process id of the ``kcf serve`` that keeps the repository open, so that others fail at once."""


@contextlib.contextmanager
def file_lock(path: Path, exclusive: bool, wait: float = LOCK_WAIT) -> Iterator[None]:
    """Hold an ``flock`` on ``path`` (created if absent), shared or exclusive, waiting up to ``wait`` s."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    try:
        deadline = time.monotonic() + wait
        mode = (fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH) | fcntl.LOCK_NB
        while True:
            try:
                fcntl.flock(handle, mode)
                break
            except BlockingIOError:
                server = _serving_process(path.parent / SERVED_FILE)
                if server is not None:
                    raise KnowledgeError(
                        f"the repository is served by kcf serve (process {server})",
                        file=str(path.parent),
                        hint="use the server's URL as --repo, or stop the server",
                    ) from None
                if time.monotonic() > deadline:
                    raise KnowledgeError(
                        f"the repository stayed locked for {wait:.0f} s",
                        file=str(path),
                        hint="another process holds it: a push, or a `kcf serve` (push through its URL)",
                    ) from None
                time.sleep(0.01)
        yield
    finally:
        os.close(handle)  # releases the lock


def _serving_process(path: Path) -> int | None:
    """The id of the live ``kcf serve`` process that holds the repository (its ``served`` file), if any."""
    try:
        text = path.read_text(encoding="utf-8")[:32].strip()
    except OSError:
        return None
    if not text.isdigit():
        return None
    try:
        os.kill(int(text), 0)
    except ProcessLookupError:
        return None
    except PermissionError:
        pass
    return int(text)


def within(call: Callable[[], Result], timeout: float) -> Result:
    """``call()`` in a worker thread, waited for ``timeout`` seconds at most.

    pyoxigraph cannot cancel a query, and one that computes long before its first solution (a COUNT over a
    large product) never reaches a between-solutions deadline. Past ``timeout`` the caller gets a QueryError
    at once; the worker (a daemon thread) runs on in the background until the query ends, holding what it
    holds (an embedded store's shared lock: pushes wait for it, up to the lock's wait, then fail).
    """
    outcome: dict[str, Any] = {}

    def work() -> None:
        try:
            outcome["value"] = call()
        except BaseException as error:  # handed to the caller, without this thread's frames: they hold
            error.__traceback__ = error.__context__ = error.__cause__ = None  # pyoxigraph objects that
            outcome["error"] = error  # must be dropped in the thread that made them

    worker = threading.Thread(target=work, name="kcf-query", daemon=True)
    worker.start()
    worker.join(timeout)
    if worker.is_alive():
        raise QueryError(
            f"the query ran over its time limit ({timeout:g} s); it was abandoned (it ends in the background)"
        )
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]
