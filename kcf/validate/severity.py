"""A severity profile for ``kcf validate --profile-file FILE`` (as ROBOT ``report --profile``): raise, lower
or skip checks by id.

The file holds one check a line, ``ID SEVERITY`` with SEVERITY ``error``, ``warning``, ``info`` or ``skip``;
``#`` starts a comment, blank lines are ignored::

    # kcf's own waiver: documentation is reviewed by hand
    KCF-COMMENT    info
    KCF-WHITESPACE error
    KCF-DUPLICATE-LABEL skip

>>> from kcf.validate.findings import Finding
>>> apply_severities([Finding("KCF-COMMENT", "warning", "no comment")], {"KCF-COMMENT": "info"})[0].severity
'info'
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from dataclasses import replace
from pathlib import Path

from kcf.errors import KcfError
from kcf.validate.findings import CHECKS, Finding

PROFILE_SEVERITIES = ("error", "warning", "info", "skip")


def read_profile_file(path: Path) -> dict[str, str]:
    """Check id -> ``error``, ``warning``, ``info`` or ``skip``, from the profile file ``path``.

    Raises:
        KcfError: the file cannot be read; a line is not ``ID SEVERITY``; an unknown check id (with the near
            match) or severity; an id given twice (naming both lines). Each names the file and the line.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise KcfError(f"cannot read the profile file: {error}", file=str(path)) from None
    chosen: dict[str, str] = {}
    lines: dict[str, int] = {}
    for number, raw in enumerate(text.splitlines(), 1):
        words = raw.split("#", 1)[0].split()
        if not words:
            continue
        check, severity = parse_line(words, path, number)
        if check in chosen:
            message = f"{check} is given twice (first on line {lines[check]})"
            raise KcfError(message, file=str(path), line=number)
        chosen[check], lines[check] = severity, number
    return chosen


def parse_line(words: list[str], path: Path, number: int) -> tuple[str, str]:
    """``(ID, severity)`` of one profile line split into words; KcfError naming ``path:number`` otherwise."""
    where = {"file": str(path), "line": number}
    if len(words) != 2:
        raise KcfError(
            f"expected 'CHECK-ID SEVERITY' (e.g. 'KCF-COMMENT info'), found {' '.join(words)[:80]!r}", **where
        )  # type: ignore[arg-type]
    check, severity = words[0].upper(), words[1].lower()
    if check not in CHECKS:
        near = difflib.get_close_matches(check, CHECKS, n=1)
        hint = f" (did you mean {near[0]}?)" if near else f"; known: {', '.join(CHECKS)}"
        raise KcfError(f"unknown check {words[0]!r}{hint}", **where)  # type: ignore[arg-type]
    if severity not in PROFILE_SEVERITIES:
        raise KcfError(
            f"unknown severity {words[1]!r} for {check}; one of {', '.join(PROFILE_SEVERITIES)}", **where
        )  # type: ignore[arg-type]
    return check, severity


def skipped_by(severities: Mapping[str, str]) -> list[str]:
    """The checks a profile skips."""
    return [check for check, severity in severities.items() if severity == "skip"]


def apply_severities(findings: Iterable[Finding], severities: Mapping[str, str]) -> list[Finding]:
    """Every finding with its check's severity from the profile (a check the profile does not name keeps
    its own; skipped checks are the runner's ``skip``)."""
    return [
        replace(f, severity=severities[f.check])  # type: ignore[arg-type]
        if severities.get(f.check, "skip") != "skip"
        else f
        for f in findings
    ]
