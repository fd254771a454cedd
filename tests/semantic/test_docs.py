"""The examples of docs/ontology.md, executed as they are written: the add-a-robot recipe and the compiled
arrays of the state mapping.

The recipe's Turtle blocks (each opening with ``# append to ontologies/FILE``) are appended to a copy of the
shipped ontologies, which must then load, give the mappings the recipe states (written there by hand from the
classes: a jump 2 front and 1 right is a frontward and a rightward move), and pass ``kcf validate``.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from kcf.paths import PROJECT_ROOT
from kcf.semantic.oitm import KnowledgeBase, load_knowledge_base

RECIPE = PROJECT_ROOT / "docs" / "ontology.md"
BLOCK = re.compile(r"```turtle\n# append to ontologies/(\S+)\n(.*?)```", re.DOTALL)


COMBOS = re.compile(r"(\dv\d) -> (\dv\d)(?: \([^)]*\))? gives `(\[\[[-\d, \[\]]*\]\])`")


def recipe_blocks() -> list[tuple[str, str]]:
    """(file name, Turtle text) of every block of the recipe, in order."""
    return BLOCK.findall(RECIPE.read_text(encoding="utf-8"))


@pytest.fixture
def with_recipe(copy: Path) -> Path:
    for name, text in recipe_blocks():
        with (copy / name).open("a", encoding="utf-8") as stream:
            stream.write("\n" + text)
    return copy


def test_the_recipe_has_the_two_blocks_it_describes() -> None:
    assert [name for name, _ in recipe_blocks()] == ["actions.ttl", "agents.ttl"]
    assert "kcf:actionIndex 0 ;" in recipe_blocks()[0][1]  # the plain integers a user writes by hand


@pytest.mark.slow  # reasons over the edited copy
def test_the_recipe_gives_the_mappings_it_states(with_recipe: Path) -> None:
    kb: KnowledgeBase = load_knowledge_base(with_recipe)
    knight = kb.agent("hunter4")
    assert knight.displacements().tolist() == [[1, 2], [-1, 2], [1, -2], [-1, -2], [0, 0]]
    assert (knight.sight_metric, knight.sight_radius) == ("euclidean", 2)
    assert [(match.target, match.sources) for match in kb.resolve("hunter1", "hunter4").action_matches] == [
        ("hunter4_jump_front_right", ("hunter1_front", "hunter1_right")),
        ("hunter4_jump_front_left", ("hunter1_front", "hunter1_left")),
        ("hunter4_jump_back_right", ("hunter1_back", "hunter1_right")),
        ("hunter4_jump_back_left", ("hunter1_back", "hunter1_left")),
        ("hunter4_wait", ("hunter1_stop",)),
    ]
    front = kb.resolve("hunter4", "hunter1").action_matches[0]
    assert front.sources == ("hunter4_jump_front_right", "hunter4_jump_front_left")
    assert front.meet_classes == ("MoveFront",)


@pytest.mark.slow  # one validation (owlrl, SHACL, the checks)
def test_the_recipe_passes_validate(with_recipe: Path) -> None:
    from kcf.validate import validate

    report = validate([with_recipe], reasoner="owlrl", skip=("KCF-DL-PROFILE",))
    assert [f"{f.check} {f.element}: {f.message}" for f in report.findings if f.severity != "info"] == []


def test_the_compiled_arrays_examples_are_what_kcf_resolves(kb: KnowledgeBase) -> None:
    """docs/ontology.md "Compiled arrays": each "SOURCE -> TARGET gives `combos`" is what kcf resolves."""
    import json

    examples = COMBOS.findall(RECIPE.read_text(encoding="utf-8"))
    assert [(source, target) for source, target, _ in examples] == [("2v1", "3v1"), ("3v1", "2v1")]
    for source, target, combos in examples:
        mapping = kb.resolve("hunter1", "hunter1", source, target)
        assert mapping.state_combos.tolist() == json.loads(combos), (source, target)
