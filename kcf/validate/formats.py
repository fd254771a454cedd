"""Render a :class:`~kcf.validate.findings.ValidationReport` as text (a rich table), JSON, JUnit XML or GitHub
Actions annotations.

>>> from kcf.validate.findings import Finding, ValidationReport
>>> report = ValidationReport((Finding("KCF-LABEL", "error", "Class has no rdfs:label", element="act:Jump",
...                                    file="ontologies/actions.ttl", line=7),), ("KCF-LABEL",))
>>> print(render_github(report, fail_on="error"))
::error file=ontologies/actions.ttl,line=7,title=KCF-LABEL::act:Jump: Class has no rdfs:label
::notice title=kcf validate::1 error(s), 0 warning(s), 0 info in 1 checks
"""

from __future__ import annotations

import io
import json
import xml.etree.ElementTree as ElementTree

from rich.console import Console
from rich.table import Table
from rich.text import Text

from kcf.validate.findings import CHECKS, SEVERITY_RANK, Finding, Severity, ValidationReport
from kcf.vocabulary import REPORT_FORMATS

FORMATS = REPORT_FORMATS


def summary(report: ValidationReport) -> str:
    """``1 error(s), 0 warning(s), 0 info in 14 checks``."""
    counts = report.counts()
    return (
        f"{counts['error']} error(s), {counts['warning']} warning(s), {counts['info']} info "
        f"in {len(report.checks_run)} checks"
    )


def headline(finding: Finding) -> str:
    """``element: message`` (or the message alone)."""
    return f"{finding.element}: {finding.message}" if finding.element else finding.message


TEXT_COLUMNS = ("severity", "check", "where", "element", "message")


def render_text(report: ValidationReport, fail_on: Severity = "error", width: int | None = 140) -> str:
    """A readable table of the findings (or a one-line all-clear), then the summary.

    ``width`` is a terminal's: long cells fold to fit it. ``width`` None (the output is no terminal: a file,
    a pipe, a CI log) makes the table as wide as its widest row, so that nothing wraps: each finding is one
    line, and no IRI or path is broken in the middle (it can be searched for, and copied).
    """
    rows = [
        (
            finding.severity,
            finding.check,
            finding.location,
            finding.element or "",
            finding.message + "".join(f"\n  because: {line}" for line in finding.explanation),
        )
        for finding in report.findings
    ]
    if width is None:
        widest = [
            max([len(column), *(len(line) for row in rows for line in row[i].splitlines())])
            for i, column in enumerate(TEXT_COLUMNS)
        ]
        width = max(80, sum(widest) + 3 * len(TEXT_COLUMNS) + 1)
    buffer = io.StringIO()
    console = Console(file=buffer, width=width, no_color=True, highlight=False, soft_wrap=False)
    if rows:
        table = Table(show_lines=False, header_style="bold")
        for column in TEXT_COLUMNS:
            table.add_column(column, overflow="fold")
        for cells in rows:
            table.add_row(*(Text(cell) for cell in cells))  # Text: "[checks.rq]" is no rich markup
        console.print(table)
    else:
        console.print("kcf validate: no problem found")
    by_reason: dict[str, list[str]] = {}
    for check, reason in report.skipped.items():
        by_reason.setdefault(reason, []).append(check)
    for reason, checks in by_reason.items():
        console.print(f"skipped ({reason}): {', '.join(checks)}", markup=False)
    verdict = "FAILED" if report.exit_code(fail_on) else "passed"
    console.print(
        f"{verdict}: {summary(report)} ({len(report.files)} files, {report.elapsed_s:.1f} s; "
        f"fails on {fail_on} and above)",
        markup=False,
    )
    return buffer.getvalue().rstrip("\n")


def render_json(report: ValidationReport, fail_on: Severity = "error") -> str:
    """The report as one JSON document (the keys are listed in docs/validate.md)."""
    document = {
        "passed": report.exit_code(fail_on) == 0,
        "fail_on": fail_on,
        "counts": report.counts(),
        "checks_run": list(report.checks_run),
        "skipped": report.skipped,
        "files": list(report.files),
        "elapsed_s": round(report.elapsed_s, 3),
        "findings": [finding.to_dict() for finding in report.findings],
    }
    return json.dumps(document, indent=2, ensure_ascii=False)


def render_github(report: ValidationReport, fail_on: Severity = "error") -> str:
    """GitHub Actions workflow commands: one ``::error``/``::warning``/``::notice`` annotation per finding."""
    lines = []
    command = {"error": "error", "warning": "warning", "info": "notice"}
    for finding in report.findings:
        properties = []
        if finding.file:
            properties.append(f"file={escape_property(finding.file)}")
        if finding.line:
            properties.append(f"line={finding.line}")
        properties.append(f"title={escape_property(finding.check)}")
        body = headline(finding) + "".join(f"\n  because: {line}" for line in finding.explanation)
        lines.append(f"::{command[finding.severity]} {','.join(properties)}::{escape_data(body)}")
    lines.append(f"::notice title=kcf validate::{escape_data(summary(report))}")
    return "\n".join(lines)


def escape_data(text: str) -> str:
    """Escape a GitHub workflow command's message (``%``, CR, LF)."""
    return text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


def escape_property(text: str) -> str:
    """Escape a GitHub workflow command's property value (also ``:`` and ``,``)."""
    return escape_data(text).replace(":", "%3A").replace(",", "%2C")


def render_junit(report: ValidationReport, fail_on: Severity = "error") -> str:
    """JUnit XML. A check without findings at or above ``fail_on`` is one passing testcase (named by the check
    id; its lower findings in ``system-out``), a skipped check a testcase with ``<skipped>``; every finding at
    or above ``fail_on`` is a testcase of its own with one ``<failure>`` (JUnit readers show one failure per
    testcase), named ``CHECK element`` and classed ``kcf.validate.CHECK``.

    >>> from kcf.validate.findings import Finding, ValidationReport
    >>> report = ValidationReport((Finding("KCF-LABEL", "error", "no label", element="act:Jump"),
    ...                            Finding("KCF-LABEL", "error", "no label", element="act:Hop")),
    ...                           ("KCF-LABEL", "KCF-CYCLE"))
    >>> suite = ElementTree.fromstring(render_junit(report).encode())
    >>> [(case.get("name"), case.find("failure") is not None) for case in suite]
    [('KCF-LABEL act:Jump', True), ('KCF-LABEL act:Hop', True), ('KCF-CYCLE', False)]
    """
    groups = report.by_check()
    suite = ElementTree.Element("testsuite", name="kcf validate", time=f"{report.elapsed_s:.3f}")
    failures = skipped = 0
    for check in [*groups, *[c for c in report.skipped if c not in groups]]:
        if check in report.skipped and not groups.get(check):
            case = ElementTree.SubElement(suite, "testcase", classname=f"kcf.validate.{check}", name=check)
            ElementTree.SubElement(case, "skipped", message=report.skipped[check])
            skipped += 1
            continue
        failing = [f for f in groups.get(check, []) if SEVERITY_RANK[f.severity] >= SEVERITY_RANK[fail_on]]
        quiet = [f for f in groups.get(check, []) if f not in failing]
        for finding in failing:
            junit_failure(suite, finding)
        failures += len(failing)
        if not failing:
            case = ElementTree.SubElement(suite, "testcase", classname=f"kcf.validate.{check}", name=check)
            if quiet:
                lines = [f"{f.severity}: {f.location} {headline(f)}".replace("  ", " ") for f in quiet]
                ElementTree.SubElement(case, "system-out").text = "\n".join(lines)
    suite.set("tests", str(len(suite)))
    suite.set("failures", str(failures))
    suite.set("errors", "0")
    suite.set("skipped", str(skipped))
    ElementTree.indent(suite)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ElementTree.tostring(suite, encoding="unicode")


def junit_failure(suite: ElementTree.Element, finding: Finding) -> None:
    """One failing testcase for ``finding``: where, what, the explanation and how to fix it."""
    name = f"{finding.check} {finding.element or finding.location or ''}".strip()
    case = ElementTree.SubElement(suite, "testcase", classname=f"kcf.validate.{finding.check}", name=name)
    if finding.file:
        case.set("file", finding.file)
        if finding.line:
            case.set("line", str(finding.line))
    info = CHECKS.get(finding.check)
    failure = ElementTree.SubElement(
        case, "failure", type=finding.severity, message=f"{finding.location} {headline(finding)}".strip()
    )
    failure.text = "\n".join(
        [headline(finding), *finding.explanation, *([f"fix: {info.fix}"] if info else [])]
    )


def render_checks(width: int = 140) -> str:
    """The catalogue of checks as a table: id, default severity, what it verifies, how to fix a finding."""
    buffer = io.StringIO()
    console = Console(file=buffer, width=width, no_color=True, highlight=False)
    table = Table(header_style="bold")
    for column in ("check", "severity", "what it checks", "how to fix"):
        table.add_column(column, overflow="fold")
    for info in CHECKS.values():
        table.add_row(info.check_id, info.severity, info.what, info.fix)
    console.print(table)
    return buffer.getvalue().rstrip("\n")


RENDERERS = {"text": render_text, "json": render_json, "junit": render_junit, "github": render_github}


def render(
    report: ValidationReport, output_format: str, fail_on: Severity = "error", width: int | None = 140
) -> str:
    """The report in ``output_format`` (one of :data:`FORMATS`); ``width`` is the text table's width (None:
    as wide as its rows)."""
    if output_format == "text":
        return render_text(report, fail_on=fail_on, width=width)
    return RENDERERS[output_format](report, fail_on=fail_on)  # type: ignore[operator]
