"""The knowledge key changes whenever the code that decides what is learned changes, and only then."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from kcf.experiment import fingerprint

PACKAGE = Path(fingerprint.__file__).resolve().parent.parent


@pytest.fixture()
def package_copy(tmp_path, monkeypatch):
    copy = tmp_path / "kcf"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(fingerprint, "PACKAGE_ROOT", copy)
    return copy


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text(encoding="utf-8")
    assert old in text, f"{old!r} not in {path}"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")


def test_the_closure_holds_the_simulator_config_and_model_but_not_the_semantic_layer():
    closure = fingerprint.import_closure(fingerprint.LEARNING_ROOTS)
    for module in ("kcf.sim.kernel", "kcf.sim.rng", "kcf.sim.game", "kcf.sim.packing", "kcf.sim.transfer",
                   "kcf.config.rules", "kcf.model", "kcf.vocabulary"):
        assert module in closure, module
    assert not [module for module in closure if module.startswith(("kcf.semantic", "kcf.results"))]


@pytest.mark.parametrize(
    ("file", "old", "new"),
    [
        ("config/rules.py", "return [corners[0], corners[1], (last // 2, last // 2)]",
         "return [corners[0], corners[1], (last // 2, last // 2 + 1)]"),  # default 2v1 start of the prey
        ("model.py", "return g if max(abs(ux), abs(uy)) == 1 else 1", "return 1"),  # ActionSpec.path_steps
        ("sim/kernel_game.py", "CHEBYSHEV, MANHATTAN =", "CHEBYSHEV, MANHATTAN  =  "),  # any byte
    ],
)
def test_editing_what_changes_learning_gives_a_new_key(package_copy, file, old, new):
    before = fingerprint.code_fingerprint()
    _edit(package_copy / file, old, new)
    assert fingerprint.code_fingerprint() != before


def test_editing_the_report_keeps_the_key(package_copy):
    before = fingerprint.code_fingerprint()
    _edit(package_copy / "results" / "report.py", '"""The comparison report', '"""The report')
    assert fingerprint.code_fingerprint() == before


def test_the_source_description_carries_the_fingerprint(package_copy, kb):
    from kcf.config import load_experiment
    from kcf.experiment import build_plan, content_key
    from kcf.paths import EXPERIMENT_DIR

    plan = build_plan(load_experiment(EXPERIMENT_DIR / "self_transfer.yaml"), kb)
    before = content_key(plan.source.description(0))
    _edit(package_copy / "model.py", "return g if max(abs(ux), abs(uy)) == 1 else 1", "return 1")
    assert content_key(plan.source.description(0)) != before
