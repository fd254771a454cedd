"""Knowledge repository fixtures: Q-tables of the shipped agent types written by kcf's own writer,
repositories in fresh folders on the session's knowledge base, and that base in the session's knowledge-base
cache (``warm_kb_cache``) for the processes the tests start."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tests.knowledge.payloads import GRID, description, table_bytes

__all__ = ["GRID", "description", "table_bytes", "table_with_curve"]

SERVER_TOKEN = "a-test-token-0123456789"
"""The bearer token of the session's API server (:func:`api_server`)."""
SERVER_UPLOAD_LIMIT = 200_000
"""Its upload limit (``--max-upload``), in bytes."""


def table_with_curve(
    kb: Any, agent: str, task: str, steps: Any, value: float = 0.0, grid: int = GRID
) -> bytes:
    """A table as ``kcf run --repo`` publishes it: with the learning curve of ``steps`` per episode."""
    from kcf.experiment.publish import table_blob

    agent_type, task_spec = kb.agent(agent), kb.task(task)
    table = np.full((task_spec.n_states(grid), agent_type.n_actions), value, np.float32)
    return table_blob(table, agent_type, task_spec, grid, np.asarray(steps, np.int64))


@pytest.fixture
def make_repo(tmp_path: Path, kb: Any) -> Callable[..., Any]:
    """Repositories in fresh folders (closed after the test)."""
    from kcf.knowledge import Repository

    opened = []

    def make(name: str = "repo", **options: Any) -> Any:
        repo = Repository(tmp_path / name, kb=kb, **options)
        opened.append(repo)
        return repo

    yield make
    for repo in opened:
        repo.close()


@pytest.fixture
def tables(kb: Any) -> Callable[..., bytes]:
    return lambda agent, task, value=0.0, grid=GRID: table_bytes(kb, agent, task, value, grid)


@pytest.fixture(scope="session")
def warm_kb_cache(kb: Any) -> Path:
    """The session's knowledge base written to the knowledge-base cache of the session (``XDG_CACHE_HOME``,
    which the processes started by the tests inherit), unless an entry is there: every ``kcf serve`` and
    pusher then reads it (tens of milliseconds) instead of reasoning afresh (a second or more each, several at
    once when four pushers start together). Returns the cache folder."""
    from platformdirs import user_cache_path

    from kcf.semantic.cache import cache_key, entry_of, entry_path, write_entry

    cache_dir = user_cache_path("kcf")
    key = cache_key(Path(kb.directory), kb.reasoner)
    if key and not entry_path(cache_dir, key).is_file():
        write_entry(cache_dir, key, entry_of(kb))
    return cache_dir


@pytest.fixture(scope="session")
def served_site(tmp_path_factory: pytest.TempPathFactory, kb: Any, warm_kb_cache: Path) -> Iterator[Any]:
    """The small site of :mod:`tests.knowledge.website` behind one ``kcf serve --runs`` for the session:
    test_pages and test_browser only read it, so they share the server (its start costs over a second)."""
    from tests.knowledge.website import site

    with site(tmp_path_factory.mktemp("site"), kb) as running:
        yield running


@pytest.fixture(scope="session")
def api_server(tmp_path_factory: pytest.TempPathFactory, warm_kb_cache: Path) -> Iterator[str]:
    """One ``kcf serve`` with :data:`SERVER_TOKEN` and :data:`SERVER_UPLOAD_LIMIT` for test_service and
    test_fuzz (its URL): their tests compare what they find before and after, or look for no 5xx, so they
    can share it (its start costs over a second of CPU)."""
    from tests.knowledge.servers import kcf_serve

    folder = tmp_path_factory.mktemp("served")
    (folder / "token").write_text(SERVER_TOKEN + "\n")
    token, limit = ("--token-file", str(folder / "token")), ("--max-upload", str(SERVER_UPLOAD_LIMIT))
    with kcf_serve(folder / "repo", folder / "server.log", *token, *limit) as url:
        yield url
