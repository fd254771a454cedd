"""``kcf report`` on crafted run data: condition names that are paths or markup, and folders it cannot write.

Issue 13, section 2 (path traversal, raw Markdown) and section 6 (figures written atomically; a folder that
cannot be written is a one-line error with exit status 2).
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
from matplotlib.figure import Figure

from tests.hostile.conftest import folder_view, run_kcf

pytestmark = pytest.mark.slow  # every test reports a finished run (a learning run), most with figures
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def rename_condition(run: Path, name: str) -> None:
    """Give the run's condition another name in metrics.json (no paper row, so the name is its title)."""
    (entry,) = json.loads((run / "metrics.json").read_text(encoding="utf-8")).values()
    (run / "metrics.json").write_text(json.dumps({name: {**entry, "paper_row": None}}), encoding="utf-8")


@pytest.mark.parametrize(
    "name", ["../../PWN", "a/../../../PWN", "{tmp}/elsewhere/PWN", "..", "overview", "x" * 300]
)
def test_a_condition_name_writes_nothing_outside_out(run_copy: Path, tmp_path: Path, name: str) -> None:
    rename_condition(run_copy, name.format(tmp=tmp_path))
    out = tmp_path / "a" / "b" / "out"
    before = folder_view(tmp_path)
    assert run_kcf("report", run_copy, "--out", out) == 0
    added = set(folder_view(tmp_path)) - set(before)
    assert {path for path in added if not path.startswith("a/b/out")} == {"a", "a/b"}
    figures = sorted((out / "figures").iterdir())
    assert len(figures) == 2  # the condition's own figure is not the overview's
    assert all(figure.read_bytes().startswith(PNG_SIGNATURE) for figure in figures)
    links = re.findall(r"\]\((figures/[^)]*)\)", (out / "report.md").read_text(encoding="utf-8"))
    assert sorted(out / link for link in links) == figures


MARKUP = [
    (
        r"a|b <script>x</script> *y* _z_ [l](u) `c` $\alpha$",
        r"a\|b &lt;script&gt;x&lt;/script&gt; \*y\* \_z\_ [l\](u) \`c\` \$\\alpha\$",
        r"a|b &lt;script&gt;x&lt;/script&gt; *y* _z_ [l](u) `c` $\alpha$",
    ),
    (
        "two\nlines\n[x]: javascript:alert(1)",
        "two lines [x]: javascript:alert(1)",
        "two lines [x]: javascript:alert(1)",
    ),
    ("half a character \ud800", r"half a character \\ud800", r"half a character \ud800"),
]
"""A condition name, the Markdown cell it becomes, the HTML text it becomes (all written by hand)."""


@pytest.mark.parametrize(("name", "markdown", "html"), MARKUP, ids=["specials", "newlines", "surrogate"])
def test_a_condition_name_with_markup_is_escaped(run_copy: Path, tmp_path: Path, name, markdown, html):
    rename_condition(run_copy, name)
    assert run_kcf("report", run_copy, "--out", tmp_path / "out") == 0
    lines = (tmp_path / "out" / "report.md").read_text(encoding="utf-8").splitlines()
    page = (tmp_path / "out" / "report.html").read_text(encoding="utf-8")
    assert not any("<script>" in line or line.startswith("[x]:") for line in lines)
    rows = [line for line in lines if line.startswith(f"| {markdown} |")]
    assert len(rows) == 6  # once in each of the six tables
    headers = [line for line in lines if line.startswith("| Experiment |")]
    cells = [len(re.split(r"(?<!\\)\|", line)) for line in rows]
    assert cells == [len(line.split("|")) for line in headers]  # no cell split by the name's "|"
    assert any(line.startswith(f"- [{markdown}](figures/") for line in lines)
    assert "<script>" not in page and page.count(f"<td>{html}</td>") == 6


def half_written(self: Figure, target: object, *args: object, **kwargs: object) -> None:
    """Figure.savefig on a full disk: part of the file, then an OSError."""
    if hasattr(target, "write"):
        target.write(b"half a png")  # type: ignore[attr-defined]
    else:
        Path(str(target)).write_bytes(b"half a png")
    raise OSError(errno.ENOSPC, "No space left on device")


def test_a_failed_figure_leaves_the_previous_one_and_is_a_one_line_error(
    run_copy: Path, tmp_path: Path, monkeypatch, capsys
) -> None:
    out = tmp_path / "out"
    assert run_kcf("report", run_copy, "--out", out) == 0
    before = folder_view(out)
    capsys.readouterr()
    monkeypatch.setattr(Figure, "savefig", half_written)
    assert run_kcf("report", run_copy, "--out", out) == 2
    assert folder_view(out) == before  # every figure whole, no temporary file left
    error = capsys.readouterr().err.splitlines()
    assert len(error) <= 2 and "No space left on device" in error[0] and str(out / "figures") in error[0]


@contextlib.contextmanager
def read_only(folder: Path) -> Iterator[None]:
    """``folder`` made read only: mode 555, or for root (whom modes do not stop) the immutable attribute."""
    folder.mkdir(parents=True, exist_ok=True)
    if os.geteuid() != 0:
        folder.chmod(0o555)
        try:
            yield
        finally:
            folder.chmod(0o755)
        return
    if shutil.which("chattr") is None or subprocess.run(["chattr", "+i", str(folder)]).returncode:
        pytest.skip("root, and no chattr +i here: cannot make a folder read only")
    try:
        yield
    finally:
        subprocess.run(["chattr", "-i", str(folder)], check=True)


@pytest.mark.parametrize("where", ["out", "out/figures"])
def test_a_read_only_report_folder_is_a_one_line_error(run_copy: Path, tmp_path: Path, capsys, where) -> None:
    (tmp_path / "out").mkdir()
    with read_only(tmp_path / where):
        assert run_kcf("report", run_copy, "--out", tmp_path / "out") == 2
        assert not [path for path in (tmp_path / "out").rglob("*") if path.is_file()]
    error = capsys.readouterr().err.splitlines()
    assert len(error) <= 2 and error[0].startswith("kcf report: error: ")
    assert str(tmp_path / "out") in error[0]
