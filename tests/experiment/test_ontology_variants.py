"""The ontology designs shipped for ``kcf evaluate`` (experiments/ontology_variants/): complete folders that
differ from the shipped ontologies in actions.ttl only, pass ``kcf validate``, and change the mapping entries
their README names (expected sources written by hand from the class hierarchies)."""

from __future__ import annotations

import pytest

from kcf.paths import EXPERIMENT_DIR, ONTOLOGY_DIR
from kcf.validate.loading import collect_files
from tests import NEEDS_OWL_API

VARIANTS = EXPERIMENT_DIR / "ontology_variants"
NAMES = ("flat", "extra_level")


@pytest.mark.parametrize("name", NAMES)
def test_a_variant_is_the_shipped_folder_with_another_actions_file(name: str):
    folder = VARIANTS / name
    shipped = sorted(path.name for path in ONTOLOGY_DIR.iterdir() if path.is_file())
    assert sorted(path.name for path in folder.iterdir() if path.suffix != ".md") == shipped
    for file in shipped:
        same = (folder / file).read_bytes() == (ONTOLOGY_DIR / file).read_bytes()
        assert same == (file != "actions.ttl"), file
    assert f"experiments/ontology_variants/{name}/README.md" in (folder / "actions.ttl").read_text()
    assert (folder / "README.md").is_file()


def test_validating_the_experiments_folder_leaves_the_variants_to_their_own_run():
    """Each variant declares the shipped ontology IRIs again: walking experiments/ must not read them (two
    files declaring one IRI is a KCF-IMPORT error), naming a variant folder reads all of it."""
    assert not [path for path in collect_files([EXPERIMENT_DIR]) if path.suffix == ".ttl"]
    assert len([path for path in collect_files([VARIANTS / "flat"]) if path.suffix == ".ttl"]) == 6


# hand-written from the hierarchies: the flat variant has no diagonal classes, so hunter 3's lower right
# meets hunter 2's moves at act:MoveBack or act:MoveRight; the extra level puts act:MoveFront and
# act:MoveBack one level deeper than act:MoveRight and act:MoveLeft, so a diagonal meets a straight move
# at its front/back component only
CHANGED = {
    "flat": [
        ("hunter2", "hunter3", "hunter3_lower_right",
         {"hunter2_lower_right", "hunter2_lower_left", "hunter2_upper_right"}, "changed"),
        ("hunter2", "hunter3", "hunter3_lower_left",
         {"hunter2_lower_left", "hunter2_lower_right", "hunter2_upper_left"}, "changed"),
        ("hunter1", "hunter2", "hunter2_upper_right", {"hunter1_front", "hunter1_right"}, "unchanged"),
    ],
    "extra_level": [
        ("hunter1", "hunter2", "hunter2_upper_right", {"hunter1_front"}, "changed"),
        ("hunter1", "hunter2", "hunter2_lower_left", {"hunter1_back"}, "changed"),
        ("hunter1", "hunter3", "hunter3_lower_right", {"hunter1_back"}, "changed"),
        ("hunter2", "hunter3", "hunter3_lower_right", {"hunter2_lower_right"}, "unchanged"),
    ],
}


@pytest.mark.slow  # reasons over each variant folder (owlrl) and runs every check on it
@pytest.mark.parametrize("name", NAMES)
def test_a_variant_validates_and_changes_the_mapping_its_readme_names(name: str):
    from kcf.semantic.oitm import load_knowledge_base
    from kcf.validate import validate

    report = validate([VARIANTS / name], reasoner="owlrl", skip=["KCF-DL-PROFILE"])
    assert [finding for finding in report.findings if finding.severity != "info"] == []
    kb, shipped = load_knowledge_base(VARIANTS / name), load_knowledge_base(ONTOLOGY_DIR)
    readme = (VARIANTS / name / "README.md").read_text()
    for source, target, action, expected, note in CHANGED[name]:
        rows = {m.target: set(m.sources) for m in kb.resolve(source, target).action_matches}
        assert rows[action] == expected, (source, target, action)
        before = {m.target: set(m.sources) for m in shipped.resolve(source, target).action_matches}
        changed = "unchanged" not in note
        assert (before[action] != expected) == changed, (source, target, action)
        assert not changed or f"`{action}`" in readme, action


@NEEDS_OWL_API
@pytest.mark.slow  # one OWL API run (a JVM) per variant
@pytest.mark.parametrize("name", NAMES)
def test_a_variant_survives_a_protege_save(name: str, tmp_path) -> None:
    """Written in the shipped files' serialisation: the OWL API (as Protégé saves) keeps every statement."""
    from kcf.validate.protege import compare_round_trip, round_trip

    round_trip(VARIANTS / name, tmp_path)
    report = compare_round_trip(VARIANTS / name, tmp_path)
    assert len(report) == 5 and all(not item.lost and not item.added for item in report)
