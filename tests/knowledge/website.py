"""A small repository for the web page tests, made with the repository API (``kcf cocreate`` takes about a
minute of CPU here), and a runs folder holding one report: served by a real ``kcf serve --runs``.

Four items on a 3x3 grid: hunter 1 and hunter 2 learned 2-vs-1 from scratch (hunter 1's label is hostile
markup); hunter 3 learned 2-vs-1 from hunter 1's table, then 3-vs-1 from its own 2-vs-1 table. So the
lineage of the last is a chain of three with two mappings, and the middle item has a source and a child.
The last was published as ``kcf run --repo`` does, with its learning curve (:data:`LAST_CURVE`, 200
episodes); the others as older items, without one.
"""

from __future__ import annotations

import contextlib
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tests.knowledge.conftest import description, table_bytes, table_with_curve
from tests.knowledge.servers import kcf_serve

HOSTILE = "<script>alert('kcf')</script>"
LAST_CURVE = [60 - episode // 5 for episode in range(200)]
"""The last item's steps per episode: 60 falling by one every 5 episodes."""


@dataclass(frozen=True)
class Site:
    url: str
    hunter1: str
    hunter2: str
    middle: str
    last: str
    runs: Path
    folder: Path


def png(width: int = 2, height: int = 2) -> bytes:
    """A small grey PNG (a stand-in figure)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    rows = b"".join(b"\0" + b"\x80\x80\x80" * width for _ in range(height))
    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    chunks = chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")
    return b"\x89PNG\r\n\x1a\n" + chunks


def step(kb: Any, source: str, source_agent: str, target_agent: str, source_task: str, target_task: str):
    from kcf.knowledge import mapping_hash

    mapping = kb.resolve(source_agent, target_agent, source_task, target_task)
    return {
        "item": source,
        "mapping": mapping_hash(mapping),
        "source_agent": source_agent,
        "target_agent": target_agent,
        "source_task": source_task,
        "target_task": target_task,
    }


def fill(folder: Path, kb: Any) -> dict[str, str]:
    from kcf.knowledge import Repository

    with Repository(folder, kb=kb) as repo:
        first = repo.put(
            table_bytes(kb, "hunter1", "2v1", 1.0), description("hunter1", "2v1", seed=1, label=HOSTILE)
        ).id
        second = repo.put(
            table_bytes(kb, "hunter2", "2v1", 2.0),
            description("hunter2", "2v1", seed=2, mean_steps_last_100=35.0, label="hunter 2 alone"),
        ).id
        middle = repo.put(
            table_bytes(kb, "hunter3", "2v1", 3.0),
            description(
                "hunter3",
                "2v1",
                seed=3,
                mean_steps_last_100=30.0,
                derived_from=[step(kb, first, "hunter1", "hunter3", "2v1", "2v1")],
            ),
        ).id
        last = repo.put(
            table_with_curve(kb, "hunter3", "3v1", LAST_CURVE, 4.0),
            description(
                "hunter3",
                "3v1",
                seed=4,
                mean_steps_last_100=50.0,
                episodes=200,
                derived_from=[step(kb, middle, "hunter3", "hunter3", "2v1", "3v1")],
            ),
        ).id
    return {"hunter1": first, "hunter2": second, "middle": middle, "last": last}


def runs_folder(root: Path) -> Path:
    """``root/runs/demo`` with a report and its figure, and a file beside ``runs`` that must stay unserved."""
    demo = root / "runs" / "demo"
    (demo / "figures").mkdir(parents=True)
    (demo / "report.html").write_text(
        "<!doctype html><html><head><meta charset='utf-8'><title>kcf report</title></head><body>"
        "<h1>kcf transfer report</h1><table><tr><th>Condition</th><th>JS</th></tr>"
        "<tr><td>self_transfer</td><td>12.5</td></tr></table>"
        '<img src="figures/overview.png" alt="overview"></body></html>\n'
    )
    (demo / "figures" / "overview.png").write_bytes(png())
    (root / "runs" / "pending").mkdir()
    (root / "secret.html").write_text("not for the web\n")
    (demo / "figures" / "leak.png").symlink_to(root / "secret.html")
    return root / "runs"


@contextlib.contextmanager
def site(root: Path, kb: Any) -> Iterator[Site]:
    ids = fill(root / "repo", kb)
    runs = runs_folder(root)
    with kcf_serve(root / "repo", root / "server.log", "--runs", str(runs)) as url:
        yield Site(url, ids["hunter1"], ids["hunter2"], ids["middle"], ids["last"], runs, root)
