"""``kcf explain``, run in-process through kcf.cli.main (the session's knowledge base: no reasoning)."""

from __future__ import annotations

import json

import pytest

from kcf.cli import main


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    status = main(["explain", *argv])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_text_names_the_meeting_and_the_chain(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run(capsys, "--source", "hunter1", "--target", "hunter3", "--action", "long_right")
    assert status == 0, err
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
    assert status == 2 and "one of the arguments --action --slot is required" in err
