"""Every justification of an inconsistency or an unsatisfiable class (``kcf explain --unsat/--inconsistent``).

``kcf validate`` shows one justification per problem; :func:`find_justifications` asks HermitCheck for up to
``maximum`` of them (``--justifications``: Reiter's hitting-set tree over QuickXplain, bounded by the
wall-time budget), through the same loader, tool and JVM runner as ``kcf validate``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from kcf.errors import KcfError
from kcf.validate import java, jvm
from kcf.validate.logic import MAX_EXPLANATIONS, compact_axiom

#: The wall-time budget of all the justifications together, in seconds.
JUSTIFY_SECONDS = 60


@dataclass(frozen=True)
class Problem:
    """An inconsistency (``element`` None) or an unsatisfiable class, and its justifications.

    Attributes:
        kind: ``inconsistent`` or ``unsatisfiable``.
        element: the unsatisfiable class (``prefix:local``), None for an inconsistency.
        justifications: each a minimal set of axioms (OWL API functional syntax, IRIs compacted) with the
            problem; empty when the budget ran out before the first.
    """

    kind: str
    element: str | None
    justifications: tuple[tuple[str, ...], ...]


def find_justifications(
    directory: Path, maximum: int, cache_dir: Path = java.DEFAULT_CACHE, seconds: int = JUSTIFY_SECONDS
) -> list[Problem]:
    """Up to ``maximum`` justifications of each problem HermiT finds in the ontologies of ``directory``.

    Raises:
        KcfError: an unreadable folder, no Java, or HermiT could not reason at all.
    """
    from kcf.validate.loading import load_sources

    if maximum < 1:
        raise KcfError(f"--max must be at least 1, not {maximum}")
    sources = load_sources([directory])
    files = sorted(sources.ontology_graphs)
    if not files:
        raise KcfError(f"no ontology file in {directory}")
    budget = ["--max-explanations", str(MAX_EXPLANATIONS), "--explain-seconds", str(seconds)]
    arguments = budget + ["--justifications", str(maximum)]
    arguments += jvm.map_arguments(sources.import_map) + [str(path.resolve()) for path in files]
    records = jvm.collect(jvm.start(java.hermit_tool(cache_dir), arguments), "HermiT")
    locator = sources.locator()
    problems = []
    for record in records:
        if record["kind"] == "error":
            raise KcfError(f"HermiT could not reason over the ontologies: {record['message']}")
        if record["kind"] in ("inconsistent", "unsatisfiable"):
            found = record.get("explanations", [record.get("explanation", [])])
            justifications = tuple(
                tuple(compact_axiom(str(axiom), locator) for axiom in why)
                for why in found  # type: ignore[union-attr]
                if why
            )
            element = locator.compact(str(record["class"])) if record["kind"] == "unsatisfiable" else None
            problems.append(Problem(str(record["kind"]), element, justifications))
    return problems
