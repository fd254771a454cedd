"""``source: {select: repository}``: an experiment's source knowledge chosen from the knowledge repository,
end to end through ``kcf run`` on a tiny budget and an embedded repository made in the test's folder."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kcf.cli import main
from kcf.errors import ExitStatus
from kcf.knowledge import Repository, mapping_hash
from tests.knowledge.conftest import description, table_bytes

GAME = "{preset: closest-levels, grid_size: 3, step_cap: 200}"
SELECTING = (
    "name: selecting\nsource: {select: repository}\ntarget: {task: 2v1, hunters: [hunter1, hunter3]}\n"
    f"episodes: 20\nseeds: 1\nwindow: 10\ngame: {GAME}\n"
)
BUDGET = ["--jobs", "1", "--lanes", "1", "--quiet"]
#: kcf run loads the shipped ontologies: the session's base stands in (tests/conftest.py, shared_kb_loader).
pytestmark = pytest.mark.usefixtures("shared_kb_loader")


def hunter1_items(kb, root: Path) -> tuple[str, str]:
    """A repository holding two tables hunter 1 learned in 2v1 on a 3x3 grid: (the worse, the better)."""
    with Repository(root, kb=kb) as repo:
        worse = repo.put(table_bytes(kb, "hunter1", "2v1", 0.5), description("hunter1", "2v1", seed=1))
        better = repo.put(
            table_bytes(kb, "hunter1", "2v1", 1.0),
            description("hunter1", "2v1", seed=2, mean_steps_last_100=20.0),
        )
    return worse.id, better.id


def experiment(tmp_path: Path, text: str = SELECTING) -> Path:
    path = tmp_path / "selecting.yaml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.slow  # a tiny run with its report, and four pushes
def test_each_target_hunter_reuses_the_item_the_repository_selects_and_the_run_says_why(tmp_path, kb) -> None:
    worse, better = hunter1_items(kb, tmp_path / "repo")
    out = tmp_path / "run"
    command = ["run", str(experiment(tmp_path)), "--out", str(out), "--repo", str(tmp_path / "repo")]
    assert main([*command, *BUDGET]) == ExitStatus.OK

    selected = json.loads((out / "selected_source.json").read_text())
    assert selected["repository"] == str(tmp_path / "repo")
    own, other = selected["picks"]
    # hunter 1 knows 2v1: its own knowledge, the better item (fewer mean steps) first
    assert (own["agent"], own["positions"], own["item"]["id"]) == ("hunter1", [0], better)
    assert own["reason"].startswith("own knowledge: hunter1 has learned 2v1")
    assert [choice["item"]["id"] for choice in own["ranking"]] == [better, worse]
    # hunter 3 has never learned 2v1: hunter 1's knowledge, mapped through OITM
    assert (other["agent"], other["positions"], other["item"]["id"]) == ("hunter3", [1], better)
    assert other["reason"].startswith("unknown environment: hunter1's knowledge of 2v1 maps onto hunter3")
    assert json.loads((out / "plan.json").read_text())["source"]["selected"] == [
        {"agent": "hunter1", "positions": [0], "item": better},
        {"agent": "hunter3", "positions": [1], "item": better},
    ]
    report = (out / "report.md").read_text()
    assert "## Source knowledge selected from the repository" in report
    assert f"| hunter3 #1 | {better[:12]} | hunter1 / 2v1 | 20.0 | unknown environment:" in report

    with Repository(tmp_path / "repo", kb=kb) as repo:  # the with-transfer tables name what they reused
        learned = [item for item in repo.list() if "with_transfer" in item.label]
        assert sorted((item.agent, item.derived_from) for item in learned) == [
            ("hunter1", (better,)),
            ("hunter3", (better,)),
        ]
        hunter3 = next(item for item in learned if item.agent == "hunter3")
        (step, _), = repo.lineage(hunter3.id).sources
        assert step.mapping == mapping_hash(kb.resolve("hunter1", "hunter3", "2v1", "2v1"))


@pytest.mark.slow  # a tiny run
def test_the_experiment_may_name_its_repository_and_a_run_without_it_publishes_nothing(tmp_path, kb) -> None:
    _, better = hunter1_items(kb, tmp_path / "knowledge")
    text = SELECTING.replace("{select: repository}", "{select: repository, repo: knowledge}")
    text += "transfer: [{target: 1, tau: 0.3}]\n"
    out = tmp_path / "run"
    command = ["run", str(experiment(tmp_path, text)), "--out", str(out), *BUDGET]
    assert main([*command, "--no-report"]) == ExitStatus.OK  # the report of a selection: the test above
    (pick,) = json.loads((out / "selected_source.json").read_text())["picks"]
    assert (pick["agent"], pick["positions"], pick["item"]["id"]) == ("hunter3", [1], better)
    (direction,) = json.loads((out / "plan.json").read_text())["directions"]
    assert (direction["target_position"], direction["tau"]) == (1, 0.3)
    with Repository(tmp_path / "knowledge", kb=kb) as repo:
        assert len(repo.list()) == 2  # selecting reads; only --repo publishes


@pytest.mark.slow  # loads the ontologies
@pytest.mark.parametrize(
    ("items", "repo_option", "message"),
    [
        (False, False, "source.select: experiment selecting selects its source from the repository, but no "
         "repository is given"),
        (False, True, "source.select: experiment selecting: the repository {repo} has nothing that maps onto "
         "hunter1 in 2v1 on a 3x3 grid"),
        (True, True, "has nothing that maps onto hunter1 in 2v1 on a 4x4 grid"),
    ],
)
def test_nothing_to_select_is_one_line_and_writes_nothing(
    tmp_path, capsys, kb, items, repo_option, message
) -> None:
    repo = tmp_path / "repo"
    text = SELECTING
    if items:  # knowledge of a 3x3 grid only: none for a 4x4 one
        hunter1_items(kb, repo)
        text = text.replace("grid_size: 3", "grid_size: 4")
    out = tmp_path / "run"
    command = ["run", str(experiment(tmp_path, text)), "--out", str(out), *BUDGET]
    status = main([*command, *(["--repo", str(repo)] if repo_option else [])])
    err = capsys.readouterr().err
    assert status == ExitStatus.ERROR and "Traceback" not in err
    assert message.format(repo=repo) in err.splitlines()[0]
    assert not out.exists()
