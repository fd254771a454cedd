"""A pushing process for the reliability tests: ``python tests/knowledge/pusher.py REPO FIRST COUNT [TOKEN]``
pushes COUNT distinct hunter 1 tables (entries FIRST, FIRST+1, ...) to REPO (a folder or a kcf serve URL).

It prints ``ready`` once its repository is open, then waits for a line on its standard input (so that the
test starts every pusher's first push at the same moment), prints each id as it is stored, and at the end
``span START END``: the system's monotonic clock (shared by the processes) before the first push and after
the last. Run as a script, not as ``-m tests.knowledge.pusher``: the ``tests`` package imports pytest, and the
knowledge base comes from the session's cache (the test's ``warm_kb_cache``), so a pusher starts in about
half a second of CPU.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path


def main(argv: list[str]) -> int:
    from payloads import description, table_bytes  # this script's folder is first on sys.path
    from platformdirs import user_cache_path

    from kcf.knowledge import Repository
    from kcf.knowledge.web import is_url
    from kcf.semantic.oitm import load_knowledge_base

    location, first, count = argv[0], int(argv[1]), int(argv[2])
    kb = load_knowledge_base(cache_dir=user_cache_path("kcf"))
    if is_url(location):
        repo = Repository.open(location, token=argv[3], kb=kb)
    else:
        repo = Repository.open(Path(location), kb=kb)
    print("ready", flush=True)
    sys.stdin.readline()
    start = time.monotonic()
    for value in range(first, first + count):
        item = repo.put(
            table_bytes(kb, "hunter1", "2v1", float(value)), description("hunter1", "2v1", seed=value)
        )
        print(item.id, flush=True)
    print("span", start, time.monotonic(), flush=True)
    repo.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
