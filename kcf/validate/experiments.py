"""KCF-EXPERIMENT: every experiment file passes the strict schema ``kcf run`` applies.

The schema is :mod:`kcf.config.schema`'s, run by :func:`kcf.config.lint.experiment_errors` (the same models,
checks across keys, messages, files and lines as ``kcf run`` and ``kcf run --dry-run``): a misspelled
``windw:`` is an error here exactly when ``kcf run`` refuses the file. A source-task file beside the
experiments (``experiments/source_2v1.yaml``) is checked as the source-task part of the schema. Names are
not resolved against the ontologies here (that is KCF-MAPPING-GAP's work, and ``kcf run``'s plan).
"""

from __future__ import annotations

from pathlib import Path

from kcf.config.lint import experiment_errors
from kcf.validate.findings import Finding
from kcf.validate.sources import Sources, display_path


def experiment_findings(sources: Sources) -> tuple[list[Finding], set[Path]]:
    """One KCF-EXPERIMENT error per schema error of each experiment file that parsed, and the files that
    have one (the mapping check leaves them out: it would only report their consequences)."""
    findings: list[Finding] = []
    failed: set[Path] = set()
    for path in sorted(sources.experiments):
        errors = experiment_errors(
            sources.texts.get(path, ""), file=str(path), base_dir=path.resolve().parent
        )
        for error in errors:
            message = error.message + (f" ({error.hint})" if error.hint else "")
            findings.append(
                Finding(
                    "KCF-EXPERIMENT",
                    "error",
                    message,
                    element=error.element,
                    file=display_path(Path(error.file)) if error.file else display_path(path),
                    line=error.line,
                )
            )
        if errors:
            failed.add(path)
    unique = {(f.file, f.line, f.element, f.message): f for f in findings}  # a shared source file, once
    return list(unique.values()), failed
