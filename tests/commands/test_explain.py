"""``kcf explain``, run in-process through kcf.cli.main (the session's knowledge base: no reasoning)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from kcf.cli import main


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    status = main(["explain", *argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_text_names_the_meeting_and_the_chain(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run(capsys, "--source", "hunter1", "--target", "hunter3", "--action", "long_right")
    assert status == 0, err
    assert not has_markdown(out)
    lines = out.splitlines()
    assert lines[0] == (
        "hunter3_long_right (hunter3 action) <- hunter1: hunter1_right, met at MoveRight (level 3)"
    )
    assert (
        "  Move (level 2, inferred: hunter3_long_right a MoveRight (asserted); MoveRight ⊑ Move (subClassOf))"
        in lines
    )
    assert "  hunter1_right [chosen]: most specific common class MoveRight (level 3)" in lines
    assert "  hunter1_front [not chosen]: most specific common class Move (level 2)" in lines
    assert lines[-1] == (
        "  MoveRight is the most specific class of hunter3_long_right: there is nothing below it to share"
    )


def test_markdown_for_an_issue(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(
        capsys,
        "--source",
        "hunter1",
        "--target",
        "hunter3",
        "--action",
        "lower_right",
        "--format",
        "markdown",
    )
    assert status == 0
    assert out.startswith("### `kcf explain`: hunter3_lower_right\n")
    assert "| `hunter1_back` | yes | `MoveBack` | 3 |" in out
    assert "| `hunter1_stop` | no | `Action` | 1 |" in out
    assert "- MoveBackRight (level 4): no action of hunter1 is a MoveBackRight" in out
    assert (
        "- `hunter3_lower_right` (target) up to MoveBack: hunter3_lower_right a MoveBackRight (asserted); "
        "MoveBackRight ≡ MoveBack ⊓ MoveRight (definition), so MoveBackRight ⊑ MoveBack"
    ) in out


def test_json_slot(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(
        capsys, "--slot", "third_hunter", "--source-task", "2v1", "--target-task", "3v1", "--format", "json"
    )
    assert status == 0
    why = json.loads(out)
    assert (why["kind"], why["sources"], why["meet_classes"], why["level"]) == (
        "slot",
        ["s2v1_second_hunter"],
        ["CooperativeAgentCoordinates"],
        3,
    )
    chosen = [item["element"]["name"] for item in why["candidates"] if item["chosen"]]
    assert chosen == ["s2v1_second_hunter"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["--source", "hunter1", "--target", "hunter3", "--action", "long_rigth"],
            "hunter3 has no action 'long_rigth'; did you mean hunter3_long_right",
        ),
        (["--source", "huntr1", "--target", "hunter3", "--action", "long_right"], "did you mean hunter1"),
        (["--slot", "prey", "--source-task", "2v1", "--target-task", "5v1"], "unknown task '5v1'"),
        (["--action", "long_right"], "--action needs --source and --target"),
    ],
)
def test_bad_names_one_line_exit_2(capsys: pytest.CaptureFixture[str], argv: list[str], message: str) -> None:
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == ""
    assert len(err.splitlines()) == 1 and message in err, err


def test_action_or_slot_is_required(capsys: pytest.CaptureFixture[str]) -> None:
    status, _, err = run(capsys, "--source", "hunter1", "--target", "hunter3")
    assert status == 2 and "one of the arguments --action --slot --unsat --inconsistent is required" in err


BROKEN = Path(__file__).resolve().parents[1] / "data" / "broken"
needs_java = pytest.mark.skipif(not (shutil.which("java") and shutil.which("javac")), reason="needs a JDK")


@pytest.fixture
def two_ways_unsatisfiable(tmp_path: Path) -> Path:
    """The corpus's unsatisfiable class, made unsatisfiable a second way: SelfLocation disjoint with
    PreyCoordinates directly, besides through OtherAgentCoordinates."""
    folder = tmp_path / "ontologies"
    shutil.copytree(BROKEN / "unsatisfiable-class" / "ontologies", folder)
    with (folder / "states.ttl").open("a", encoding="utf-8") as states:
        states.write("\nst:SelfLocation owl:disjointWith st:PreyCoordinates .\n")
    return folder


@pytest.mark.slow  # over 2 s: a run, a subprocess or a server
@needs_java
def test_unsat_shows_every_justification(
    capsys: pytest.CaptureFixture[str], two_ways_unsatisfiable: Path
) -> None:
    folder = str(two_ways_unsatisfiable)
    status, out, err = run(capsys, "--unsat", "--ontologies", folder, "--max", "5", "--format", "markdown")
    assert status == 1, err
    assert out.startswith("### Class `st:SelfOrPreyCoordinates` is unsatisfiable")
    assert "2 justification(s), at most 5 asked for:" in out
    first, second = out.split("2. justification 2:")
    assert "`DisjointClasses(st:PreyCoordinates st:SelfLocation)`" in first
    assert "`DisjointClasses(st:OtherAgentCoordinates st:SelfLocation)`" in second
    assert "`SubClassOf(st:PreyCoordinates st:OtherAgentCoordinates)`" in second
    status, out, _ = run(capsys, "--unsat", "--ontologies", folder, "--max", "1")  # text, the default
    assert status == 1 and not has_markdown(out)
    assert out.splitlines()[:2] == [
        "Class st:SelfOrPreyCoordinates is unsatisfiable",
        "1 justification(s), at most 1 asked for:",
    ]
    assert "justification 1:" in out and "justification 2" not in out


def has_markdown(text: str) -> bool:
    """Whether ``text`` holds Markdown markup: a heading, bold, code, a table row or a list item."""
    lines = text.splitlines()
    return any(line.lstrip().startswith(("#", "- ", "|")) or "**" in line or "`" in line for line in lines)


@pytest.mark.parametrize("element", ["st:Broken", None], ids=["unsatisfiable", "inconsistent"])
def test_justifications_are_plain_text_in_text_and_markdown_in_markdown(element: str | None) -> None:
    from kcf.commands.explain import problem_lines
    from kcf.validate.justifications import Problem

    axioms = ("SubClassOf(st:Broken st:A)", "DisjointClasses(st:A st:Broken)")
    problem = Problem("unsatisfiable" if element else "inconsistent", element, (axioms, axioms[:1]))
    text = problem_lines(problem, 3)
    title = "Class st:Broken is unsatisfiable" if element else "The ontologies are inconsistent"
    assert text == [
        title,
        "2 justification(s), at most 3 asked for:",
        "",
        "justification 1:",
        "  SubClassOf(st:Broken st:A)",
        "  DisjointClasses(st:A st:Broken)",
        "",
        "justification 2:",
        "  SubClassOf(st:Broken st:A)",
    ]
    assert not has_markdown("\n".join(text))
    markdown = problem_lines(problem, 3, markdown=True)
    assert markdown[0] == ("### Class `st:Broken` is unsatisfiable" if element else f"### {title}")
    assert markdown[3:6] == ["", "1. justification 1:", "   - `SubClassOf(st:Broken st:A)`"]
    assert has_markdown("\n".join(markdown))


@pytest.mark.slow  # reasons over an inconsistent copy and the shipped folder
@needs_java
def test_inconsistent_json_and_a_clean_folder(capsys: pytest.CaptureFixture[str]) -> None:
    folder = BROKEN / "inconsistent-disjoint-types" / "ontologies"
    status, out, err = run(capsys, "--inconsistent", "--ontologies", str(folder), "--format", "json")
    assert status == 1, err
    (problem,) = json.loads(out)
    assert problem["kind"] == "inconsistent" and problem["element"] is None
    assert problem["justifications"] and all(
        any("Disjoint" in axiom for axiom in why) for why in problem["justifications"]
    )
    status, out, _ = run(capsys, "--unsat")
    assert status == 0 and out.startswith("no unsatisfiable class in ")


def test_max_below_one_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run(capsys, "--unsat", "--max", "0")
    assert (status, out) == (2, "") and "--max must be at least 1" in err
