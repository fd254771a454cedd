"""``kcf knowledge list|show|push|pull|query|select|lineage|verify``, run in-process through kcf.cli.main on
an embedded repository."""

from __future__ import annotations

import hashlib
import json

import pytest

from kcf.cli import main
from tests.knowledge.conftest import description, table_bytes


def run(capsys, *argv):
    status = main(list(argv))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


@pytest.fixture
def pushed(tmp_path, kb, capsys):
    """A repository with hunter 1's 2v1 knowledge and hunter 3's 3v1 knowledge derived from it."""
    from kcf.knowledge import mapping_hash

    repo = str(tmp_path / "repo")
    (tmp_path / "h1.npz").write_bytes(table_bytes(kb, "hunter1", "2v1", 1.0))
    (tmp_path / "h1.json").write_text(json.dumps(description("hunter1", "2v1")))
    status, out, _ = run(
        capsys,
        "knowledge",
        "push",
        str(tmp_path / "h1.npz"),
        "--description",
        str(tmp_path / "h1.json"),
        "--repo",
        repo,
        "--json",
    )
    assert status == 0
    source = json.loads(out)["id"]
    mapping = mapping_hash(kb.resolve("hunter1", "hunter3", "2v1", "3v1"))
    step = {
        "item": source,
        "mapping": mapping,
        "source_agent": "hunter1",
        "target_agent": "hunter3",
        "source_task": "2v1",
        "target_task": "3v1",
    }
    (tmp_path / "h3.npz").write_bytes(table_bytes(kb, "hunter3", "3v1"))
    (tmp_path / "h3.json").write_text(json.dumps(description("hunter3", "3v1", derived_from=[step])))
    status, out, _ = run(
        capsys,
        "knowledge",
        "push",
        str(tmp_path / "h3.npz"),
        "--description",
        str(tmp_path / "h3.json"),
        "--repo",
        repo,
    )
    assert status == 0 and out.startswith("pushed ")
    return repo, source, out.split()[1], mapping


def test_push_list_show_pull(pushed, capsys, tmp_path, kb):
    repo, source, target, _ = pushed
    status, out, _ = run(capsys, "knowledge", "list", "--repo", repo, "--json")
    assert status == 0 and sorted(row["id"] for row in json.loads(out)) == sorted([source, target])
    status, out, _ = run(capsys, "knowledge", "list", "--repo", repo, "--agent", "hunter3")
    assert status == 0 and target[:12] in out and source[:12] not in out
    status, out, _ = run(capsys, "knowledge", "show", source, "--repo", repo, "--json")
    assert json.loads(out)["agent"] == "hunter1" and json.loads(out)["byte_size"] > 0
    status, out, _ = run(
        capsys, "knowledge", "pull", source, "--repo", repo, "--out", str(tmp_path / "back.npz")
    )
    assert status == 0
    assert hashlib.sha256((tmp_path / "back.npz").read_bytes()).hexdigest() == source
    assert (tmp_path / "back.npz").read_bytes() == table_bytes(kb, "hunter1", "2v1", 1.0)


def test_select_known_and_unknown(pushed, capsys):
    repo, source, target, _ = pushed
    select = ["knowledge", "select", "--repo", repo, "--grid-size", "3"]
    status, out, _ = run(capsys, *select, "--agent", "hunter1", "--task", "2v1", "--json")
    choices = json.loads(out)
    assert status == 0 and [c["item"]["id"] for c in choices] == [source] and choices[0]["known"]
    status, out, _ = run(capsys, *select, "--agent", "hunter2", "--task", "3v1")
    assert status == 0 and "through OITM" in out


def test_lineage_text_dot_and_png(pushed, capsys, tmp_path):
    repo, source, target, mapping = pushed
    status, out, _ = run(capsys, "knowledge", "lineage", target, "--repo", repo)
    lines = out.splitlines()
    assert status == 0 and lines[0].startswith(f"{target[:12]} hunter3 in 3v1")
    assert mapping[:12] in lines[1] and "hunter1 -> hunter3" in lines[1]
    assert lines[2].strip().startswith(f"{source[:12]} hunter1 in 2v1")
    status, out, _ = run(capsys, "knowledge", "lineage", target, "--repo", repo, "--format", "dot")
    assert out.startswith("digraph lineage {") and f'"{source[:12]}" -> "{target[:12]}"' in out
    png = tmp_path / "lineage.png"
    status, _, _ = run(
        capsys, "knowledge", "lineage", target, "--repo", repo, "--format", "png", "--out", str(png)
    )
    assert status == 0 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    status, out, _ = run(capsys, "knowledge", "lineage", target, "--repo", repo, "--json")
    assert json.loads(out)["sources"][0]["item"]["id"] == source


def test_query_and_its_sandbox(pushed, capsys, tmp_path):
    repo = pushed[0]
    status, out, _ = run(
        capsys,
        "knowledge",
        "query",
        "--repo",
        repo,
        "--text",
        "SELECT (COUNT(?item) AS ?n) { ?item a kcf:KnowledgeItem }",
        "--json",
    )
    assert status == 0 and json.loads(out)["results"]["bindings"][0]["n"]["value"] == "2"
    (tmp_path / "q.rq").write_text("ASK { ?item prov:wasDerivedFrom ?source }")
    assert run(capsys, "knowledge", "query", str(tmp_path / "q.rq"), "--repo", repo)[1].strip() == "true"
    status, out, err = run(capsys, "knowledge", "query", "--repo", repo, "--text", "CLEAR ALL")
    assert status == 2 and "CLEAR is an update, refused" in err and len(err.splitlines()) <= 2


def test_verify_passes_then_finds_a_damaged_blob(pushed, capsys, tmp_path):
    repo, source, _, _ = pushed
    status, out, _ = run(capsys, "knowledge", "verify", "--repo", repo)
    assert status == 0 and "2 item(s): all verified" in out
    blob = tmp_path / "repo" / "blobs" / source[:2] / f"{source}.npz"
    blob.write_bytes(blob.read_bytes()[:-10])
    status, out, _ = run(capsys, "knowledge", "verify", "--repo", repo, "--json")
    report = json.loads(out)
    assert (
        status == 1
        and report["items"] == 2
        and len(report["problems"]) == 1
        and source in report["problems"][0]
    )


def test_a_bad_push_is_one_line_and_exit_2(tmp_path, capsys, kb):
    (tmp_path / "h.npz").write_bytes(table_bytes(kb, "hunter2", "2v1"))
    (tmp_path / "h.json").write_text(json.dumps(description("hunter1", "2v1")))
    status, _, err = run(
        capsys,
        "knowledge",
        "push",
        str(tmp_path / "h.npz"),
        "--description",
        str(tmp_path / "h.json"),
        "--repo",
        str(tmp_path / "repo"),
    )
    assert status == 2 and err.startswith("kcf knowledge: error:") and "agent mismatch" in err
    assert "Traceback" not in err
    status, _, err = run(capsys, "knowledge", "show", "f" * 64, "--repo", str(tmp_path / "repo"))
    assert status == 2 and "no such item" in err


@pytest.mark.slow  # five robots learn, each twice
def test_cocreate_runs_the_cycle_and_draws_the_lineage(tmp_path, capsys, kb):
    from kcf.knowledge import Repository

    argv = [
        "cocreate",
        "--repo",
        str(tmp_path / "repo"),
        "--out",
        str(tmp_path / "out"),
        "--episodes",
        "30",
        "--grid-size",
        "3",
        "--json",
    ]
    status, out, _ = run(capsys, *argv)
    joined = json.loads(out)
    assert status == 0 and [(step["agent"], step["task"]) for step in joined] == [
        ("hunter1", "2v1"),
        ("hunter2", "2v1"),
        ("hunter3", "2v1"),
        ("hunter3", "3v1"),
        ("hunter3", "3v1"),
    ]
    assert joined[0]["reused"] is None and joined[0]["jumpstart"] == 0.0
    for before, step in zip(joined[:-1], joined[1:], strict=True):
        assert step["reused"] == before["pushed"]  # each robot reuses the knowledge pushed just before
    assert all("through OITM" in step["reason"] for step in joined[1:4])
    assert joined[4]["reason"].startswith("own knowledge")  # hunter 3 now knows 3v1
    with Repository(tmp_path / "repo", kb=kb) as repo:
        assert len(repo.list()) == 5
        depth, node = 0, repo.lineage(joined[-1]["pushed"])
        while node.sources:
            depth, node = depth + 1, node.sources[0][1]
        assert depth == 4 and node.item.id == joined[0]["pushed"]
        from kcf.knowledge.curve import read_curve

        for step in joined:  # each item keeps the curve it was learned with: 30 episodes, whole
            curve = read_curve(repo.blobs.path(step["pushed"]))
            assert curve is not None and (curve.episodes, curve.bin, len(curve.steps)) == (30, 1, 30)
            # the last 30 episodes (the window, cut to the run) are the whole curve
            assert curve.steps.mean() == pytest.approx(step["mean_steps_with"])
    assert (tmp_path / "out" / "lineage.png").read_bytes()[:4] == b"\x89PNG"
    assert "| hunter2 | 2v1 |" in (tmp_path / "out" / "cocreate.md").read_text()
