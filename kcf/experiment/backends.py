"""Where learning runs execute: the calling process, a local process pool, or a Ray cluster.

A backend takes a picklable top-level function and its argument (one job), runs it somewhere, and hands the
result back when asked; the runner (:mod:`kcf.experiment.runner`) decides what to submit and when. No backend
influences a result: jobs carry their own seeds.

>>> backend = make_backend("local", jobs=1)
>>> handle = backend.submit(abs, -3)
>>> [backend.result(done) for done in backend.wait_any([handle])]
[3]
"""

from __future__ import annotations

import os
import signal
import socket
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, Literal, Protocol

from kcf.errors import ConfigError

BackendName = Literal["local", "ray"]


class Backend(Protocol):
    """Where jobs run: submit them, wait for some to finish, collect their outcomes."""

    def submit(self, function: Callable[[Any], Any], job: Any) -> Any: ...

    def wait_any(self, handles: Sequence[Any]) -> list[Any]: ...

    def result(self, handle: Any) -> Any: ...

    def close(self, abort: bool = False) -> None: ...


class SerialBackend:
    """Runs each job in the calling process when it is waited for (``--jobs 1``)."""

    def __init__(self) -> None:
        self._results: dict[int, Any] = {}
        self._jobs: dict[int, tuple[Callable[[Any], Any], Any]] = {}
        self._submitted = 0

    def submit(self, function: Callable[[Any], Any], job: Any) -> int:
        handle = self._submitted
        self._submitted += 1
        self._jobs[handle] = (function, job)
        return handle

    def wait_any(self, handles: Sequence[int]) -> list[int]:
        first = min(handles)
        function, job = self._jobs.pop(first)
        self._results[first] = function(job)
        return [first]

    def result(self, handle: int) -> Any:
        return self._results.pop(handle)

    def close(self, abort: bool = False) -> None:
        self._jobs.clear()


class LocalBackend:
    """A :class:`~concurrent.futures.ProcessPoolExecutor` with ``jobs`` worker processes."""

    def __init__(self, jobs: int) -> None:
        self._pool = ProcessPoolExecutor(max_workers=jobs)

    def submit(self, function: Callable[[Any], Any], job: Any) -> Future[Any]:
        return self._pool.submit(function, job)

    def wait_any(self, handles: Sequence[Future[Any]]) -> list[Future[Any]]:
        done, _ = wait(handles, return_when=FIRST_COMPLETED)
        return list(done)

    def result(self, handle: Future[Any]) -> Any:
        return handle.result()

    def close(self, abort: bool = False) -> None:
        """Shut the pool down; ``abort`` (Ctrl-C, SIGTERM) stops the running jobs instead of waiting."""
        if not abort:
            self._pool.shutdown(wait=True, cancel_futures=True)
            return
        workers = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for worker in workers:
            worker.kill()  # they hold nothing: results are written by the main process
        for worker in workers:
            worker.join(timeout=10)
        # A job already handed to the queue's feeder thread (a with-transfer job carries its source tables)
        # can block it on a pipe no worker reads any more; the interpreter joins that thread at exit, and
        # the process would hang after "interrupted". Nothing in the queue is needed now.
        call_queue = getattr(self._pool, "_call_queue", None)
        if call_queue is not None:
            call_queue.cancel_join_thread()


class RayBackend:
    """Ray tasks on a cluster at ``address``, or on a local instance bound to 127.0.0.1 (``jobs`` CPUs)."""

    def __init__(self, jobs: int, address: str | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise ConfigError(
                "the Ray backend needs Ray", element="--backend", hint="pip install 'kcf[ray]'"
            ) from None
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # Ray's only switch for its usage report
        self._ray = ray
        if address:  # refused even when this process already holds a Ray instance (it would be used instead)
            check_reachable(address)
        self._owned = not ray.is_initialized()
        if self._owned:
            _keeping_sigterm(lambda: self._start(jobs, address))
        self._remotes: dict[Callable[[Any], Any], Any] = {}

    def _start(self, jobs: int, address: str | None) -> None:
        if address:
            self._ray.init(address=address, log_to_driver=False)
        else:
            self._ray.init(
                num_cpus=jobs, include_dashboard=False, _node_ip_address="127.0.0.1", log_to_driver=False
            )

    def submit(self, function: Callable[[Any], Any], job: Any) -> Any:
        if function not in self._remotes:
            self._remotes[function] = self._ray.remote(num_cpus=1)(function)
        return self._remotes[function].remote(job)

    def wait_any(self, handles: Sequence[Any]) -> list[Any]:
        done, _ = self._ray.wait(list(handles), num_returns=1)
        return list(done)

    def result(self, handle: Any) -> Any:
        return self._ray.get(handle)

    def close(self, abort: bool = False) -> None:
        if self._owned:  # a private instance: its shutdown stops the running tasks too
            self._ray.shutdown()


def _keeping_sigterm(start: Callable[[], None]) -> None:
    """Run ``start`` (``ray.init``) and put back the SIGTERM handler it replaces: ``kcf run`` handles
    SIGTERM like Ctrl-C, Ray's handler would end the process with a native stack dump instead."""
    try:
        previous = signal.getsignal(signal.SIGTERM)
    except ValueError:
        previous = None
    start()
    if previous is not None and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, previous)


def check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """Fail fast when a ``host:port`` (or ``ray://host:port``) Ray address does not accept connections
    (``ray.init`` would retry for minutes). Other forms (``auto``) are left to Ray."""
    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit():
        return
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as err:
        raise ConfigError(
            f"cannot reach a Ray cluster at {address}: {err.strerror or err}",
            element="--address",
            hint="start one with `ray start --head`, or drop --address for a local instance",
        ) from None


def make_backend(name: BackendName, jobs: int, address: str | None = None) -> Backend:
    """The backend for ``--backend NAME --jobs N [--address ADDR]``."""
    if jobs < 1:
        raise ConfigError(f"--jobs must be at least 1, got {jobs}", element="--jobs")
    if name == "ray":
        return RayBackend(jobs, address)
    if name != "local":
        raise ConfigError(f"unknown backend {name!r}; known: local, ray", element="--backend")
    return SerialBackend() if jobs == 1 else LocalBackend(jobs)
