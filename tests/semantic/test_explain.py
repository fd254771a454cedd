"""kcf.semantic.explain: the classes, axiom chains and meeting classes behind one element of a mapping."""

from __future__ import annotations

from typing import Any

import pytest
from rdflib import Graph

from kcf.errors import MappingError, UnknownNameError
from kcf.semantic.explain import Explanation, _Reasons, explain_action, explain_slot
from kcf.semantic.hierarchy import ClassHierarchy

ACTIONS = "https://w3id.org/kcf/actions#"
CORE = "https://w3id.org/kcf/core#"


def classes_of(why: Explanation) -> dict[str, Any]:
    return {reason.name: reason for reason in why.target_element.classes}


def candidate(why: Explanation, name: str) -> Any:
    return next(item for item in why.candidates if item.element.name == name)


def test_long_right_meets_hunter1_right_at_move_right(kb: Any) -> None:
    why = explain_action(kb, "hunter1", "hunter3", "long_right")
    assert (why.kind, why.source, why.target) == ("action", "hunter1", "hunter3")
    assert (why.target_element.name, why.sources, why.meet_classes, why.level) == (
        "hunter3_long_right",
        ("hunter1_right",),
        ("MoveRight",),
        3,
    )
    classes = classes_of(why)
    assert classes["MoveRight"].asserted and not classes["Move"].asserted
    assert classes["Action"].chain == (
        "hunter3_long_right a MoveRight (asserted)",
        "MoveRight ⊑ Move (subClassOf)",
        "Move ⊑ Action (subClassOf)",
    )
    right, front = candidate(why, "hunter1_right"), candidate(why, "hunter1_front")
    assert (right.chosen, right.best_common, right.level) == (True, ("MoveRight",), 3)
    assert (front.chosen, front.best_common, front.level) == (False, ("Move",), 2)
    assert why.unshared == ()  # MoveRight is its most specific class: nothing below it to share


def test_lower_right_names_the_diagonal_class_hunter1_lacks(kb: Any) -> None:
    why = explain_action(kb, "hunter1", "hunter3", "hunter3_lower_right")
    assert why.meet_classes == ("MoveBack", "MoveRight")
    assert why.sources == ("hunter1_back", "hunter1_right")
    assert [(reason.name, reason.level, reason.asserted) for reason in why.unshared] == [
        ("MoveBackRight", 4, True)
    ]
    # the diagonal class is defined as an intersection: that definition places the action under MoveBack
    assert classes_of(why)["MoveBack"].chain == (
        "hunter3_lower_right a MoveBackRight (asserted)",
        "MoveBackRight ≡ MoveBack ⊓ MoveRight (definition), so MoveBackRight ⊑ MoveBack",
    )


@pytest.mark.parametrize("source", ["hunter1", "hunter2", "hunter3", "prey"])
@pytest.mark.parametrize("target", ["hunter1", "hunter2", "hunter3"])
def test_chosen_sources_are_exactly_the_most_specific_candidates(kb: Any, source: str, target: str) -> None:
    for action in kb.agent(target).actions:
        why = explain_action(kb, source, target, action.name)
        if action.name in why.meet_classes:  # self-transfer: the action meets itself
            assert why.sources == (action.name,)
            continue
        for item in why.candidates:
            if item.chosen:
                assert item.level == why.level and set(item.best_common) <= set(why.meet_classes)
            else:
                assert item.level is None or why.level is None or item.level < why.level, (action.name, item)
        assert all(reason.level > (why.level or 0) for reason in why.unshared)


def test_self_transfer_meets_the_action_itself(kb: Any) -> None:
    why = explain_action(kb, "hunter2", "hunter2", "upper_right")
    assert why.meet_classes == ("hunter2_upper_right",) and why.unshared == ()
    assert candidate(why, "hunter2_upper_right").chosen
    assert candidate(why, "hunter2_lower_right").best_common == ("MoveRight",)


def test_third_hunter_slot_meets_the_second_hunter(kb: Any) -> None:
    why = explain_slot(kb, "2v1", "3v1", "third_hunter")
    assert (why.kind, why.sources, why.meet_classes) == (
        "slot",
        ("s2v1_second_hunter",),
        ("CooperativeAgentCoordinates",),
    )
    assert candidate(why, "s2v1_prey").best_common == ("OtherAgentCoordinates",)
    assert classes_of(why)["OtherAgentCoordinates"].chain[-1] == (
        "CooperativeAgentCoordinates ⊑ OtherAgentCoordinates (subClassOf)"
    )


def test_unknown_names_give_the_near_ones(kb: Any) -> None:
    with pytest.raises(
        MappingError, match=r"hunter3 has no action 'long_rigth'; did you mean hunter3_long_right"
    ):
        explain_action(kb, "hunter1", "hunter3", "long_rigth")
    with pytest.raises(UnknownNameError, match="did you mean hunter1") as caught:
        explain_action(kb, "huntr1", "hunter3", "long_right")
    assert caught.value.hint is None
    with pytest.raises(MappingError, match="did you mean s3v1_third_hunter"):
        explain_slot(kb, "2v1", "3v1", "thrd_hunter")


def test_a_type_inferred_from_an_intersection_names_the_definition() -> None:
    graph = Graph().parse(
        format="turtle",
        data=f"""
        @prefix act: <{ACTIONS}> . @prefix kcf: <{CORE}> .
        @prefix owl: <http://www.w3.org/2002/07/owl#> .
        @prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
        act:MoveFront rdfs:subClassOf kcf:Action . act:MoveRight rdfs:subClassOf kcf:Action .
        act:MoveFrontRight owl:equivalentClass [ owl:intersectionOf ( act:MoveFront act:MoveRight ) ] .
        act:jump a act:MoveFront, act:MoveRight .
        """,
    )
    pairs = [
        (ACTIONS + "MoveFront", CORE + "Action"),
        (ACTIONS + "MoveRight", CORE + "Action"),
        (ACTIONS + "MoveFrontRight", ACTIONS + "MoveFront"),
        (ACTIONS + "MoveFrontRight", ACTIONS + "MoveRight"),
    ]
    hierarchy = ClassHierarchy.from_pairs(CORE + "Action", pairs)
    classes = (
        ACTIONS + "MoveFrontRight",
        ACTIONS + "MoveFront",
        ACTIONS + "MoveRight",
        ACTIONS + "Unexplained",
    )
    reasons = {
        reason.name: reason
        for reason in _Reasons(graph, hierarchy).of((ACTIONS + "jump", "jump", classes)).classes
    }
    assert not reasons["MoveFrontRight"].asserted
    assert reasons["MoveFrontRight"].chain == (
        "jump a MoveFront (asserted)",
        "jump a MoveRight (asserted)",
        "MoveFrontRight ≡ MoveFront ⊓ MoveRight (definition): jump is in each, so it is a MoveFrontRight",
    )
    assert reasons["Unexplained"].chain[0].startswith("inferred by the reasoner")
