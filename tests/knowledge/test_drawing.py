"""The lineage of ``Repository.lineage`` and the item page: read in one query (``queries/lineage_steps.rq``),
it is the tree the descriptions say; and its picture has a box per item and an arrow per derivation."""

from __future__ import annotations

import pytest

from kcf.errors import KnowledgeError
from kcf.knowledge.drawing import lineage_drawing
from kcf.knowledge.item import Derivation
from kcf.knowledge.lineage import Lineage
from tests.knowledge.conftest import description
from tests.knowledge.website import step


@pytest.fixture
def diamond(make_repo, tables, kb):
    """hunter 3 in 3-vs-1 learned from two sources (hunter 1's and hunter 2's), hunter 3 in 2-vs-1 from it;
    two items name the same plan hash with other ends (a mapping hash is of index tables only)."""
    repo = make_repo()
    one = repo.put(tables("hunter1", "2v1", 1.0), description("hunter1", "2v1")).id
    two = repo.put(tables("hunter2", "2v1", 2.0), description("hunter2", "2v1")).id
    both = [
        step(kb, one, "hunter1", "hunter3", "2v1", "3v1"),
        step(kb, two, "hunter2", "hunter3", "2v1", "3v1"),
    ]
    middle = repo.put(tables("hunter3", "3v1", 3.0), description("hunter3", "3v1", derived_from=both)).id
    shared = {**step(kb, middle, "hunter3", "hunter3", "3v1", "2v1"), "mapping": both[0]["mapping"]}
    last = repo.put(tables("hunter3", "2v1", 4.0), description("hunter3", "2v1", derived_from=[shared])).id
    return repo, one, two, middle, last


def test_the_one_query_lineage_is_the_tree_of_the_descriptions(diamond, kb):
    # Repository.lineage (and so /items/{id}/lineage and the item page) reads every step in one query; the
    # tree is what the descriptions say, written out by hand: last <- middle <- (one, two), three levels.
    repo, one, two, middle, last = diamond
    summary = {s.id: s for s in repo.list()}
    from_one, from_two = (
        Derivation(**step(kb, source, agent, "hunter3", "2v1", "3v1"))
        for source, agent in ((one, "hunter1"), (two, "hunter2"))
    )
    shared = Derivation(middle, from_one.mapping, "hunter3", "hunter3", "3v1", "2v1")
    sources = sorted(
        [(from_one, Lineage(summary[one])), (from_two, Lineage(summary[two]))], key=lambda pair: pair[0].item
    )
    expected_middle = Lineage(summary[middle], tuple(sources))
    assert repo.lineage(last) == Lineage(summary[last], ((shared, expected_middle),))
    assert repo.lineage(middle) == expected_middle and repo.lineage(one) == Lineage(summary[one])
    assert repo.lineage(last, depth=1) == Lineage(summary[last], ((shared, Lineage(summary[middle])),))


def test_a_lineage_over_the_node_limit_is_refused(diamond):
    from kcf.knowledge.lineage import tree

    repo, _, _, _, last = diamond
    by_id = {summary.id: summary for summary in repo.list()}
    with pytest.raises(KnowledgeError, match="too large"):
        tree(last, by_id, {}, max_nodes=0)


def test_the_picture_has_a_box_per_item_and_an_arrow_per_derivation(diamond):
    repo, one, two, middle, last = diamond
    lineage = repo.lineage(middle)
    child = (repo.list(agent="hunter3", task="2v1")[0], repo.get(last).description.derived_from[0])
    drawing = lineage_drawing(lineage, [child], lambda derivation: "Move, MoveRight")
    assert sorted(box.item_id for box in drawing.boxes) == sorted([one, two, middle, last])
    assert {(arrow.source, arrow.target) for arrow in drawing.arrows} == {
        (one, middle),
        (two, middle),
        (middle, last),
    }
    place = {box.item_id: box for box in drawing.boxes}
    assert place[one].x == place[two].x < place[middle].x < place[last].x  # knowledge flows left to right
    assert all(
        0 <= box.x and box.x + 180 <= drawing.width and box.y + 58 <= drawing.height for box in drawing.boxes
    )
    labels = [arrow.lines for arrow in drawing.arrows if arrow.source == two]
    assert labels[0][1] == "hunter2 → hunter3, 2v1 → 3v1" and labels[0][2] == "meets: Move, MoveRight"
    assert [box.current for box in drawing.boxes].count(True) == 1 and place[middle].current
