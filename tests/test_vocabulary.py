"""kcf.vocabulary is the one definition of the shared terms; the places that must agree with it do."""

from __future__ import annotations

import re
import typing

from kcf import vocabulary
from kcf.paths import QUERY_DIR


def test_the_query_prefixes_declare_the_same_namespaces():
    text = (QUERY_DIR / vocabulary.PREFIX_FILE).read_text(encoding="utf-8")
    declared = dict(re.findall(r"^PREFIX\s+(\w+):\s*<([^>]+)>", text, flags=re.MULTILINE))
    for prefix, namespace in vocabulary.NAMESPACES.items():
        assert declared.get(prefix) == namespace, prefix


def test_every_term_is_used_under_its_one_name():
    from kcf.config import rules
    from kcf.model import AgentType, StateSlot

    hints = typing.get_type_hints(AgentType)
    assert typing.get_args(hints["sight_metric"]) == vocabulary.SIGHT_METRICS
    assert typing.get_args(typing.get_type_hints(StateSlot)["kind"]) == vocabulary.SLOT_KINDS
    assert typing.get_args(rules.Sight.model_fields["metric"].annotation) == vocabulary.SIGHT_METRICS
    assert sorted(vocabulary.SIGHT_METRIC_CODES.values()) == list(range(len(vocabulary.SIGHT_METRICS)))


def test_the_reasoner_lists_are_parts_of_one_list():
    assert set(vocabulary.CLOSURE_REASONERS) <= set(vocabulary.REASONERS)
    assert set(vocabulary.CONSISTENCY_REASONERS) <= set(vocabulary.REASONERS)
    assert vocabulary.DEFAULT_REASONER in vocabulary.CLOSURE_REASONERS


def test_table_two_has_the_four_rows_and_metrics_of_the_paper():
    assert tuple(vocabulary.PAPER_TABLE_II) == vocabulary.PAPER_ROWS == tuple(vocabulary.PAPER_TITLES)
    for row in vocabulary.PAPER_TABLE_II.values():
        assert tuple(row) == vocabulary.PAPER_METRICS
    assert vocabulary.PAPER_TABLE_II["heterogeneous"]["JS"] == 3059.12  # Table II, as printed
