"""Running kcf's Java tools: one JVM per run, or one JVM kept for many runs.

A JVM with the OWL API or HermiT takes 1.5–2.5 s of CPU to start and load its classes, more than the checks
of a small ontology take. A process that validates many folders (kcf's own test suite, a library caller that
compares ontology designs) enters :func:`reused_jvms`: each tool then runs its jobs in one JVM of its own, in
serve mode (``tools/common/JobLoop.java``: one job a line on stdin, ``{"kind":"end"}`` after each).
Outside it, every run starts a JVM and ends it, as before. Both give the same records.

>>> with reused_jvms() as pool:
...     pool.running
0
"""

from __future__ import annotations

import collections
import json
import queue
import subprocess
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Protocol

from kcf.errors import KcfError
from kcf.validate.java import JavaTool

Record = dict[str, object]
#: The line the serve mode prints after each job.
END_LINE = '{"kind":"end"}'
#: How long a kept JVM gets to exit once its stdin is closed, before it is killed.
CLOSE_WAIT_S = 5.0
_POOL: ContextVar[JvmPool | None] = ContextVar("kcf_jvm_pool", default=None)


class Started(Protocol):
    """A run handed to a tool: :meth:`collect` waits for its records."""

    def collect(self, name: str, timeout_s: float) -> list[Record]: ...

    def abandon(self) -> None:
        """Stop the run if it has not been collected (a check before it failed)."""


def parse_records(lines: list[str], name: str) -> list[Record]:
    """The JSON objects among a tool's output lines; KcfError for a line that starts like one and is not."""
    records = []
    for line in lines:
        line = line.strip()
        if line.startswith("{"):
            try:
                records.append(json.loads(line))
            except json.JSONDecodeError as error:
                raise KcfError(f"{name} printed a line that is not JSON ({error}): {line[:200]}") from error
    return records


@dataclass
class OneShot:
    """A run in a JVM of its own."""

    process: subprocess.Popen[str]

    def collect(self, name: str, timeout_s: float) -> list[Record]:
        """Wait for the JVM and parse its JSON lines; KcfError if it crashed or timed out."""
        try:
            stdout, stderr = self.process.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired as error:
            self.process.kill()
            self.process.communicate()
            raise KcfError(f"{name} did not finish in {timeout_s:.0f} s") from error
        if self.process.returncode != 0:
            raise KcfError(f"{name} failed (exit {self.process.returncode}): {stderr.strip()[-500:]}")
        return parse_records(stdout.splitlines(), name)

    def abandon(self) -> None:
        """Kill the JVM if it still runs."""
        if self.process.poll() is None:
            self.process.kill()
            self.process.communicate()


class Worker:
    """One tool's JVM in serve mode; one job at a time."""

    def __init__(self, tool: JavaTool) -> None:
        self.process = subprocess.Popen(
            tool.command(["--serve"]),
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            encoding="utf-8",
            cwd="/",  # not the caller's, which may change between jobs: paths in jobs are absolute
        )
        self.lines: queue.Queue[str | None] = queue.Queue()
        self.stderr_tail: collections.deque[str] = collections.deque(maxlen=20)
        self.busy = False
        threading.Thread(target=_queue_lines, args=(self.process.stdout, self.lines), daemon=True).start()
        threading.Thread(target=self.stderr_tail.extend, args=(self.process.stderr,), daemon=True).start()

    @property
    def alive(self) -> bool:
        """The JVM is still running."""
        return self.process.poll() is None

    def submit(self, arguments: list[str]) -> PendingJob:
        """Send one job; its records come with :meth:`PendingJob.collect`."""
        assert self.process.stdin is not None
        self.busy = True
        self.process.stdin.write("\t".join(arguments) + "\n")
        self.process.stdin.flush()
        return PendingJob(self)

    def read_job(self, name: str, timeout_s: float) -> list[Record]:
        """The lines of the job in progress up to its end line; KcfError (and the JVM ended) if the JVM
        dies or the job takes longer than ``timeout_s``."""
        deadline, lines = time.monotonic() + timeout_s, []
        while True:
            try:
                line = self.lines.get(timeout=max(deadline - time.monotonic(), 0.0))
            except queue.Empty:
                self.close()
                raise KcfError(f"{name} did not finish in {timeout_s:.0f} s") from None
            if line is None:
                self.close()
                tail = "".join(self.stderr_tail).strip()[-500:]
                raise KcfError(f"{name} failed (exit {self.process.returncode}): {tail}")
            if line.strip() == END_LINE:
                self.busy = False
                return _job_records(parse_records(lines, name), name)
            lines.append(line)

    def close(self) -> None:
        """End the JVM: close its stdin (the serve loop ends), kill it if it does not exit in time."""
        try:
            if self.process.stdin is not None:
                self.process.stdin.close()
        except OSError:  # the JVM is gone already
            pass
        try:
            self.process.wait(timeout=CLOSE_WAIT_S)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


@dataclass
class PendingJob:
    """A job sent to a kept JVM."""

    worker: Worker

    def collect(self, name: str, timeout_s: float) -> list[Record]:
        """The job's records, as a one-shot run of the tool would print them."""
        return self.worker.read_job(name, timeout_s)

    def abandon(self) -> None:
        """End the kept JVM if the job is still running (its lines would be taken for the next job's)."""
        if self.worker.busy:
            self.worker.process.kill()
            self.worker.close()


@dataclass
class JvmPool:
    """The JVMs kept by :func:`reused_jvms`, one a tool."""

    workers: dict[JavaTool, Worker] = field(default_factory=dict)

    @property
    def running(self) -> int:
        """How many kept JVMs are running."""
        return sum(worker.alive for worker in self.workers.values())

    def submit(self, tool: JavaTool, arguments: list[str]) -> Started:
        """Run the job in the tool's kept JVM (started at first use, again after a crash); in a JVM of its
        own when the kept one is busy or an argument holds a tab or a line break (a job line's separators).
        """
        if any(separator in argument for argument in arguments for separator in "\t\r\n"):
            return run_once(tool, arguments)
        worker = self.workers.get(tool)
        if worker is not None and worker.busy:
            return run_once(tool, arguments)
        if worker is None or not worker.alive:
            worker = self.workers[tool] = Worker(tool)
        return worker.submit(arguments)

    def close(self) -> None:
        """End every kept JVM."""
        for worker in self.workers.values():
            worker.close()
        self.workers.clear()


@contextmanager
def reused_jvms() -> Iterator[JvmPool]:
    """Within this block, every Java tool keeps one JVM for all its runs; they end with the block."""
    pool = JvmPool()
    token = _POOL.set(pool)
    try:
        yield pool
    finally:
        _POOL.reset(token)
        pool.close()


@contextmanager
def one_jvm_per_run() -> Iterator[None]:
    """Within this block, every run starts a JVM of its own again (inside a :func:`reused_jvms` block)."""
    token = _POOL.set(None)
    try:
        yield
    finally:
        _POOL.reset(token)


def run_once(tool: JavaTool, arguments: list[str]) -> OneShot:
    """Start the tool in a JVM of its own."""
    return OneShot(
        subprocess.Popen(tool.command(arguments), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    )


def start(tool: JavaTool, arguments: list[str]) -> Started:
    """Start a run of the tool (in the kept JVM inside :func:`reused_jvms`); wait with :func:`collect`.

    Paths in ``arguments`` must be absolute: a kept JVM does not follow the caller's working directory.
    """
    pool = _POOL.get()
    return run_once(tool, arguments) if pool is None else pool.submit(tool, arguments)


def collect(started: Started, name: str, timeout_s: float = 300.0) -> list[Record]:
    """Wait for a started run and return its JSON records; KcfError if it crashed, failed or timed out."""
    return started.collect(name, timeout_s)


def map_arguments(import_map: dict[str, Path]) -> list[str]:
    """``--map IRI=PATH`` arguments for the tools."""
    arguments: list[str] = []
    for iri, path in sorted(import_map.items()):
        arguments += ["--map", f"{iri}={path.resolve()}"]
    return arguments


def _job_records(records: list[Record], name: str) -> list[Record]:
    """A served job's records; KcfError for the job-error record that stands for a one-shot's failure exit."""
    for record in records:
        if record.get("kind") == "job-error":
            usage = " (usage)" if record.get("usage") else ""
            raise KcfError(f"{name} failed{usage}: {str(record.get('message'))[-500:]}")
    return records


def _queue_lines(stream: IO[str] | None, lines: queue.Queue[str | None]) -> None:
    """Copy a pipe's lines into ``lines``, then ``None`` at its end."""
    for line in stream or ():
        lines.put(line)
    lines.put(None)
