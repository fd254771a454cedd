"""``kcf docs``: the index holds every agent type's action table and every resolved mapping table, written
from the knowledge base; the per-ontology pages are pyLODE's (skipped where pyLODE is not installed)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from kcf.cli import main
from kcf.semantic.oitm import KnowledgeBase
from kcf.validate.htmldocs import write_ontology_docs


def test_the_index_has_the_action_and_mapping_tables(kb: KnowledgeBase, tmp_path: Path) -> None:
    written = write_ontology_docs(kb, tmp_path, pages=False)
    assert written == [tmp_path / "index.html"]
    text = written[0].read_text(encoding="utf-8")
    # hunter 3's long right move, and what it maps onto from hunter 1 (Fig. 7: met at act:MoveRight, level 3)
    assert "<td>hunter3_long_right</td><td>hunter 3: move right (2 cells)</td><td>2</td><td>0</td>" in text
    assert "<td>hunter3_long_right</td><td>hunter1_right (1)</td><td>MoveRight</td><td>3</td>" in text
    assert text.count("<h3>") == 4 + 4 * 4 + 2 * 2  # agent types, chi_A pairs, chi_S pairs


@pytest.mark.slow  # pyLODE takes seconds per ontology
@pytest.mark.skipif(importlib.util.find_spec("pylode") is None, reason="pyLODE not installed (kcf[docs])")
@pytest.mark.usefixtures("shared_kb_loader")
def test_kcf_docs_writes_a_pylode_page_per_ontology(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["docs", "--out", str(tmp_path)]) == 0
    assert sorted(path.name for path in tmp_path.iterdir()) == [
        "actions.html", "agents.html", "core.html", "index.html", "kcf.html", "states.html",
    ]
    actions = (tmp_path / "actions.html").read_text(encoding="utf-8")
    assert "move front-right" in actions and "kcf action ontology" in actions  # class label, ontology title
    assert "a diagonal move, frontward and rightward (upper right)" in actions  # the class's rdfs:comment
    assert "index.html" in capsys.readouterr().out
