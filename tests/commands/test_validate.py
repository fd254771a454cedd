"""``kcf validate`` on the command line (in-process, kcf.cli.main): output formats, --fail-on, --output,
--skip and the usage errors (exit 2)."""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import stat
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

from kcf.cli import main
from kcf.paths import ONTOLOGY_DIR
from tests import TEST_DATA

BROKEN = TEST_DATA / "broken"


@pytest.fixture(scope="module")
def reports() -> dict[tuple, object]:
    return {}


@pytest.fixture
def validate_once(reports: dict[tuple, object], monkeypatch: pytest.MonkeyPatch) -> None:
    """``kcf validate`` checks each folder once per module with the same options: the format and --fail-on
    tests render the one report (the checks themselves are the corpus tests' subject)."""
    import kcf.validate  # where kcf validate looks the function up when it runs

    real = kcf.validate.validate

    def once(paths, **options):
        read = getattr(paths, "texts", None)  # kcf validate hands over the files it has read (Sources)
        files = sorted(str(Path(path).resolve()) for path in (read if read is not None else paths))
        key = (tuple(files), repr(sorted(options.items())))
        if key not in reports:
            reports[key] = real(paths, **options)
        return reports[key]

    monkeypatch.setattr(kcf.validate, "validate", once)


@pytest.fixture
def action_without_class(monkeypatch: pytest.MonkeyPatch, validate_once: None) -> Path:
    """Work inside the corpus case where act:hunter1_front lost its action class (line 88 of actions.ttl)."""
    case = BROKEN / "action-without-class"
    monkeypatch.chdir(case)
    return case


@pytest.mark.slow  # HermiT and the OWL API profile check: JVM runs
def test_text_format_is_a_table_naming_check_element_and_place(
    action_without_class: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["validate", "."]) == 1
    out = capsys.readouterr().out
    assert "KCF-ACTION-CLASS" in out
    assert "act:hunter1_front" in out
    assert "ontologies/actions.ttl:88" in out
    assert "FAILED" in out


@pytest.mark.slow  # HermiT and the OWL API profile check: JVM runs
def test_github_format_annotates_the_file_and_line(
    action_without_class: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["validate", ".", "--format", "github"]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert any(
        line.startswith(
            "::error file=ontologies/actions.ttl,line=88,title=KCF-ACTION-CLASS::act:hunter1_front: "
        )
        for line in lines
    ), lines
    assert lines[-1].startswith("::notice title=kcf validate::1 error(s)")


@pytest.mark.slow  # HermiT and the OWL API profile check: JVM runs
def test_junit_report_written_to_a_file(
    action_without_class: Path, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    output = tmp_path / "reports" / "kcf.xml"
    assert main(["validate", ".", "--format", "junit", "--output", str(output)]) == 1
    assert str(output) in capsys.readouterr().out
    suite = ElementTree.parse(output).getroot()
    cases = {case.get("name"): case for case in suite.iter("testcase")}
    failing = cases["KCF-ACTION-CLASS act:hunter1_front"]
    assert failing.get("classname") == "kcf.validate.KCF-ACTION-CLASS"
    assert (failing.get("file"), failing.get("line")) == ("ontologies/actions.ttl", "88")
    assert "act:hunter1_front" in failing.find("failure").get("message")
    assert "KCF-ACTION-CLASS" not in cases  # the check failed: no passing testcase for it
    assert cases["KCF-CYCLE"].find("failure") is None
    assert cases["KCF-MAPPING-GAP"].find("skipped") is not None  # no experiment in this case
    assert suite.get("failures") == "1"
    assert not [p for p in output.parent.iterdir() if p.name != "kcf.xml"]  # no temporary file left behind


@pytest.mark.slow  # HermiT and the OWL API profile check: JVM runs
def test_json_format_lists_the_finding_and_the_checks(
    action_without_class: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["validate", ".", "--format", "json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["passed"] is False
    assert report["counts"] == {"error": 1, "warning": 0, "info": 0}
    (finding,) = report["findings"]
    assert finding["iri"] == "https://w3id.org/kcf/actions#hunter1_front"
    assert "KCF-DL-PROFILE" in report["checks_run"]


@pytest.fixture
def warning_only(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, validate_once: None) -> Path:
    """The shipped ontologies without the rdfs:comment of act:hunter1_stop: only a KCF-COMMENT warning."""
    target = tmp_path / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, target)
    actions = target / "actions.ttl"
    text = actions.read_text(encoding="utf-8")
    line = next(row for row in text.splitlines(keepends=True) if "Concrete action 4 of hunter 1" in row)
    actions.write_text(text.replace(line, "").replace('"hunter 1: stop"@en ;', '"hunter 1: stop"@en .'))
    monkeypatch.chdir(tmp_path)
    return target


@pytest.mark.slow  # HermiT and the OWL API profile check: JVM runs
def test_fail_on_warning_turns_a_warning_into_exit_1(
    warning_only: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["validate", "ontologies", "--format", "json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [(f["check"], f["severity"], f["element"]) for f in report["findings"]] == [
        ("KCF-COMMENT", "warning", "act:hunter1_stop")
    ]
    assert main(["validate", "ontologies", "--fail-on", "warning", "--format", "json"]) == 1


@pytest.mark.slow  # HermiT and the OWL API profile check: JVM runs
def test_skip_removes_a_check(action_without_class: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", ".", "--skip", "KCF-ACTION-CLASS", "--format", "json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert "KCF-ACTION-CLASS" not in report["checks_run"]
    assert report["skipped"]["KCF-ACTION-CLASS"] == "--skip"


def test_missing_path_is_a_usage_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err
    assert "nowhere" in err and "no such file" in err


def test_pellet_is_refused_with_the_reason(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", str(ONTOLOGY_DIR), "--reasoner", "pellet"]) == 2
    assert "Java" in capsys.readouterr().err


def test_unknown_check_in_skip_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", str(ONTOLOGY_DIR), "--skip", "KCF-SPELLING"]) == 2
    assert "KCF-SPELLING" in capsys.readouterr().err


def test_unknown_format_is_a_usage_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", "--format", "xml"]) == 2


def test_missing_java_names_the_debian_packages(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr("kcf.validate.java.shutil.which", lambda name: None)
    status = main(["validate", str(ONTOLOGY_DIR)])
    err = capsys.readouterr().err
    assert status == 2
    assert "libowlapi-java" in err and "java" in err


def test_list_checks_prints_the_catalogue(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", "--list-checks"]) == 0
    out = capsys.readouterr().out
    for check in ("KCF-SYNTAX", "KCF-DL-PROFILE", "KCF-UNSAT", "KCF-MAPPING-GAP", "KCF-USER-CHECK"):
        assert check in out


FAST = ["--reasoner", "owlrl", "--skip", "KCF-DL-PROFILE"]  # no JVM: these tests are about the Python side


def test_a_folder_with_nothing_to_check_is_a_usage_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A mistyped folder in CI must not pass as "no problem found"."""
    (tmp_path / "README.txt").write_text("not an ontology\n", encoding="utf-8")
    assert main(["validate", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"nothing to check in {tmp_path}" in err and ".ttl" in err and "Traceback" not in err


def test_an_unreadable_file_is_exit_2_naming_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, target)
    real_read_text = Path.read_text

    def read_text(self: Path, *args: object, **kwargs: object) -> str:
        if self.name == "states.ttl":  # as if chmod 000 (the tests may run as root, who reads anything)
            raise PermissionError(13, "Permission denied", str(self))
        return real_read_text(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(Path, "read_text", read_text)
    assert main(["validate", str(target), *FAST]) == 2
    err = capsys.readouterr().err
    assert "states.ttl: cannot read the file: Permission denied" in err and "Traceback" not in err


@pytest.mark.slow  # a validation of an edited copy
def test_a_catalog_saved_as_latin1_is_read(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An editor may save the catalog as ISO-8859-1 (declared in its XML header): still a valid catalog."""
    target = tmp_path / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, target)
    catalog = target / "catalog-v001.xml"
    text = catalog.read_text(encoding="utf-8").replace('encoding="UTF-8"', 'encoding="ISO-8859-1"')
    assert "Protégé" in text
    catalog.write_text(text, encoding="latin-1")
    assert main(["validate", str(target), *FAST, "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["findings"] == []


MALFORMED = [  # an experiment file kcf validate must report, not crash on, and what the finding says
    ("target: {task: 2v1, hunters: [hunter1]}\ntransfer: 5\n", "source: Field required"),
    (
        "source: {task: 2v1, hunters: [hunter1]}\ntarget: {task: 2v1, hunters: [hunter2]}\ntransfer: 5\n",
        "transfer: Input should be a valid list",
    ),
    (
        "source: {task: 2v1, hunters: [hunter1]}\ntarget: {task: 2v1, hunters: [hunter2]}\n"
        "transfer:\n  - hunter2 <- hunter1\n",
        "transfer.0: Input should be a valid dictionary",
    ),
    (
        "source: missing.yaml\ntarget: {task: 2v1, hunters: [hunter2]}\n"
        "transfer: [{target: 0, source: 0}]\n",
        "source: source file 'missing.yaml' not found",
    ),
]


@pytest.fixture(scope="module")
def malformed_project(tmp_path_factory: pytest.TempPathFactory) -> tuple[int, dict, str]:
    """A project with the shipped ontologies and each MALFORMED experiment as experiments/brokenN.yaml,
    validated once: the exit status, the JSON report and what went to stderr."""
    project = tmp_path_factory.mktemp("malformed")
    shutil.copytree(ONTOLOGY_DIR, project / "ontologies")
    (project / "experiments").mkdir()
    for number, (document, _) in enumerate(MALFORMED):
        (project / "experiments" / f"broken{number}.yaml").write_text(document, encoding="utf-8")
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(["validate", str(project), *FAST, "--format", "json"])
    return status, json.loads(out.getvalue()), err.getvalue()


@pytest.mark.slow  # a validation of an edited copy
@pytest.mark.parametrize(("number", "message"), [(n, message) for n, (_, message) in enumerate(MALFORMED)])
def test_a_malformed_experiment_is_a_finding_not_a_crash(
    malformed_project: tuple[int, dict, str], number: int, message: str
) -> None:
    """The strict schema of `kcf run` reports them (KCF-EXPERIMENT, every error of the file), and the mapping
    check, which would only report their consequences, leaves them out."""
    status, report, err = malformed_project
    assert status == 1 and "Traceback" not in err
    assert {f["check"] for f in report["findings"]} == {"KCF-EXPERIMENT"}
    mine = [f for f in report["findings"] if f["file"].endswith(f"experiments/broken{number}.yaml")]
    assert any(message in f"{f['element']}: {f['message']}" for f in mine), mine


@pytest.mark.slow  # a validation of an edited copy
def test_report_file_gets_the_permissions_of_a_new_file(
    action_without_class: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    output = tmp_path / "kcf.xml"
    previous = os.umask(0o022)
    try:
        assert main(["validate", ".", *FAST, "--format", "junit", "--output", str(output)]) == 1
    finally:
        os.umask(previous)
    assert stat.S_IMODE(output.stat().st_mode) == 0o644  # readable by the CI's artifact uploader, not 0600


def project_with_checks(tmp_path: Path, checks: dict[str, str]) -> Path:
    """A copy of the shipped ontologies with the given files in queries/checks/."""
    shutil.copytree(ONTOLOGY_DIR, tmp_path / "ontologies")
    (tmp_path / "queries" / "checks").mkdir(parents=True)
    for name, text in checks.items():
        (tmp_path / "queries" / "checks" / name).write_text(text, encoding="utf-8")
    return tmp_path


@pytest.mark.slow  # a validation of an edited copy
def test_an_ask_check_is_a_finding_when_true(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    project = project_with_checks(
        tmp_path,
        {
            "has-3v1.rq": '# title: there is a 3 vs. 1 task\nASK { ?task kcf:taskName "3v1" }\n',
            "has-9v9.rq": '# title: there is a 9 vs. 9 task\nASK { ?task kcf:taskName "9v9" }\n',
        },
    )
    assert main(["validate", str(project), *FAST, "--format", "json"]) == 1
    findings = json.loads(capsys.readouterr().out)["findings"]
    assert [(f["check"], f["message"], Path(f["file"]).name) for f in findings] == [
        ("KCF-USER-CHECK", "there is a 3 vs. 1 task [has-3v1.rq]", "has-3v1.rq")
    ]


@pytest.mark.slow  # a validation of an edited copy
def test_a_check_that_cannot_run_is_a_finding_and_the_others_still_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    project = project_with_checks(
        tmp_path,
        {
            "graph.rq": "CONSTRUCT { ?task a kcf:Task } WHERE { ?task a kcf:Task }\n",
            "loud.rq": "# severity: critical\nSELECT ?element WHERE { ?element a kcf:Task }\n",
            "tasks.rq": '# severity: warning\nSELECT ?element WHERE { ?element kcf:taskName "2v1" }\n',
        },
    )
    assert main(["validate", str(project), *FAST, "--format", "json"]) == 1
    report = json.loads(capsys.readouterr().out)
    found = {(f["check"], f["severity"], Path(f["file"]).name): f["message"] for f in report["findings"]}
    assert "not a CONSTRUCT" in found["KCF-USER-CHECK", "error", "graph.rq"]
    assert (
        "severity must be one of error, warning, info, not 'critical'"
        in found["KCF-USER-CHECK", "error", "loud.rq"]
    )
    assert (
        "KCF-USER-CHECK",
        "warning",
        "states.ttl",
    ) in found  # tasks.rq ran: st:task2v1, found in states.ttl
    assert "KCF-SHACL" in report["checks_run"]


@pytest.mark.slow  # a validation of an edited copy
def test_text_format_keeps_brackets_in_messages(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A user check's message ends with "[file.rq]"; rich must not take it for markup and drop it."""
    project = project_with_checks(tmp_path, {"tasks.rq": "SELECT ?element WHERE { ?element a kcf:Task }\n"})
    assert main(["validate", str(project), *FAST]) == 1
    assert capsys.readouterr().out.count("tasks [tasks.rq]") == 2  # st:task2v1 and st:task3v1


@pytest.mark.slow  # a validation of an edited copy
def test_experiments_alone_still_get_their_mapping_check(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """`kcf validate experiments/`: the transfer directions resolve on the folder each experiment names
    (here the corpus case whose hunter 2 has no stop action: hunter 1's stop has no source)."""
    monkeypatch.chdir(BROKEN / "mapping-gap")
    assert main(["validate", "experiments", "--format", "json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert [(f["check"], f["element"], f["file"], f["line"]) for f in report["findings"]] == [
        ("KCF-MAPPING-GAP", "act:hunter1_stop", "experiments/gap.yaml", 9)
    ]
    assert report["skipped"]["KCF-DL-PROFILE"] == "no ontology file given"


@pytest.mark.slow  # a validation of an edited copy
def test_junit_has_one_failure_per_testcase(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """JUnit readers (Jenkins, GitLab, GitHub reporters) show one failure per testcase: two findings of one
    check are two testcases; a warning below --fail-on stays in the passing check's system-out."""
    target = tmp_path / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, target)
    actions = target / "actions.ttl"
    text = actions.read_text(encoding="utf-8")
    for label in ('"hunter 1: stop"@en', '"hunter 2: stop"@en'):
        assert f"rdfs:label {label}" in text
        text = text.replace(f"rdfs:label {label}", f"rdfs:comment {label}")  # label gone, two comments
    comment = '    rdfs:comment "Concrete action 5 of hunter 3 (eq. 14): displacement (0, 0)."@en .'
    assert comment in text
    text = text.replace('"hunter 3: stop"@en ;\n' + comment, '"hunter 3: stop"@en .')  # a KCF-COMMENT warning
    actions.write_text(text, encoding="utf-8")
    output = tmp_path / "kcf.xml"
    assert main(["validate", str(target), *FAST, "--format", "junit", "--output", str(output)]) == 1
    suite = ElementTree.parse(output).getroot()
    failing = [case for case in suite.iter("testcase") if case.find("failure") is not None]
    assert sorted(case.get("name") for case in failing) == [
        "KCF-LABEL act:hunter1_stop",
        "KCF-LABEL act:hunter2_stop",
    ]
    assert all(len(case.findall("failure")) <= 1 for case in suite.iter("testcase"))
    assert suite.get("failures") == "2"
    (comment_case,) = [case for case in suite.iter("testcase") if case.get("name") == "KCF-COMMENT"]
    assert comment_case.find("failure") is None
    quiet = comment_case.find("system-out").text
    line = next(n for n, row in enumerate(text.splitlines(), 1) if row.startswith("act:hunter3_stop a"))
    assert quiet.startswith("warning: ") and f"ontologies/actions.ttl:{line} act:hunter3_stop" in quiet


@pytest.mark.slow  # a validation of an edited copy
def test_rdfxml_in_latin1_is_read_in_its_declared_encoding(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """RDF/XML saved as ISO-8859-1 (declared in its XML header) with a non-ASCII comment: read as such."""
    from rdflib import RDFS, Graph, Literal, URIRef

    target = tmp_path / "ontologies"
    target.mkdir()
    stop = URIRef("https://w3id.org/kcf/actions#hunter2_stop")
    for name in ("core", "actions", "states", "agents", "kcf"):
        graph = Graph().parse(ONTOLOGY_DIR / f"{name}.ttl")
        if name == "actions":
            graph.set((stop, RDFS.comment, Literal("arrêt du chasseur 2", lang="fr")))
        xml = graph.serialize(format="xml").split("\n", 1)[1]  # without rdflib's own declaration
        (target / f"{name}.owl").write_bytes(
            ('<?xml version="1.0" encoding="ISO-8859-1"?>\n' + xml).encode("latin-1")
        )
    catalog = (ONTOLOGY_DIR / "catalog-v001.xml").read_text(encoding="utf-8")
    (target / "catalog-v001.xml").write_text(catalog.replace('.ttl"', '.owl"'), encoding="utf-8")
    assert b"arr\xeat" in (target / "actions.owl").read_bytes()
    assert main(["validate", str(target), *FAST, "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["findings"] == []


def test_no_paths_in_a_folder_without_ontologies_is_a_usage_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A CI job or hook run from the wrong folder must fail, not validate kcf's own ontologies and pass."""
    monkeypatch.chdir(tmp_path)
    assert main(["validate"]) == 2
    err = capsys.readouterr().err
    assert "no ontologies/, queries/, experiments/ folder here" in err and "Traceback" not in err


@pytest.mark.slow  # HermiT and the OWL API profile check: JVM runs
def test_a_catalog_with_escaped_and_file_uris_resolves(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`my%20actions.ttl` and `file:core.ttl` in the catalog (as Protégé may write them) are local files; the
    Java tools get them too (the profile check and HermiT run)."""
    target = tmp_path / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, target)
    (target / "actions.ttl").rename(target / "my actions.ttl")
    catalog = target / "catalog-v001.xml"
    text = catalog.read_text(encoding="utf-8").replace('uri="actions.ttl"', 'uri="my%20actions.ttl"')
    catalog.write_text(text.replace('uri="core.ttl"', 'uri="file:core.ttl"'), encoding="utf-8")
    assert main(["validate", str(target), "--format", "json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["findings"] == [] and {"KCF-DL-PROFILE", "KCF-UNSAT"} <= set(report["checks_run"])
