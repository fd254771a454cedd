"""The report of ``kcf diff`` (:class:`~kcf.validate.diff.OntologyDiff`) as text, Markdown or JSON.

The Markdown is a pull-request comment: the changed mappings first (what the edit does to transfer), then
the changed ontology statements in a collapsed section.

>>> from kcf.validate.diff import MappingChange, OntologyDiff
>>> change = MappingChange("chi_A", "hunter1", "hunter3", "long_right", "{right} at MoveRight",
...                        "{front, right} at Move")
>>> print(render_diff(OntologyDiff("a", "b", (), (), (), (), (), (change,)), "text").splitlines()[-1])
  chi_A hunter1 -> hunter3: long_right: was {right} at MoveRight, now {front, right} at Move
"""

from __future__ import annotations

import json
from dataclasses import asdict

from kcf.errors import KcfError
from kcf.validate.diff import MappingChange, OntologyDiff
from kcf.vocabulary import DIFF_FORMATS

#: At most this many statements in the Markdown comment (a pull-request comment has a size limit).
MARKDOWN_STATEMENTS = 200


def render_diff(diff: OntologyDiff, output_format: str) -> str:
    """``diff`` in ``output_format`` (one of :data:`~kcf.vocabulary.DIFF_FORMATS`: text, markdown, json)."""
    if output_format not in DIFF_FORMATS:
        raise KcfError(f"unknown diff format {output_format!r}; use one of {', '.join(DIFF_FORMATS)}")
    if output_format == "json":
        return json.dumps({**asdict(diff), "mappings_changed": diff.mappings_changed}, indent=1)
    if output_format == "markdown":
        return render_markdown(diff)
    return render_text(diff)


def change_text(change: MappingChange) -> str:
    """One changed row in words."""
    pair = f"{change.mapping} {change.source} -> {change.target}"
    if not change.element:
        return f"{pair}: {'new pair' if change.before is None else 'pair removed'}"
    if change.before is None:
        return f"{pair}: {change.element}: new row, {change.after}"
    if change.after is None:
        return f"{pair}: {change.element}: row removed (was {change.before})"
    return f"{pair}: {change.element}: was {change.before}, now {change.after}"


def summary(diff: OntologyDiff) -> str:
    added = sum(change.sign == "+" for change in diff.statements)
    return (
        f"{len(diff.classes_added)} class(es) added, {len(diff.classes_removed)} removed; "
        f"{len(diff.individuals_added)} individual(s) added, {len(diff.individuals_removed)} removed; "
        f"{added} statement(s) added, {len(diff.statements) - added} removed"
    )


def _entities(diff: OntologyDiff) -> list[str]:
    return [
        f"{sign} {kind}: {name}"
        for sign, kind, names in (
            ("+", "class", diff.classes_added),
            ("-", "class", diff.classes_removed),
            ("+", "individual", diff.individuals_added),
            ("-", "individual", diff.individuals_removed),
        )
        for name in names
    ]


def render_text(diff: OntologyDiff) -> str:
    lines = [f"kcf diff {diff.old} -> {diff.new}", f"ontologies: {summary(diff)}"]
    lines += [f"  {line}" for line in _entities(diff)]
    lines += [f"  {c.sign} {c.subject} | {c.predicate} | {c.value}" for c in diff.statements]
    if not diff.mappings:
        lines.append("mappings: no resolved mapping changed")
    else:
        lines.append(f"mappings: {len(diff.mappings)} row(s) changed")
        lines += [f"  {change_text(change)}" for change in diff.mappings]
    return "\n".join(lines)


def _cell(text: str | None) -> str:
    return "—" if text is None else text.replace("|", "\\|").replace("\n", " ")


def render_markdown(diff: OntologyDiff) -> str:
    lines = [f"### kcf diff: `{diff.old}` → `{diff.new}`", ""]
    if not diff.mappings:
        lines.append("**No resolved mapping changed.**")
    else:
        lines += [
            f"**{len(diff.mappings)} mapping row(s) changed**",
            "",
            "| mapping | source → target | target element | was | now |",
            "|---|---|---|---|---|",
        ]
        for change in diff.mappings:
            element = change.element or ("new pair" if change.before is None else "pair removed")
            lines.append(
                f"| {change.mapping} | {change.source} → {change.target} | {_cell(element)} "
                f"| {_cell(change.before)} | {_cell(change.after)} |"
            )
    lines += ["", f"<details><summary>Ontologies: {summary(diff)}</summary>", ""]
    lines += [f"- {_cell(line)}" for line in _entities(diff)]
    if diff.statements:
        lines += ["", "| | subject | predicate | value |", "|---|---|---|---|"]
        for change in diff.statements[:MARKDOWN_STATEMENTS]:
            cells = (change.subject, change.predicate, change.value)
            lines.append(f"| {change.sign} | " + " | ".join(_cell(cell) for cell in cells) + " |")
        if len(diff.statements) > MARKDOWN_STATEMENTS:
            more = len(diff.statements) - MARKDOWN_STATEMENTS
            lines.append(f"\n… and {more} more (`kcf diff --format json`)")
    lines += ["", "</details>"]
    return "\n".join(lines)
