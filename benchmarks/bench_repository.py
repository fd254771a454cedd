"""Speed of the knowledge repository with N items (default 10 000), embedded and served.

The repository is filled with ``put_many`` (batches of 500 under one hold of the lock): tables of hunters 1,
2 and 3 in 2-vs-1 on a 2x2 grid (small blobs, so the figures are the repository's, not the disk's), in
derivation chains of five (each item derived from the one before, with a mapping hash). Then, at N items:

- push: single ``put`` calls, each a whole push (blob checked, lock, description in its own transaction);
- select: ``select("hunter3", "3v1")`` for an environment nobody knows (every item ranked through OITM);
- lineage: the SPARQL lineage query (``kcf/knowledge/queries/lineage.rq``, item bound) of a chain's last item.

Embedded pushes are measured twice on the same folder: as they are (each push stages its description as a
file, imported into the store by the next read: ``kcf.knowledge.staged``) and as they were before
(``staged_writes=False``: each push opens the RocksDB store for writing, 0.1-0.5 s), ratio first.

Served: the same folder under ``kcf serve`` on a free port of 127.0.0.1, through ``Repository.open(URL)``
(pushes over HTTP with the token; lineage through ``/sparql``). Targets (issue 8): select p50 <= 50 ms,
lineage p50 <= 20 ms. Web pages (issue 14), asked for as a browser does: ``/`` (the first page of the
10 000 items, sorted) and the page of the last item of a chain of :data:`LONG_CHAIN` items (its lineage
drawn with 50 nodes, its learning curve of 100,000 episodes drawn with 2,000 points); targets p50 <= 200 ms
each.
Run: .venv/bin/python benchmarks/bench_repository.py [--items N] [--pushes N] [--json] [--pages-only]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

AGENTS = ("hunter1", "hunter2", "hunter3")
CHAIN = 5
LONG_CHAIN = 50
CURVE_EPISODES = 100_000
BROWSER = "text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8"


def percentile(values: list[float], share: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(share * len(ordered)))]


def timings(call: Any, repeats: int) -> list[float]:
    found = []
    for number in range(repeats):
        start = time.perf_counter()
        call(number)
        found.append(time.perf_counter() - start)
    return found


def push_args(kb: Any, number: int) -> tuple[bytes, dict[str, Any]]:
    """The ``number``-th item: a table of one hunter type, derived from the one before (but chain heads)."""
    from tests.knowledge.conftest import description, table_bytes

    agent = AGENTS[number % len(AGENTS)]
    extra: dict[str, Any] = {}
    if number % CHAIN:
        previous = AGENTS[(number - 1) % len(AGENTS)]
        source = hashlib.sha256(table_bytes(kb, previous, "2v1", float(number - 1), grid=2)).hexdigest()
        extra["derived_from"] = [
            {
                "item": source,
                "mapping": "0" * 64,
                "source_agent": previous,
                "target_agent": agent,
                "source_task": "2v1",
                "target_task": "2v1",
            }
        ]
    blob = table_bytes(kb, agent, "2v1", float(number), grid=2)
    return blob, description(
        agent, "2v1", grid_size=2, seed=number, mean_steps_last_100=float(number % 97), **extra
    )


def fill(repo: Any, kb: Any, count: int) -> float:
    start = time.perf_counter()
    for first in range(0, count, 500):
        repo.put_many([push_args(kb, number) for number in range(first, min(count, first + 500))])
    return time.perf_counter() - start


def long_chain(repo: Any, kb: Any) -> str:
    """Push :data:`LONG_CHAIN` items, each derived from the one before; the id of the last, which carries a
    learning curve at its bound (:data:`CURVE_EPISODES` episodes binned to 2,000 points)."""
    from tests.knowledge.conftest import description, table_bytes, table_with_curve

    source = None
    for number in range(LONG_CHAIN):
        agent = AGENTS[number % len(AGENTS)]
        extra: dict[str, Any] = {}
        if source is not None:
            previous = AGENTS[(number - 1) % len(AGENTS)]
            step = {"item": source, "mapping": "0" * 64, "source_agent": previous, "target_agent": agent}
            extra["derived_from"] = [{**step, "source_task": "2v1", "target_task": "2v1"}]
        blob = table_bytes(kb, agent, "2v1", -1.0 - number, grid=2)
        if number == LONG_CHAIN - 1:
            steps = 200 - 150 * (1 - np.exp(-np.arange(CURVE_EPISODES) / 5000))
            blob = table_with_curve(kb, agent, "2v1", steps.astype(np.int64), -1.0 - number, grid=2)
        source = repo.put(blob, description(agent, "2v1", grid_size=2, seed=10**9 + number, **extra)).id
    assert source is not None
    return source


def page_timings(url: str, repeats: int = 20) -> list[float]:
    """Seconds to GET a page as a browser (after one request that warms the server's caches)."""
    from kcf.knowledge import web

    def fetch(number: int) -> None:
        answer = web.request(url, headers={"Accept": BROWSER}, limit=2**26)
        assert answer.status == 200 and answer.content_type.startswith("text/html"), answer.body[:200]

    fetch(0)
    return timings(fetch, repeats)


def curve_points(url: str) -> int:
    """The points of the learning curve an item page draws (0: none)."""
    import re

    from kcf.knowledge import web

    body = web.request(url, headers={"Accept": BROWSER}, limit=2**26).body.decode()
    found = re.search(r'<polyline class="curve" points="([^"]*)"', body)
    return len(found.group(1).split()) if found else 0


def lineage_text(item_id: str) -> str:
    from kcf.knowledge.repository import repository_query

    return repository_query("lineage").replace(
        "?item prov:wasDerivedFrom*", f"<urn:kcf:item:{item_id}> prov:wasDerivedFrom*"
    )


def measure(repo: Any, kb: Any, count: int, pushes: int, lineage: Any) -> dict[str, float]:
    push = timings(lambda n: repo.put(*push_args(kb, count + CHAIN * n)), pushes)  # chain heads: no source
    select = timings(lambda n: repo.select("hunter3", "3v1", 2, limit=20), 20)
    lineages = timings(lineage, 50)
    return {
        "push_p50_ms": 1000 * statistics.median(push),
        "push_p99_ms": 1000 * percentile(push, 0.99),
        "pushes_per_s": len(push) / sum(push),
        "select_p50_ms": 1000 * statistics.median(select),
        "lineage_p50_ms": 1000 * statistics.median(lineages),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--items", type=int, default=10_000)
    parser.add_argument("--pushes", type=int, default=100)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--pages-only", action="store_true", help="measure the web pages only")
    args = parser.parse_args()
    import pyoxigraph

    from kcf.knowledge import Repository
    from kcf.knowledge.repository import repository_query
    from kcf.semantic.oitm import load_knowledge_base
    from tests.knowledge.servers import kcf_serve

    kb = load_knowledge_base()
    folder = Path(tempfile.mkdtemp(prefix="kcf-bench-repository-"))
    report: dict[str, Any] = {"items": args.items}
    with Repository(folder / "repo", kb=kb) as repo:
        report["fill_s"] = fill(repo, kb, args.items)
        last = next(s.id for s in repo.list() if s.seed == CHAIN - 1)  # the end of the first chain
        query = repository_query("lineage")
        bound = {"item": pyoxigraph.NamedNode(f"urn:kcf:item:{last}")}
        if not args.pages_only:
            report["embedded"] = measure(
                repo, kb, args.items, args.pushes, lambda n: repo.graphs.select(query, bound)
            )
        assert len(repo.graphs.select(query, bound)) == CHAIN - 1
        chain_end = long_chain(repo, kb)
    if not args.pages_only:
        with Repository(folder / "repo", kb=kb, staged_writes=False) as before:
            report["embedded_before"] = measure(
                before, kb, args.items + 50_000, args.pushes, lambda n: before.graphs.select(query, bound)
            )
    (folder / "token").write_text("bench-token")
    with kcf_serve(folder / "repo", folder / "serve.log", "--token-file", str(folder / "token")) as url:
        remote = Repository.open(url, token="bench-token", kb=kb)
        text = lineage_text(last)
        if not args.pages_only:
            report["served"] = measure(
                remote, kb, args.items + 100_000, args.pushes, lambda n: remote.query(text)
            )
        report["pages"] = {
            "index_p50_ms": 1000 * statistics.median(page_timings(url + "/")),
            "item_50_node_lineage_p50_ms": 1000 * statistics.median(page_timings(f"{url}/items/{chain_end}")),
            "items_listed": len(remote.list()),
            "item_curve_points": curve_points(f"{url}/items/{chain_end}"),
        }
    print(json.dumps(report, indent=2) if args.json else _table(report))
    return 0


def _table(report: dict[str, Any]) -> str:
    lines = [f"{report['items']} items (filled in {report['fill_s']:.0f} s)"]
    if "embedded" in report:
        lines += [
            "",
            "| | push p50 | push p99 | pushes/s | select p50 (unknown env.) | lineage query p50 |",
            "|---|---|---|---|---|---|",
        ]
    names = {"embedded_before": "embedded, before (a writer opened per push)"}
    for mode in [mode for mode in ("embedded", "embedded_before", "served") if mode in report]:
        row = report[mode]
        lines.append(
            f"| {names.get(mode, mode)} | {row['push_p50_ms']:.0f} ms | {row['push_p99_ms']:.0f} ms | "
            f"{row['pushes_per_s']:.1f} | {row['select_p50_ms']:.1f} ms | {row['lineage_p50_ms']:.1f} ms |"
        )
    if "embedded" in report:
        now, then = report["embedded"], report["embedded_before"]
        lines += [
            "",
            "embedded push, staged / before: "
            f"p50 {now['push_p50_ms'] / then['push_p50_ms']:.3f} ({now['push_p50_ms']:.1f} ms / "
            f"{then['push_p50_ms']:.0f} ms), p99 {now['push_p99_ms'] / then['push_p99_ms']:.3f} "
            f"({now['push_p99_ms']:.1f} ms / {then['push_p99_ms']:.0f} ms)",
        ]
    pages = report["pages"]
    lines += [
        "",
        f"| web page ({pages['items_listed']} items) | p50 (target <= 200 ms) |",
        "|---|---|",
        f"| `/` (first page, sorted) | {pages['index_p50_ms']:.0f} ms |",
        f"| `/items/{{id}}` with a {LONG_CHAIN}-node lineage and a {pages['item_curve_points']}-point curve "
        f"| {pages['item_50_node_lineage_p50_ms']:.0f} ms |",
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
