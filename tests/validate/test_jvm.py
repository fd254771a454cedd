"""Running the Java tools (kcf.validate.jvm): a kept JVM per tool (``reused_jvms``) gives the same records as
a JVM per run, serves job after job, and a JVM that dies, overruns or is handed a bad job is a clear error
that the next job survives."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kcf.cli import main
from kcf.errors import KcfError
from kcf.validate import java, jvm
from tests import NEEDS_OWL_API, TEST_DATA

pytestmark = [NEEDS_OWL_API, pytest.mark.slow]  # JVM runs

SHAPES = TEST_DATA / "broken" / "missing-label" / "ontologies" / "shapes.ttl"


def validate(
    case: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> tuple[int, dict]:
    monkeypatch.chdir(TEST_DATA / "broken" / case)
    status = main(["validate", ".", "--format", "json"])
    report = json.loads(capsys.readouterr().out)
    del report["elapsed_s"]
    return status, report


def comparable(records: list[dict]) -> list[str]:
    """The records in a stable order (the OWL API reports violations in hash order), less the axiom and the
    message texts, which number blank nodes and anonymous ontologies by counters of the JVM."""
    return sorted(
        json.dumps({key: value for key, value in record.items() if key not in ("axiom", "message")})
        for record in records
    )


def test_a_kept_jvm_gives_the_findings_of_a_jvm_per_run(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, reused_jvms: jvm.JvmPool
) -> None:
    case = "unsatisfiable-class"  # HermiT's findings with their justifications, and the profile check's
    with jvm.one_jvm_per_run():
        alone = validate(case, capsys, monkeypatch)
    kept = [validate(case, capsys, monkeypatch) for _ in range(2)]  # in the session's kept JVMs
    kept_tools = {tool.main_class for tool, worker in reused_jvms.workers.items() if worker.alive}
    assert {"ProfileCheck", "HermitCheck"} <= kept_tools
    assert alone[1]["findings"]  # the case has findings of the Java tools to compare
    assert kept == [alone, alone]


def test_a_kept_jvm_serves_job_after_job_and_ends_with_its_block() -> None:
    tool = java.profile_tool()
    with jvm.reused_jvms() as pool:
        first = jvm.collect(jvm.start(tool, [str(SHAPES)]), "profile")
        pid = pool.workers[tool].process.pid
        second = jvm.collect(jvm.start(tool, [str(SHAPES)]), "profile")
        assert pool.workers[tool].process.pid == pid
        with pytest.raises(KcfError, match=r"profile failed \(usage\): no ontology file given"):
            jvm.collect(jvm.start(tool, []), "profile")  # a bad job; the JVM serves the next one
        assert jvm.collect(jvm.start(tool, [str(SHAPES)]), "profile")[-1]["kind"] == "ok"
        assert pool.workers[tool].process.pid == pid
    assert comparable(first) == comparable(second)
    assert {record["kind"] for record in first} == {"violation", "ok"}
    assert pool.running == 0  # ended with the block


def test_a_kept_jvm_that_dies_is_a_clear_error_and_is_replaced() -> None:
    tool = java.profile_tool()
    with jvm.reused_jvms() as pool:
        started = jvm.start(tool, [str(SHAPES)])
        pool.workers[tool].process.kill()
        with pytest.raises(KcfError, match=r"profile failed \(exit -9\)"):
            jvm.collect(started, "profile")
        records = jvm.collect(jvm.start(tool, [str(SHAPES)]), "profile")
    assert records[-1]["kind"] == "ok"


def test_a_usage_error_of_a_jvm_per_run_exits_3() -> None:
    with pytest.raises(KcfError, match=r"profile failed \(exit 3\): ProfileCheck: no ontology file given"):
        jvm.collect(jvm.run_once(java.profile_tool(), []), "profile")


def test_a_job_over_its_time_ends_the_kept_jvm() -> None:
    tool = java.profile_tool()
    with jvm.reused_jvms() as pool:
        with pytest.raises(KcfError, match="profile did not finish in 0 s"):
            jvm.collect(jvm.start(tool, [str(SHAPES)]), "profile", timeout_s=0.001)
        assert pool.running == 0
        assert jvm.collect(jvm.start(tool, [str(SHAPES)]), "profile")[-1]["kind"] == "ok"


def test_an_argument_with_a_tab_runs_in_a_jvm_of_its_own(tmp_path: Path) -> None:
    odd = tmp_path / "a\tb.ttl"
    odd.write_bytes(SHAPES.read_bytes())
    with jvm.reused_jvms() as pool:
        started = jvm.start(java.profile_tool(), [str(odd)])
        assert isinstance(started, jvm.OneShot)
        assert jvm.collect(started, "profile")[-1]["file"] == str(odd)
        assert pool.running == 0
