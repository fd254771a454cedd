"""χ_A / χ_S resolution (kcf.semantic.oitm) on the shipped ontologies and on edited copies.

The expected tables are in tests/data/oitm/*.json, written by hand from the paper (Table I, Fig. 7, 8) and the
ontology's meaning; every file found there is a test case, for both reasoners.
"""

from __future__ import annotations

import json
import shutil
from itertools import product
from pathlib import Path

import numpy as np
import pytest
from rdflib import Graph, Literal, Namespace, URIRef
from rdflib.namespace import OWL, RDF, RDFS

from kcf.errors import UnknownNameError
from kcf.paths import ONTOLOGY_DIR
from kcf.semantic.oitm import KnowledgeBase, load_knowledge_base, mapping_as_dict
from tests import TEST_DATA

GOLDEN = sorted((TEST_DATA / "oitm").glob("*.json"))
KCF = Namespace("https://w3id.org/kcf/core#")
NON_NEGATIVE = URIRef("http://www.w3.org/2001/XMLSchema#nonNegativeInteger")
ACT = Namespace("https://w3id.org/kcf/actions#")
AGT = Namespace("https://w3id.org/kcf/agents#")


def fresh(kb: KnowledgeBase) -> KnowledgeBase:
    """A knowledge base over the same closed graph, with nothing resolved yet."""
    parts = (kb.agent_types, kb.tasks, kb.action_hierarchy, kb.state_hierarchy)
    return KnowledgeBase(kb.ontologies, kb.graph, kb.reasoner, *parts)


@pytest.fixture(scope="module")
def owlrl_kb(kb: KnowledgeBase) -> KnowledgeBase:
    """The session's owlrl closure: every mapping was resolved when it was made, by the unbound all-pairs
    queries (one query each: keeps this module fast)."""
    return kb


@pytest.fixture(scope="module")
def hermit_kb(hermit_kb: KnowledgeBase) -> KnowledgeBase:
    """The session's HermiT closure, every mapping resolved by the all-pairs queries as in owlrl_kb."""
    resolved = fresh(hermit_kb)
    resolved.resolve_all()
    return resolved


@pytest.fixture(params=["owlrl", pytest.param("hermit", marks=pytest.mark.slow)])
def reasoned_kb(request: pytest.FixtureRequest) -> KnowledgeBase:
    return request.getfixturevalue(f"{request.param}_kb")


def test_golden_cases_cover_every_direction_of_table_one() -> None:
    directions = {
        (case["source"], case["target"], case["source_task"], case["target_task"])
        for case in map(json.loads, map(Path.read_text, GOLDEN))
    }
    table_one = {
        ("hunter1", "hunter1", "2v1", "2v1"),
        ("hunter2", "hunter2", "2v1", "2v1"),  # self-transfer
        ("hunter1", "hunter2", "2v1", "2v1"),
        ("hunter2", "hunter3", "2v1", "2v1"),  # different action space
        ("hunter1", "hunter1", "2v1", "3v1"),
        ("hunter2", "hunter2", "2v1", "3v1"),  # different state space
        ("hunter2", "hunter1", "2v1", "3v1"),
        ("hunter1", "hunter2", "2v1", "3v1"),  # heterogeneous
        ("hunter1", "hunter3", "2v1", "3v1"),
    }
    assert table_one <= directions


@pytest.mark.parametrize("case_file", GOLDEN, ids=[path.stem for path in GOLDEN])
def test_mapping_matches_the_hand_written_table(reasoned_kb: KnowledgeBase, case_file: Path) -> None:
    case = json.loads(case_file.read_text())
    mapping = reasoned_kb.resolve(case["source"], case["target"], case["source_task"], case["target_task"])
    for matches, expected in (
        (mapping.action_matches, case["actions"]),
        (mapping.slot_matches, case["slots"]),
    ):
        assert [match.target for match in matches] == list(expected)  # every target element, in index order
        for match in matches:
            want = expected[match.target]
            assert list(match.sources) == want["sources"], match.target
            assert set(match.meet_classes) == set(want["met_at"]), match.target
            assert match.level == want["level"], match.target
            assert match.weights == pytest.approx([1 / len(want["sources"])] * len(want["sources"]))
    assert mapping.state_combos.tolist() == case["state_combos"]
    assert mapping.state_weights.tolist() == pytest.approx(
        [1 / len(case["state_combos"])] * len(case["state_combos"])
    )
    assert mapping.warnings == ()


def test_compiled_action_arrays_hunter1_to_hunter2(owlrl_kb: KnowledgeBase) -> None:
    mapping = owlrl_kb.resolve("hunter1", "hunter2", "2v1", "2v1")
    # hunter1: 0 front, 1 back, 2 right, 3 left, 4 stop; hunter2 rows: upper_right, lower_right, lower_left,
    # upper_left, stop
    assert mapping.action_sources.tolist() == [[0, 2], [1, 2], [1, 3], [0, 3], [4, -1]]
    assert mapping.action_weights.tolist() == [[0.5, 0.5]] * 4 + [[1.0, 0.0]]
    assert mapping.action_sources.dtype == np.int32 and mapping.state_combos.dtype == np.int32
    assert mapping.n_target_actions == 5 and mapping.n_source_slots == 3


@pytest.mark.slow  # HermiT
def test_both_reasoners_give_the_same_mapping_for_every_pair(
    owlrl_kb: KnowledgeBase, hermit_kb: KnowledgeBase
) -> None:
    agents, tasks = sorted(owlrl_kb.agent_types), sorted(owlrl_kb.tasks)
    assert agents == sorted(hermit_kb.agent_types) == ["hunter1", "hunter2", "hunter3", "prey"]
    assert owlrl_kb.agent_types == hermit_kb.agent_types and owlrl_kb.tasks == hermit_kb.tasks
    rl_all, dl_all = owlrl_kb.resolve_all(), hermit_kb.resolve_all()
    assert set(rl_all) == set(dl_all) == set(product(agents, agents, tasks, tasks))
    for key, mapping in rl_all.items():
        assert mapping_as_dict(mapping) == mapping_as_dict(dl_all[key]), key


@pytest.mark.slow  # two pairs asked of rdflib by bound queries
def test_a_bound_rdflib_query_gives_the_pairs_rows_of_the_unbound_oxigraph_query(kb: KnowledgeBase) -> None:
    # a base's pairs come from the unbound queries on Oxigraph; rdflib with initBindings, one pair at a time,
    # is the other way to ask (still used for a pair outside the base): both give the same rows
    from kcf.semantic.cache import mapping_rows
    from kcf.semantic.sparql import rows

    unbound = mapping_rows(kb.graph)
    cases = [
        ("action_mapping", "sourceAgent", "targetAgent", kb.agent("hunter2").iri, kb.agent("hunter3").iri),
        ("state_mapping", "sourceTask", "targetTask", kb.task("3v1").iri, kb.task("2v1").iri),
    ]
    for query, source_key, target_key, source, target in cases:
        bound = rows(kb.graph, query, {source_key: URIRef(source), target_key: URIRef(target)})
        by_rdflib = {tuple(sorted((k, v if v is None else str(v)) for k, v in row.items())) for row in bound}
        by_oxigraph = {
            tuple(sorted(row.items()))
            for row in unbound[query]
            if (row[source_key], row[target_key]) == (source, target)
        }
        assert by_rdflib == by_oxigraph and by_rdflib, query


def test_without_reasoning_the_diagonal_moves_find_no_counterpart(none_kb: KnowledgeBase) -> None:
    mapping = none_kb.resolve("hunter1", "hunter2")
    diagonals = [match for match in mapping.action_matches if match.target != "hunter2_stop"]
    assert all(match.sources == () and match.level is None for match in diagonals)
    assert mapping.action_sources[:4].tolist() == [[-1]] * 4 and mapping.action_sources[4].tolist() == [4]
    assert len(mapping.warnings) == 4 and "hunter2_upper_right" in mapping.warnings[0]
    # hunter 3's long front move meets hunter 2's forward diagonals at act:MoveFront only through the inferred
    # hierarchy; without it, the one hunter 2 action left in the hierarchy (stop) is its only match, at the
    # top class
    long_front = none_kb.resolve("hunter2", "hunter3").action_matches[0]
    assert (long_front.sources, long_front.meet_classes, long_front.level) == (
        ("hunter2_stop",),
        ("Action",),
        1,
    )
    assert any(
        "only at the top class" in warning for warning in none_kb.resolve("hunter2", "hunter3").warnings
    )


def test_agent_types_carry_what_the_simulator_needs(owlrl_kb: KnowledgeBase) -> None:
    hunter3 = owlrl_kb.agent("hunter3")
    assert hunter3.role == "hunter" and (hunter3.sight_metric, hunter3.sight_radius) == ("chebyshev", 4)
    assert hunter3.displacements().tolist() == [[0, 2], [2, 0], [1, -1], [-1, -1], [-2, 0], [0, 0]]
    assert owlrl_kb.agent("hunter1").sight_metric == "manhattan" and owlrl_kb.agent("prey").role == "prey"
    upper_right = owlrl_kb.agent("hunter2").action("hunter2_upper_right")
    assert upper_right.classes[0] == str(ACT.MoveFrontRight)  # most specific first
    assert {str(ACT.MoveFront), str(ACT.MoveRight), str(ACT.Move), str(KCF.Action)} <= set(
        upper_right.classes
    )
    three = owlrl_kb.task("3v1")
    assert (three.n_hunters, three.n_prey) == (3, 1)
    assert [(slot.kind, slot.ordinal) for slot in three.slots] == [
        ("self", 0),
        ("hunter", 0),
        ("hunter", 1),
        ("prey", 0),
    ]


@pytest.mark.slow  # HermiT
def test_levels_follow_the_longest_chain(owlrl_kb: KnowledgeBase, hermit_kb: KnowledgeBase) -> None:
    for kb in (owlrl_kb, hermit_kb):
        levels = kb.action_hierarchy
        assert [
            levels.level(str(iri)) for iri in (KCF.Action, ACT.Move, ACT.MoveRight, ACT.MoveFrontRight)
        ] == [1, 2, 3, 4]
        assert levels.level(str(OWL.Thing)) is None and levels.level(str(OWL.Nothing)) is None


def test_reverse_state_mapping_3v1_source_to_2v1_target(owlrl_kb: KnowledgeBase) -> None:
    mapping = owlrl_kb.resolve("hunter1", "hunter1", "3v1", "2v1")
    second = mapping.slot_matches[1]
    assert second.sources == ("s3v1_second_hunter", "s3v1_third_hunter")
    # the one other hunter is seen as the source's second or third hunter; the other source slot is unseen
    assert mapping.state_combos.tolist() == [[0, 1, -1, 2], [0, -1, 1, 2]]


@pytest.mark.parametrize(
    ("call", "known"),
    [
        (lambda kb: kb.agent("hunter9"), ["hunter1", "hunter2", "hunter3", "prey"]),
        (lambda kb: kb.task("4v1"), ["2v1", "3v1"]),
        (lambda kb: kb.resolve("hunter1", "robot", "2v1", "2v1"), ["hunter1", "hunter2", "hunter3", "prey"]),
        (lambda kb: kb.resolve("hunter1", "hunter2", "2v1", "5v5"), ["2v1", "3v1"]),
    ],
)
def test_unknown_names_list_the_known_ones(owlrl_kb: KnowledgeBase, call, known: list[str]) -> None:
    with pytest.raises(UnknownNameError) as caught:
        call(owlrl_kb)
    assert caught.value.known == known
    assert all(name in str(caught.value) for name in known)


# ---- editing the ontology, as a Protégé user would --------------------------------------------------


def _copy_ontologies(tmp_path: Path) -> Path:
    target = tmp_path / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, target)
    return target


def _edit(path: Path, triples: list[tuple]) -> None:
    graph = Graph().parse(path, format="turtle")
    for triple in triples:
        graph.add(triple)
    graph.serialize(path, format="turtle")


def _individual(iri: URIRef, label: str, *types: URIRef) -> list[tuple]:
    return [
        (iri, RDF.type, OWL.NamedIndividual),
        *((iri, RDF.type, cls) for cls in types),
        (iri, RDFS.label, Literal(label, lang="en")),
        (iri, RDFS.comment, Literal(label + ".", lang="en")),
    ]


def _action(name: str, index: int, dx: int, dy: int, *types: URIRef) -> list[tuple]:
    iri = ACT[name]
    return [
        *_individual(iri, name.replace("_", " "), *types),
        (iri, KCF.actionIndex, Literal(index, datatype=NON_NEGATIVE)),
        (iri, KCF.dx, Literal(dx)),
        (iri, KCF.dy, Literal(dy)),
    ]


def _agent(name: str, actions: list[str], *, metric: str = "euclidean", radius: int = 2) -> list[tuple]:
    iri = AGT[name]
    return [
        *_individual(iri, name, KCF.HunterType),
        (iri, KCF.agentName, Literal(name)),
        (iri, KCF.sightMetric, Literal(metric)),
        (iri, KCF.sightRadius, Literal(radius, datatype=NON_NEGATIVE)),
        *((iri, KCF.hasAction, ACT[action]) for action in actions),
    ]


def add_knight(directory: Path) -> None:
    """A knight-like hunter 4: four L-shaped jumps (a new class act:KnightMove under act:Move) and a wait."""
    knight = ACT.KnightMove
    _edit(
        directory / "actions.ttl",
        [
            (knight, RDF.type, OWL.Class),
            (knight, RDFS.subClassOf, ACT.Move),
            (knight, RDFS.label, Literal("knight move", lang="en")),
            (knight, RDFS.comment, Literal("An L-shaped jump over other cells.", lang="en")),
            *_action("hunter4_jump_front_right", 0, 1, 2, ACT.MoveFrontRight, knight),
            *_action("hunter4_jump_front_left", 1, -1, 2, ACT.MoveFrontLeft, knight),
            *_action("hunter4_jump_back_right", 2, 1, -2, ACT.MoveBackRight, knight),
            *_action("hunter4_jump_back_left", 3, -1, -2, ACT.MoveBackLeft, knight),
            *_action("hunter4_wait", 4, 0, 0, ACT.Stay),
        ],
    )
    _edit(
        directory / "agents.ttl",
        _agent(
            "hunter4",
            [
                "hunter4_jump_front_right",
                "hunter4_jump_front_left",
                "hunter4_jump_back_right",
                "hunter4_jump_back_left",
                "hunter4_wait",
            ],
        ),
    )


@pytest.mark.slow  # reasons over an edited copy of the ontologies
@pytest.mark.parametrize("reasoner", ["owlrl", "hermit"])
def test_adding_a_robot_type_is_an_ontology_edit(tmp_path: Path, reasoner: str) -> None:
    directory = _copy_ontologies(tmp_path)
    add_knight(directory)
    kb = load_knowledge_base(directory, reasoner)
    knight = kb.agent("hunter4")
    assert knight.displacements().tolist() == [[1, 2], [-1, 2], [1, -2], [-1, -2], [0, 0]]
    assert (knight.sight_metric, knight.sight_radius) == ("euclidean", 2)
    to_knight = kb.resolve("hunter1", "hunter4")
    assert [(match.target, match.sources) for match in to_knight.action_matches] == [
        ("hunter4_jump_front_right", ("hunter1_front", "hunter1_right")),
        ("hunter4_jump_front_left", ("hunter1_front", "hunter1_left")),
        ("hunter4_jump_back_right", ("hunter1_back", "hunter1_right")),
        ("hunter4_jump_back_left", ("hunter1_back", "hunter1_left")),
        ("hunter4_wait", ("hunter1_stop",)),
    ]
    from_knight = kb.resolve("hunter4", "hunter1")
    # hunter 1's front meets the two forward jumps at act:MoveFront (level 3); the shared act:KnightMove does
    # not pull in the backward jumps
    assert from_knight.action_matches[0].sources == ("hunter4_jump_front_right", "hunter4_jump_front_left")
    assert from_knight.action_matches[0].meet_classes == ("MoveFront",)
    assert from_knight.action_matches[4].sources == ("hunter4_wait",)
    assert from_knight.warnings == ()


@pytest.mark.slow  # reasons over an edited copy of the ontologies
def test_no_common_class_is_a_warning_and_a_row_without_transfer(tmp_path: Path) -> None:
    directory = _copy_ontologies(tmp_path)
    teleport = ACT.Teleport  # a class the designer did not place under kcf:Action
    _edit(
        directory / "actions.ttl",
        [
            (teleport, RDF.type, OWL.Class),
            (teleport, RDFS.label, Literal("teleport")),
            (teleport, RDFS.comment, Literal("Not an action class.")),
            *_action("hunter5_teleport", 0, 3, 3, teleport),
            *_action("hunter5_stop", 1, 0, 0, ACT.Stay),
        ],
    )
    _edit(directory / "agents.ttl", _agent("hunter5", ["hunter5_teleport", "hunter5_stop"]))
    mapping = load_knowledge_base(directory).resolve("hunter1", "hunter5")
    assert mapping.action_matches[0].sources == () and mapping.action_matches[0].level is None
    assert mapping.action_sources.tolist() == [[-1], [4]]
    assert mapping.action_weights.tolist() == [[0.0], [1.0]]
    assert len(mapping.warnings) == 1
    assert "hunter5_teleport" in mapping.warnings[0] and "no knowledge is transferred" in mapping.warnings[0]


@pytest.mark.slow  # HermiT
def test_a_named_equivalent_class_counts_with_both_reasoners(tmp_path: Path) -> None:
    directory = _copy_ontologies(tmp_path)
    advance = ACT.Advance  # a synonym of act:MoveFront, declared equivalent
    _edit(
        directory / "actions.ttl",
        [
            (advance, RDF.type, OWL.Class),
            (advance, OWL.equivalentClass, ACT.MoveFront),
            (advance, RDFS.label, Literal("advance")),
            (advance, RDFS.comment, Literal("Same as move front.")),
            *_action("hunter6_advance", 0, 0, 3, advance),
            *_action("hunter6_rest", 1, 0, 0, ACT.Stay),
        ],
    )
    _edit(directory / "agents.ttl", _agent("hunter6", ["hunter6_advance", "hunter6_rest"]))
    results = []
    for reasoner in ("owlrl", "hermit"):
        mapping = load_knowledge_base(directory, reasoner).resolve("hunter1", "hunter6")
        results.append(mapping_as_dict(mapping))
        assert mapping.action_matches[0].sources == ("hunter1_front",), reasoner
        assert set(mapping.action_matches[0].meet_classes) == {"Advance", "MoveFront"}, reasoner
        assert mapping.action_matches[0].level == 3, reasoner
    assert results[0] == results[1]
