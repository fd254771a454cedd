"""The Python domain checks of ``kcf validate`` (:mod:`kcf.validate.domain`): the task slot layout is the
readers' rule (:func:`kcf.model.slot_layout_problem`), so a task ``kcf validate`` reports is one ``kcf
resolve`` refuses, in the same words."""

from __future__ import annotations

import pytest
from rdflib import Graph

from kcf.errors import OntologyError
from kcf.validate.domain import check_slots
from kcf.validate.sources import Locator
from tests import TEST_DATA

TASK = """@prefix kcf: <https://w3id.org/kcf/core#> . @prefix : <urn:x#> .
:task a kcf:Task ; kcf:taskName "2v1" ; kcf:hunterCount 2 ; kcf:preyCount 1 ; kcf:hasSlot :a, :b, :c .
:a kcf:slotIndex 0 ; kcf:slotKind "{first}" ; kcf:slotOrdinal 0 .
:b kcf:slotIndex 1 ; kcf:slotKind "{second}" ; kcf:slotOrdinal 0 .
:c kcf:slotIndex 2 ; kcf:slotKind "prey" ; kcf:slotOrdinal {prey_ordinal} .
"""


@pytest.mark.parametrize(
    ("first", "second", "prey_ordinal", "message"),
    [
        ("self", "hunter", 0, None),
        ("hunter", "self", 0, "urn:x#task slot 0 must be the self location (kind 'self')"),
        (
            "self",
            "hunter",
            1,
            "urn:x#task expects 1 prey slot(s) with ordinals 0..0 (2 hunters, 1 prey), found ordinals [1]",
        ),
    ],
    ids=["self-hunter-prey", "self-second", "prey-ordinal-1"],
)
def test_the_slot_layout_of_a_2v1_task(
    first: str, second: str, prey_ordinal: int, message: str | None
) -> None:
    graph = Graph().parse(
        data=TASK.format(first=first, second=second, prey_ordinal=prey_ordinal), format="turtle"
    )
    found = [finding.message for finding in check_slots(graph, Locator({}))]
    assert [text.split(" (kcf:slotKind")[0] for text in found] == ([message] if message else [])


@pytest.mark.slow  # the reader side reasons over the folder
def test_validate_and_the_reader_say_the_same_about_a_missing_slot() -> None:
    from kcf.semantic.oitm import load_knowledge_base
    from kcf.validate.loading import load_sources

    folder = TEST_DATA / "broken" / "incomplete-slots" / "ontologies"  # 3v1 lost its third-hunter slot
    sources = load_sources([folder])
    (finding,) = check_slots(sources.merged(), sources.locator())
    with pytest.raises(OntologyError) as refused:
        load_knowledge_base(folder)
    expected = "expects 2 hunter slot(s) with ordinals 0..1 (3 hunters, 1 prey), found ordinals [0]"
    assert (finding.element, refused.value.element) == ("st:task3v1", "task3v1")
    assert expected in finding.message and expected in refused.value.message
