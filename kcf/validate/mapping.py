"""KCF-MAPPING-GAP: every transfer direction of ``experiments/*.yaml`` resolves a source for every target
action and state slot, unless the experiment says ``allow_gaps: true``.

The experiment files are read leniently here (their full schema is :mod:`kcf.config.schema`'s job): ``source``
is an inline mapping or the path of a YAML file (relative to the experiment) with ``task`` and ``hunters``;
``target`` has ``task`` and ``hunters``; each ``transfer`` entry names a ``target`` and ``source`` hunter by
position (or by agent name); ``ontology`` (relative to the file) picks the ontology folder. The mapping itself
is resolved by the OITM of :mod:`kcf.semantic.oitm`, exactly as an experiment run resolves it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from kcf.config.yamlfile import YamlLocator, read_yaml
from kcf.errors import KcfError
from kcf.validate.findings import Finding
from kcf.validate.sources import Locator, display_path


def yaml_line(text: str, keys: list[str | int]) -> int | None:
    """1-based line of a key path in a YAML text (None if absent or unreadable)."""
    return YamlLocator(text).line(keys)


def pick(hunters: list[str], which: Any) -> str:
    """The hunter at position ``which`` of ``hunters``, or the one named ``which``; KcfError otherwise."""
    if isinstance(which, int) and 0 <= which < len(hunters):
        return hunters[which]
    if isinstance(which, str) and which in hunters:
        return which
    raise KcfError(f"no hunter {which!r} among {hunters}")


def directions(document: dict[str, Any], path: Path) -> list[tuple[int, str, str, str, str]]:
    """(transfer entry number, source agent, target agent, source task, target task) for every direction.

    Raises:
        KcfError: the document's ``source``, ``target`` or ``transfer`` does not have the shape described
            above (the message names the key).
    """
    source = document.get("source")
    if isinstance(source, str):
        _, source = read_yaml(path.parent / source)  # bounded, as every YAML file kcf reads
    source_hunters, source_task = task_and_hunters(source, "source")
    target_hunters, target_task = task_and_hunters(document.get("target"), "target")
    transfers = document.get("transfer") or []
    if not isinstance(transfers, list):
        raise KcfError("transfer must be a list of {target: ..., source: ...} entries")
    found = []
    for number, entry in enumerate(transfers):
        if not isinstance(entry, dict):
            raise KcfError(f"transfer entry {number} must be a mapping {{target: ..., source: ...}}")
        sources = entry.get("source")
        for one in sources if isinstance(sources, list) else [sources]:
            target = pick(target_hunters, entry.get("target"))
            found.append((number, pick(source_hunters, one), target, source_task, target_task))
    return found


def task_and_hunters(part: object, key: str) -> tuple[list[str], str]:
    """The ``hunters`` list and ``task`` name of the experiment's ``source`` or ``target`` part."""
    if not isinstance(part, dict) or not isinstance(part.get("hunters", []), list):
        raise KcfError(f"{key} must be a mapping with task: NAME and hunters: [AGENT, ...]")
    return [str(hunter) for hunter in part.get("hunters", [])], str(part.get("task"))


def mapping_gap_findings(
    experiments: dict[Path, object], locator: Locator, default_ontology: Path | None
) -> list[Finding]:
    """One KCF-MAPPING-GAP finding per unmatched target action or slot of each configured direction
    (severity info when the experiment allows gaps)."""
    from kcf.semantic.oitm import load_knowledge_base

    bases: dict[tuple[Path | None, str], Any] = {}
    findings: list[Finding] = []
    for path, document in sorted(experiments.items()):
        if not isinstance(document, dict) or not document.get("transfer"):
            continue
        text = locator.texts.get(path, "")
        allow = bool(document.get("allow_gaps", False))
        folder = (
            (path.parent / str(document["ontology"])).resolve()
            if document.get("ontology")
            else default_ontology
        )
        try:
            reasoner = str(document.get("reasoner", "owlrl"))
            if (folder, reasoner) not in bases:
                bases[folder, reasoner] = load_knowledge_base(folder, reasoner=reasoner)  # type: ignore[arg-type]
            base = bases[folder, reasoner]
            for number, source_agent, target_agent, source_task, target_task in directions(document, path):
                mapping = base.resolve(source_agent, target_agent, source_task, target_task)
                line = yaml_line(text, ["transfer", number])
                findings += gaps(mapping, base, locator, display_path(path), line, allow)
        except (KcfError, OSError) as error:
            findings.append(
                Finding(
                    "KCF-MAPPING-GAP",
                    "error",
                    f"cannot resolve the transfer mappings: {error}",
                    file=display_path(path),
                    line=yaml_line(text, ["transfer"]),
                )
            )
    return findings


def gaps(
    mapping: Any, base: Any, locator: Locator, file: str, line: int | None, allow: bool
) -> list[Finding]:
    """Findings for the unmatched targets of one resolved mapping (elements named by IRI when known)."""
    direction = (
        f"{mapping.source_agent}@{mapping.source_task} -> {mapping.target_agent}@{mapping.target_task}"
    )
    severity = "info" if allow else "error"
    iris = {a.name: a.iri for a in base.agent(mapping.target_agent).actions}
    iris.update({s.name: s.iri for s in base.task(mapping.target_task).slots})
    findings = []
    tops = {"action": "kcf:Action", "state slot": "kcf:StateVariable"}
    for kind, matches in (("action", mapping.action_matches), ("state slot", mapping.slot_matches)):
        for match in matches:
            if match.sources and match.level != 1:
                continue
            if not match.sources:
                what = f"maps to no source {kind}"
            else:
                what = (
                    f"meets the source {kind}s only at the top class {tops[kind]} (no shared class below "
                    f"it): the transfer would average all {len(match.sources)} source values"
                )
            iri = iris.get(match.target)
            findings.append(
                Finding(
                    "KCF-MAPPING-GAP",
                    severity,  # type: ignore[arg-type]
                    f"{direction}: target {kind} {match.target} {what}"
                    + (" (allowed: allow_gaps is true)" if allow else ""),
                    element=locator.compact(iri) if iri else match.target,
                    iri=iri,
                    file=file,
                    line=line,
                )
            )
    return findings
