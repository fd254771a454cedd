"""A pushing process for the reliability tests: ``python -m tests.knowledge.pusher REPO FIRST COUNT [TOKEN]``
pushes COUNT distinct hunter 1 tables (entries FIRST, FIRST+1, ...) to REPO (a folder or a kcf serve URL),
printing each id as it is stored."""

from __future__ import annotations

import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    from platformdirs import user_cache_path

    from kcf.knowledge import Repository
    from kcf.knowledge.web import is_url
    from kcf.semantic.oitm import load_knowledge_base
    from tests.knowledge.conftest import description, table_bytes

    location, first, count = argv[0], int(argv[1]), int(argv[2])
    kb = load_knowledge_base(cache_dir=user_cache_path("kcf"))
    if is_url(location):
        repo = Repository.open(location, token=argv[3], kb=kb)
    else:
        repo = Repository.open(Path(location), kb=kb)
    print("ready", flush=True)
    for value in range(first, first + count):
        item = repo.put(
            table_bytes(kb, "hunter1", "2v1", float(value)), description("hunter1", "2v1", seed=value)
        )
        print(item.id, flush=True)
    repo.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
