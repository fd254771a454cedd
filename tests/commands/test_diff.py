"""``kcf diff``: a one-line edit of the ontologies prints the statement it changed and every mapping row it
changed, as text, Markdown and JSON, from two folders or two git revisions; the exit status says whether a
mapping changed.

The edit: hunter 3 loses its stop (``act:hunter3_stop`` dropped from its ``kcf:hasAction`` list, one line of
agents.ttl; its other actions keep indexes 0..4). Expected by hand: every mapping onto hunter 3 loses its
stop row; every mapping from hunter 3 onto an agent with a stop now meets that stop only at ``kcf:Action``
(level 1), so it takes all five of hunter 3's moves; the slot mappings do not change.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from kcf.cli import main
from kcf.paths import ONTOLOGY_DIR
from kcf.validate.diff import git_folders
from tests.commands.conftest import MISNAMED_NOTE

MOVES = "hunter3_long_front, hunter3_long_right, hunter3_lower_right, hunter3_lower_left, hunter3_long_left"
EXPECTED_ROWS = [
    "chi_A hunter1 -> hunter3: hunter3_stop: row removed (was {hunter1_stop} at Stay)",
    f"chi_A hunter3 -> hunter1: hunter1_stop: was {{hunter3_stop}} at Stay, now {{{MOVES}}} at Action",
    f"chi_A hunter3 -> prey: prey_stop: was {{hunter3_stop}} at Stay, now {{{MOVES}}} at Action",
]

pytestmark = pytest.mark.slow  # each diff loads and reasons over an edited folder (the shipped one is shared)


def drop_hunter3_stop(folder: Path) -> None:
    path = folder / "agents.ttl"
    text = path.read_text(encoding="utf-8")
    edited = text.replace("act:hunter3_long_left, act:hunter3_stop ;", "act:hunter3_long_left ;")
    assert edited.count("\n") == text.count("\n") and edited != text  # one line changed
    path.write_text(edited, encoding="utf-8")


@pytest.fixture(scope="module")
def edited(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("edited") / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, folder)
    drop_hunter3_stop(folder)
    return folder


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    status = main(["diff", *argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_a_one_line_edit_prints_the_changed_statement_and_mappings(
    edited: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status, out, _ = run(capsys, str(ONTOLOGY_DIR), str(edited))
    assert status == 1
    lines = [line.strip() for line in out.splitlines()]
    assert "- hunter 3 | has action | hunter 3: stop" in lines  # by label
    assert "mappings: 7 row(s) changed" in lines  # 3 onto hunter 3 (and itself), 3 from it, prey -> hunter 3
    for row in EXPECTED_ROWS:
        assert row in lines
    assert not any(line.startswith("chi_S") for line in lines)  # no state slot changed


def test_markdown_and_json(edited: Path, capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, str(ONTOLOGY_DIR), str(edited), "--format", "markdown")
    assert status == 1 and out.startswith("### kcf diff:")
    assert "| chi_A | hunter1 → hunter3 | hunter3_stop | {hunter1_stop} at Stay | — |" in out
    status, out, _ = run(capsys, str(ONTOLOGY_DIR), str(edited), "--format", "json")
    report = json.loads(out)
    assert status == 1 and report["mappings_changed"] is True
    removed = {"sign": "-", "subject": "hunter 3", "predicate": "has action", "value": "hunter 3: stop"}
    assert removed in report["statements"]


def test_no_change_exits_0(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, str(ONTOLOGY_DIR), str(ONTOLOGY_DIR))
    assert status == 0 and "mappings: no resolved mapping changed" in out and "0 statement(s) added" in out


def git(repository: Path, *arguments: str) -> None:
    subprocess.run(
        ["git", "-c", "user.name=t", "-c", "user.email=t@example.org", *arguments],
        cwd=repository, check=True, capture_output=True,
    )


def test_two_git_revisions(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    repository = tmp_path / "repository"
    shutil.copytree(ONTOLOGY_DIR, repository / "ontologies")
    git(repository, "init", "-q")
    git(repository, "add", "ontologies")
    git(repository, "commit", "-q", "-m", "ontologies")
    drop_hunter3_stop(repository / "ontologies")
    git(repository, "commit", "-q", "-am", "hunter 3 without stop")
    monkeypatch.chdir(repository)
    status, out, _ = run(capsys, "--git", "HEAD~1..HEAD")
    assert status == 1 and all(row in out for row in EXPECTED_ROWS)
    assert out.startswith("kcf diff HEAD~1:ontologies -> HEAD:ontologies")
    old, new = git_folders("HEAD~1..", Path("ontologies"), tmp_path / "scratch")  # REV.. is the working tree
    assert new == repository.resolve() / "ontologies"
    assert (old / "agents.ttl").read_bytes() == (ONTOLOGY_DIR / "agents.ttl").read_bytes()
    status, _, err = run(capsys, "--git", "nosuchrev..HEAD")
    assert status == 2 and "git ls-tree" in err


def test_usage_errors(capsys: pytest.CaptureFixture[str]) -> None:
    status, _, err = run(capsys, str(ONTOLOGY_DIR))
    assert status == 2 and "two folders (OLD NEW) or --git REV1..REV2" in err


def test_an_added_class_is_shown_by_label_and_removed_the_other_way(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A class no action uses yet (act:Sideways below act:Move): a class and its statements added, no mapping
    changed (exit 0); the same diff the other way round shows it removed."""
    folder = Path(shutil.copytree(ONTOLOGY_DIR, tmp_path / "ontologies"))
    with (folder / "actions.ttl").open("a", encoding="utf-8") as actions:
        actions.write(
            '\nact:Sideways a owl:Class ;\n    rdfs:subClassOf act:Move ;\n    rdfs:label "sideways"@en ;\n'
            '    rdfs:comment "A move to the right or to the left."@en .\n'
        )
    status, out, _ = run(capsys, str(ONTOLOGY_DIR), str(folder))
    lines = [line.strip() for line in out.splitlines()]
    assert status == 0 and "mappings: no resolved mapping changed" in lines
    assert "+ class: sideways (act:Sideways)" in lines
    assert any(line.startswith("+ sideways |") for line in lines)  # its statements, by label
    status, out, _ = run(capsys, str(folder), str(ONTOLOGY_DIR))
    lines = [line.strip() for line in out.splitlines()]
    assert status == 0 and "- class: sideways (act:Sideways)" in lines


def test_diff_and_docs_print_the_loaders_format_note(
    misnamed_folder: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The same statements in RDF/XML under agents.ttl: nothing changed, and the note names the side whose
    file it is (``kcf docs`` loads one folder: the note as ``kcf agents`` prints it)."""
    status, out, err = run(capsys, str(ONTOLOGY_DIR), str(misnamed_folder))
    assert status == 0 and "0 statement(s) added" in out and "mappings: no resolved mapping changed" in out
    assert err.count("note: ") == 1 and f"note: {misnamed_folder}: {MISNAMED_NOTE}" in err
    site = str(tmp_path / "site")
    assert main(["docs", "--no-pages", "--ontologies", str(misnamed_folder), "--out", site]) == 0
    err = capsys.readouterr().err
    assert err.count("note: ") == 1 and f"note: {MISNAMED_NOTE}" in err
