"""``kcf knowledge ... --repo URL`` against a real ``kcf serve``: push with --token-file or KCF_TOKEN, list,
pull; a server started without a token accepts no push."""

from __future__ import annotations

import hashlib
import json

import pytest

from kcf.cli import main
from tests.knowledge.conftest import description, table_bytes
from tests.knowledge.servers import kcf_serve

pytestmark = pytest.mark.slow  # server processes


def run(capsys, *argv):
    status = main(list(argv))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_push_list_pull_through_a_server(tmp_path, capsys, kb, monkeypatch):
    monkeypatch.delenv("KCF_TOKEN", raising=False)
    (tmp_path / "token").write_text("cli-token\n")
    (tmp_path / "h.npz").write_bytes(table_bytes(kb, "hunter2", "2v1", 4.0))
    (tmp_path / "h.json").write_text(json.dumps(description("hunter2", "2v1")))
    push = ["knowledge", "push", str(tmp_path / "h.npz"), "--description", str(tmp_path / "h.json")]
    with kcf_serve(tmp_path / "repo", tmp_path / "log", "--token-file", str(tmp_path / "token")) as url:
        status, _, err = run(capsys, *push, "--repo", url)
        assert status == 2 and "HTTP 401" in err  # no token given
        status, out, _ = run(capsys, *push, "--repo", url, "--token-file", str(tmp_path / "token"), "--json")
        item = json.loads(out)["id"]
        assert status == 0 and item == hashlib.sha256((tmp_path / "h.npz").read_bytes()).hexdigest()
        monkeypatch.setenv("KCF_TOKEN", "cli-token")
        assert run(capsys, *push, "--repo", url)[0] == 0  # the same item again: nothing changes
        status, out, _ = run(capsys, "knowledge", "list", "--repo", url, "--json")
        assert [row["id"] for row in json.loads(out)] == [item]
        status, _, _ = run(
            capsys, "knowledge", "pull", item, "--repo", url, "--out", str(tmp_path / "back.npz")
        )
        assert status == 0 and (tmp_path / "back.npz").read_bytes() == (tmp_path / "h.npz").read_bytes()
        assert run(capsys, "knowledge", "verify", "--repo", url)[0] == 0


def test_a_server_without_a_token_accepts_no_push(tmp_path, capsys, kb, monkeypatch):
    monkeypatch.delenv("KCF_TOKEN", raising=False)
    (tmp_path / "h.npz").write_bytes(table_bytes(kb, "hunter1", "2v1"))
    (tmp_path / "h.json").write_text(json.dumps(description("hunter1", "2v1")))
    with kcf_serve(tmp_path / "repo", tmp_path / "log") as url:
        monkeypatch.setenv("KCF_TOKEN", "anything")
        status, _, err = run(
            capsys,
            "knowledge",
            "push",
            str(tmp_path / "h.npz"),
            "--description",
            str(tmp_path / "h.json"),
            "--repo",
            url,
        )
        assert status == 2 and "HTTP 403" in err
        assert json.loads(run(capsys, "knowledge", "list", "--repo", url, "--json")[1]) == []
