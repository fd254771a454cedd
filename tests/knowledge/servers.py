"""Real servers for the tests, each on a free port of 127.0.0.1, stopped afterwards: ``kcf serve`` (a
subprocess running this clone's kcf) and ``oxigraph serve`` (the binary of the PyPI package ``oxigraph``)."""

from __future__ import annotations

import contextlib
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HOST = "127.0.0.1"


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind((HOST, 0))
        return int(probe.getsockname()[1])


def wait_until_up(url: str, process: subprocess.Popen, seconds: float = 120.0) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if process.poll() is not None:
            raise RuntimeError(f"the server exited with status {process.returncode}")
        try:
            with urllib.request.urlopen(url, timeout=2):
                return
        except OSError:
            time.sleep(0.2)
    raise RuntimeError(f"the server did not answer {url} within {seconds} s")


@contextlib.contextmanager
def running(command: list[str], probe: str, log: Path, grace: float = 20.0) -> Iterator[subprocess.Popen]:
    """``command`` started, up (``probe`` answers), stopped afterwards: SIGTERM, SIGKILL after ``grace``
    seconds (at once when 0: a server whose threads still compute a runaway query)."""
    environment = {**os.environ, "PYTHONPATH": str(ROOT)}
    with open(log, "wb") as output:
        process = subprocess.Popen(command, stdout=output, stderr=subprocess.STDOUT, env=environment)
        try:
            wait_until_up(probe, process)
            yield process
        finally:
            process.terminate() if grace else process.kill()
            try:
                process.wait(timeout=grace or None)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


@contextlib.contextmanager
def kcf_serve(repo: Path, log: Path, *options: str, grace: float = 20.0) -> Iterator[str]:
    """``kcf serve --repo REPO`` on a free port; yields its URL (stopped as :func:`running` says)."""
    port = free_port()
    command = [
        sys.executable,
        "-m",
        "kcf",
        "serve",
        "--repo",
        str(repo),
        "--host",
        HOST,
        "--port",
        str(port),
        *options,
    ]
    url = f"http://{HOST}:{port}"
    with running(command, f"{url}/openapi.json", log, grace):
        yield url


def oxigraph_binary() -> str | None:
    found = shutil.which("oxigraph") or str(Path(sys.executable).parent / "oxigraph")
    return found if Path(found).is_file() else None


@contextlib.contextmanager
def oxigraph_serve(location: Path, log: Path) -> Iterator[str]:
    """``oxigraph serve --location LOCATION`` on a free port; yields its URL."""
    binary = oxigraph_binary()
    assert binary is not None, "oxigraph serve needs the PyPI package oxigraph (pip install 'kcf[oxigraph]')"
    port = free_port()
    url = f"http://{HOST}:{port}"
    command = [binary, "serve", "--location", str(location), "--bind", f"{HOST}:{port}", "--timeout-s", "10"]
    with running(command, f"{url}/query?query=ASK%7B%7D", log):
        yield url
