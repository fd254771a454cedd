"""Reliability with real processes: 4 processes x 10 concurrent pushes lose nothing (embedded and served,
every item's hash checked afterwards; the four start pushing at one moment, and their pushes are shown to
overlap), and a push killed at any moment leaves the repository as it was."""

from __future__ import annotations

import hashlib
import os
import random
import signal
import subprocess
import sys
import time

import pytest

from kcf.knowledge import Repository
from tests.knowledge.conftest import table_bytes
from tests.knowledge.servers import ROOT, kcf_serve

# subprocesses, forty concurrent pushes; they read the knowledge base from the cache
pytestmark = [pytest.mark.slow, pytest.mark.usefixtures("warm_kb_cache")]
PUSHER = ROOT / "tests" / "knowledge" / "pusher.py"
PROCESSES, PUSHES = 4, 10  # the four push at once: their spans overlap (asserted)
TOKEN = "reliability-token"


def pusher(location: str, first: int, count: int) -> subprocess.Popen:
    """A pusher process (tests/knowledge/pusher.py): it pushes once :func:`go` tells it to."""
    command = [sys.executable, str(PUSHER), location, str(first), str(count), TOKEN]
    return subprocess.Popen(
        command,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        cwd=ROOT,
    )


def go(*processes: subprocess.Popen) -> None:
    """Wait until every pusher has its repository open, then let them all push."""
    for process in processes:
        assert process.stdout.readline().strip() == "ready", process.communicate(timeout=60)[1][-2000:]
    for process in processes:
        process.stdin.write("go\n")
        process.stdin.flush()


def push_concurrently(location: str) -> set[str]:
    """The ids the pushers report; all of them start pushing at once, and their pushes overlap in time."""
    processes = [pusher(location, number * PUSHES, PUSHES) for number in range(PROCESSES)]
    go(*processes)
    reported, spans = set(), []
    for process in processes:
        out, err = process.communicate(timeout=900)
        assert process.returncode == 0, err[-2000:]
        *ids, span = out.split("\n")[:-1]
        assert len(ids) == PUSHES and span.startswith("span ")
        reported |= set(ids)
        spans.append([float(moment) for moment in span.split()[1:]])
    assert max(start for start, _ in spans) < min(end for _, end in spans)  # every pusher was pushing then
    return reported


def expected_ids(kb) -> set[str]:
    return {
        hashlib.sha256(table_bytes(kb, "hunter1", "2v1", float(v))).hexdigest()
        for v in range(PROCESSES * PUSHES)
    }


def check_every_item(repo, kb) -> None:
    items = repo.list()
    assert {item.id for item in items} == expected_ids(kb) and len(items) == PROCESSES * PUSHES
    for item in items:
        table = repo.load(item.id)  # the hash, the layout and the values
        assert float(table[0, 0]) == float(item.seed)
    assert repo.verify() == []


def test_four_processes_pushing_at_once_to_one_folder_lose_nothing(tmp_path, kb):
    reported = push_concurrently(str(tmp_path / "repo"))
    assert reported == expected_ids(kb)
    with Repository(tmp_path / "repo", kb=kb) as repo:
        check_every_item(repo, kb)


def test_four_processes_pushing_at_once_to_kcf_serve_lose_nothing(tmp_path, kb):
    (tmp_path / "token").write_text(TOKEN)
    with kcf_serve(tmp_path / "repo", tmp_path / "serve.log", "--token-file", str(tmp_path / "token")) as url:
        assert push_concurrently(url) == expected_ids(kb)
        check_every_item(Repository.open(url, kb=kb), kb)


def test_a_push_killed_at_any_moment_leaves_the_repository_as_it_was(tmp_path, kb):
    location = str(tmp_path / "repo")
    chance = random.Random(8)
    for round_number in range(4):
        process = pusher(location, 1000 * round_number, 200)
        go(process)
        for _ in range(1 + round_number):
            process.stdout.readline()  # at least one push done
        os.kill(process.pid, 0)
        time.sleep(chance.uniform(0.0, 0.2))  # some pushes on: killed anywhere in one (each ~10-80 ms)
        process.send_signal(signal.SIGKILL)
        process.wait()
        for stream in (process.stdin, process.stdout, process.stderr):
            stream.close()
    with Repository(tmp_path / "repo", kb=kb) as repo:
        assert repo.verify() == []  # recovers first: no blob without its description, no staged file
        items = repo.list()
        assert items and all(float(repo.load(item.id)[0, 0]) == float(item.seed) for item in items)
        assert sorted(repo.blobs.ids()) == sorted(item.id for item in items)
        assert not list((tmp_path / "repo" / "staging").glob("*")) and not list(
            (tmp_path / "repo" / "pending").glob("*")
        )
