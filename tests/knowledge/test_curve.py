"""An item's learning curve: published bounded with the table (binned past 2,000 episodes), a hostile curve
refused at push and ignored on the page, and the item page's picture of it (an SVG polyline, one vertex per
stored point)."""

from __future__ import annotations

import io
import json
import re
import warnings
import zipfile

import numpy as np
import pytest

from kcf.errors import KcfError
from kcf.knowledge.curve import read_curve
from kcf.sim.qtable import FORMAT, VERSION, describe
from tests.knowledge.conftest import GRID, description, table_bytes


def curve_blob(kb, curve, meta=None, agent="hunter1", task="2v1", value=0.0) -> bytes:
    """A Q-table file holding ``curve`` as its ``curve`` member, ``meta`` as its metadata's ``meta``."""
    spaces = describe(kb.agent(agent), kb.task(task), GRID)
    metadata = json.dumps({"format": FORMAT, "version": VERSION, **spaces, "meta": meta or {}})
    stream = io.BytesIO()
    table = np.full(spaces["shape"], value, np.float32)
    np.savez(stream, q_table=table, metadata=np.array(metadata), curve=curve)
    return stream.getvalue()


def store_of(repo):
    from kcf.experiment.publish import RepositoryStore

    return RepositoryStore(repo)


def publish(repo, kb, steps) -> str:
    """Push a learned 'source run' of one hunter 1 through ``kcf run --repo``'s store; the item's id."""
    from kcf.config.rules import GameConfig, LearningConfig

    store = store_of(repo)
    run = {
        "seed": 5,
        "episodes": len(steps),
        "game": GameConfig.model_validate({"grid_size": GRID}).model_dump(mode="json"),
        "learning": LearningConfig().model_dump(mode="json"),
        "code": "c0de",
    }
    hunter, task = kb.agent("hunter1"), kb.task("2v1")
    table = np.zeros((task.n_states(GRID), hunter.n_actions), np.float32)
    store.put(
        "k" * 64, description=run, q_tables=[table], hunters=[hunter], task=task, grid_size=GRID, steps=steps
    )
    return store.items["k" * 64][0]


def test_a_long_run_is_stored_binned_to_at_most_2000_points(make_repo, kb):
    repo = make_repo()
    steps = np.arange(1, 4002, dtype=np.int64)  # 4,001 episodes: episode n took n steps
    item = publish(repo, kb, steps)
    curve = read_curve(repo.blobs.path(item))
    # bins of ceil(4001 / 2000) = 3 episodes: (3i+1 + 3i+2 + 3i+3) / 3 = 3i+2; the last holds 4000 and 4001
    assert curve is not None and (curve.episodes, curve.bin) == (4001, 3) and len(curve.steps) == 1334
    assert curve.steps[:3].tolist() == [2.0, 5.0, 8.0] and curve.steps[-2:].tolist() == [3998.0, 4000.5]
    assert curve.steps.tolist() == [3 * i + 2.0 for i in range(1333)] + [4000.5]
    assert curve.episodes_at()[:2].tolist() == [2.0, 5.0] and curve.episodes_at()[-1] == 4000.5
    table_only = 900 * 5 * 4  # hunter 1 in 2-vs-1 on 3x3: 900 states, 5 actions, float32
    assert repo.get(item).byte_size - table_only < 20 * 1024  # the curve and metadata: under 20 KiB
    assert repo.verify() == [] and repo.load(item).shape == (900, 5)  # the table reads as before


def test_a_short_run_is_stored_whole(make_repo, kb):
    repo = make_repo()
    item = publish(repo, kb, np.array([30, 12, 7], np.int64))
    curve = read_curve(repo.blobs.path(item))
    assert curve is not None and (curve.episodes, curve.bin) == (3, 1)
    assert curve.steps.tolist() == [30.0, 12.0, 7.0]


GOOD = {"curve": {"episodes": 3, "bin": 1}}


@pytest.mark.parametrize(
    ("curve", "meta", "match"),
    [
        (np.ones(2001), {"curve": {"episodes": 2001, "bin": 1}}, "curve: stored array claims 15.6 KiB"),
        (np.ones(3, np.int64), GOOD, "curve: stored array is int64"),
        (np.ones((3, 1)), GOOD, r"curve: stored array is float64\(3, 1\)"),
        (np.array([1.0, np.nan, 2.0]), GOOD, "not a finite step count"),
        (np.array([1.0, -4.0, 2.0]), GOOD, "not a finite step count"),
        (np.ones(3), {"curve": {"episodes": 30, "bin": 1}}, "the curve has 3 points; 30 episodes"),
        (np.ones(3), {"curve": {"episodes": 3, "bin": True}}, "whole numbers"),
        (np.ones(3), {}, r"does not describe the curve \(meta.curve\)"),
    ],
)
def test_a_hostile_curve_is_refused_at_push(make_repo, kb, curve, meta, match):
    repo = make_repo()
    with pytest.raises(KcfError, match=match) as refused:
        repo.put(curve_blob(kb, curve, meta), description("hunter1", "2v1"))
    assert str(refused.value).startswith("blob: curve: ") and repo.list() == []


def test_a_curve_claiming_a_billion_points_is_refused_before_reading(make_repo, kb):
    from numpy.lib import format as npy_format

    stream = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(curve_blob(kb, np.ones(3), GOOD))) as source:
        with zipfile.ZipFile(stream, "w") as archive:
            for name in ("q_table.npy", "metadata.npy"):
                archive.writestr(name, source.read(name))
            claim = io.BytesIO()  # an .npy header claiming 10^9 float64 (7.5 GiB), then 24 bytes of data
            header = {"descr": "<f8", "fortran_order": False, "shape": (10**9,)}
            npy_format.write_array_header_1_0(claim, header)
            archive.writestr("curve.npy", claim.getvalue() + np.ones(3).tobytes())
    with pytest.raises(KcfError, match="curve: stored array claims 7.5 GiB"):
        make_repo().put(stream.getvalue(), description("hunter1", "2v1"))


def test_verify_finds_a_bad_curve_that_hashes_to_its_id(make_repo, kb, monkeypatch):
    """An item pushed without the push-time curve check (its blob hashes to its id): verify names it."""
    import kcf.knowledge.blobs as blobs

    repo = make_repo()
    bad = curve_blob(kb, np.ones(3), {"curve": {"episodes": 9, "bin": 1}})
    with monkeypatch.context() as unchecked:
        unchecked.setattr(blobs, "read_curve", lambda path: None)
        item = repo.put(bad, description("hunter1", "2v1")).id
    good = publish(repo, kb, np.array([4, 3], np.int64))
    problems = repo.verify()
    assert len(problems) == 1 and problems[0].startswith(f"item {item}: ") and good not in problems[0]
    assert "the curve has 3 points; 9 episodes" in problems[0]


@pytest.fixture
def pages(make_repo, kb):
    """A repository's pages (no SPARQL): an item with a curve, an older one without, one altered on disk."""
    with warnings.catch_warnings():  # this starlette would rather have httpx2; httpx serves the same
        warnings.simplefilter("ignore")
        from starlette.testclient import TestClient

    from kcf.knowledge.pages import create_pages
    from kcf.knowledge.service import status_of

    repo = make_repo()
    with_curve = publish(repo, kb, np.array([40, 30, 20, 10, 9, 8], np.int64))
    altered = repo.put(curve_blob(kb, np.ones(3), GOOD, value=1.0), description("hunter1", "2v1", seed=2)).id
    bad = curve_blob(kb, np.ones(3), {"curve": {"episodes": 9, "bin": 1}}, value=1.0)
    repo.blobs.path(altered).write_bytes(bad)  # replaced on disk after its push: a curve that does not fit
    plain = repo.put(table_bytes(kb, "hunter1", "2v1", 2.0), description("hunter1", "2v1", seed=3)).id
    client = TestClient(create_pages(repo, lambda query: (None, "no queries"), status_of))
    return client, with_curve, altered, plain, repo


@pytest.mark.slow  # the pages app over a repository of three pushes (about 2 s)
def test_the_item_page_draws_the_curve_as_an_svg_polyline(pages):
    client, with_curve, _, _, _ = pages
    answer = client.get(f"/items/{with_curve}")
    assert answer.status_code == 200
    (svg,) = re.findall(r'<svg id="curve".*?</svg>', answer.text, re.S)
    (points,) = re.findall(r'<polyline class="curve" points="([^"]*)"', svg)
    vertices = [tuple(map(float, pair.split(","))) for pair in points.split()]
    assert len(vertices) == 6  # one per episode: six episodes, kept whole
    across = [x for x, _ in vertices]
    up = [y for _, y in vertices]
    assert across == sorted(across) and up == sorted(up)  # episodes left to right; fewer steps lower down
    assert 'role="img"' in svg and re.search(r"<title id=\"curve-title\">Learning curve of item", svg)
    assert ">episode</text>" in svg and ">steps to capture</text>" in svg
    assert "from 40.0 steps at first to 8.0 at the end" in svg
    alone = client.get(f"/items/{with_curve}/curve.svg")
    assert alone.status_code == 200 and alone.headers["content-type"].startswith("image/svg+xml")
    assert points in alone.text and alone.text.startswith("<svg")


@pytest.mark.slow  # the pages app over a repository of three pushes (about 2 s)
def test_an_item_without_a_curve_or_with_a_bad_one_says_so(pages):
    client, _, altered_id, plain, repo = pages
    answer = client.get(f"/items/{plain}")
    assert answer.status_code == 200 and "no recorded learning curve" in answer.text
    assert '<svg id="curve"' not in answer.text
    altered = client.get(f"/items/{altered_id}")
    assert altered.status_code == 200 and '<svg id="curve"' not in altered.text
    assert "its stored curve cannot be shown (curve: the curve has 3 points; 9 episodes" in altered.text
    assert str(repo.root) not in altered.text  # the message names no server path
    for item in (plain, altered_id):
        missing = client.get(f"/items/{item}/curve.svg")
        assert missing.status_code == 404 and "no recorded learning curve" in missing.text
