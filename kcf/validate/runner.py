"""Run every check of ``kcf validate`` and return one :class:`~kcf.validate.findings.ValidationReport`.

Order: read and parse everything (KCF-SYNTAX) and follow the imports (KCF-IMPORT); if those found errors, stop
there (the other checks would only report their consequences). Otherwise start the Java tools (OWL 2 DL
profile, HermiT) in the background, run the Python checks meanwhile (domain checks, query checks, SHACL,
mapping gaps), then collect the Java results.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

from kcf.errors import KcfError, QueryError
from kcf.paths import EXPERIMENT_DIR, ONTOLOGY_DIR, QUERY_DIR
from kcf.semantic.rlclosure import rl_closure
from kcf.semantic.rules import query_header, rule_store
from kcf.validate import domain, equivalence, experiments, java, logic, mapping, queries
from kcf.validate.findings import CHECKS, Finding, ValidationReport, sort_findings
from kcf.validate.loading import load_sources
from kcf.validate.severity import apply_severities, skipped_by
from kcf.validate.sources import Sources, display_path, parse_ontology
from kcf.vocabulary import CONSISTENCY_REASONERS, OWL_PROFILES

DEFAULT_PATHS = (ONTOLOGY_DIR, QUERY_DIR, EXPERIMENT_DIR)
SHIPPED_CHECKS = QUERY_DIR / "checks"
SHIPPED_SHAPES = ONTOLOGY_DIR / "shapes.ttl"


def validate(
    paths: Sequence[Path] | Sources | None = None,
    *,
    reasoner: str = "hermit",
    skip: Sequence[str] = (),
    cache_dir: Path = java.DEFAULT_CACHE,
    shipped_checks: Path = SHIPPED_CHECKS,
    shipped_shapes: Path = SHIPPED_SHAPES,
    allow_service: bool = False,
    owl_profile: str = "DL",
    severities: Mapping[str, str] | None = None,
) -> ValidationReport:
    """Validate the ontologies, queries and experiments under ``paths``.

    Args:
        paths: files or folders (default ``ontologies/``, ``queries/``, ``experiments/`` of the project), or
            the files already read by :func:`load_sources` (which takes a size limit and a progress callback).
        reasoner: ``hermit`` (OWL 2 DL, with justifications) or ``owlrl`` (OWL RL); ``pellet`` is refused.
        skip: check identifiers not to run (e.g. ``KCF-DL-PROFILE`` where no JDK is installed).
        cache_dir: where the Java tools are compiled at first use.
        shipped_checks: the shipped ``queries/checks`` folder, always run (a check file of the same name under
            ``paths`` replaces the shipped one).
        shipped_shapes: the SHACL shapes used when ``paths`` hold none.
        allow_service: let a check query's ``SERVICE`` query an http(s) endpoint (refused otherwise: a
            KCF-USER-CHECK error).
        owl_profile: ``DL`` (default); ``EL``, ``QL``, ``RL``: that OWL 2 profile too (KCF-OWL-PROFILE).
        severities: check id -> error/warning/info/skip (:func:`kcf.validate.severity.read_profile_file`).

    Raises:
        KcfError: a path does not exist, the reasoner is unknown or unavailable, a Java tool cannot run.
    """
    start = time.perf_counter()
    severities = dict(severities or {})
    skip = [*skip, *skipped_by(severities)]
    check_options(reasoner, skip, owl_profile)
    sources = paths if isinstance(paths, Sources) else load_sources(list(paths or DEFAULT_PATHS))
    findings: list[Finding] = [f for f in sources.findings if f.check not in skip]
    ran = ["KCF-SYNTAX", "KCF-IMPORT"]
    skipped: dict[str, str] = {}
    blocking = any(f.severity == "error" for f in findings)
    sources = run_schema(sources, skip, ran, skipped, findings)  # does not block the ontology checks
    if blocking or not sources.ontology_graphs:
        findings += run_blocked(sources, blocking, skip, ran, skipped)
    else:
        findings += run_semantic_checks(
            sources, reasoner, set(skip), cache_dir, shipped_checks, shipped_shapes, ran, skipped,
            allow_service=allow_service, owl_profile=owl_profile,
        )
    return make_report(sources, findings, ran, skipped, skip, severities, start)


def make_report(
    sources: Sources,
    findings: list[Finding],
    ran: list[str],
    skipped: dict[str, str],
    skip: Sequence[str],
    severities: Mapping[str, str],
    start: float,
) -> ValidationReport:
    """The report: the findings of the checks not skipped, at the profile file's severities."""
    return ValidationReport(
        findings=sort_findings(apply_severities((f for f in findings if f.check not in skip), severities)),
        checks_run=tuple(c for c in dict.fromkeys(ran) if c not in skip),
        skipped={**skipped, **{c: "--profile-file" if c in severities else "--skip" for c in skip}},
        files=tuple(display_path(p) for p in sources.texts),
        elapsed_s=time.perf_counter() - start,
    )


def run_schema(
    sources: Sources, skip: Sequence[str], ran: list[str], skipped: dict[str, str], findings: list[Finding]
) -> Sources:
    """KCF-EXPERIMENT over the experiment files (appended to ``findings``); the sources with the files that
    failed it left out of the later experiment checks (KCF-MAPPING-GAP would report their consequences)."""
    if not sources.experiments:
        skipped["KCF-EXPERIMENT"] = "no experiment file given"
        return sources
    if "KCF-EXPERIMENT" in skip:
        return sources
    ran.append("KCF-EXPERIMENT")
    schema_findings, failed = experiments.experiment_findings(sources)
    findings += schema_findings
    passed = {path: doc for path, doc in sources.experiments.items() if path not in failed}
    return dataclasses.replace(sources, experiments=passed)


def run_blocked(
    sources: Sources, blocking: bool, skip: Sequence[str], ran: list[str], skipped: dict[str, str]
) -> list[Finding]:
    """After syntax or import errors (``blocking``), or without an ontology file: every later check is
    skipped with the reason, but experiments given alone still get their mapping check."""
    reason = "syntax or import errors: fix them first" if blocking else "no ontology file given"
    skipped.update({check: reason for check in CHECKS if check not in ran and check not in skipped})
    if blocking or not sources.experiments or "KCF-MAPPING-GAP" in skip:
        return []
    # experiments alone: their mappings resolve on the ontology folder each names (or kcf's default)
    del skipped["KCF-MAPPING-GAP"]
    return run_mapping(sources, ran, skipped)


def check_options(reasoner: str, skip: Sequence[str], owl_profile: str = "DL") -> None:
    """KcfError (a usage error) for an unknown or unavailable reasoner or OWL profile, or an unknown check in
    ``skip``."""
    if owl_profile not in OWL_PROFILES:
        raise KcfError(f"unknown OWL 2 profile {owl_profile!r}; known: {', '.join(OWL_PROFILES)}")
    if reasoner not in CONSISTENCY_REASONERS:
        raise KcfError(f"unknown reasoner {reasoner!r}; known: {', '.join(CONSISTENCY_REASONERS)}")
    if reasoner == "pellet":
        raise KcfError("--reasoner pellet is not available: " + logic.pellet_unavailable_reason())
    unknown = sorted(set(skip) - set(CHECKS))
    if unknown:
        raise KcfError(f"unknown check {', '.join(unknown)} in --skip; known: {', '.join(CHECKS)}")


def run_semantic_checks(
    sources: Sources,
    reasoner: str,
    skip: set[str],
    cache_dir: Path,
    shipped_checks: Path,
    shipped_shapes: Path,
    ran: list[str],
    skipped: dict[str, str],
    allow_service: bool = False,
    owl_profile: str = "DL",
) -> list[Finding]:
    """Every check after syntax and imports; appends to ``ran`` and ``skipped``."""
    owl_profile = "DL" if "KCF-OWL-PROFILE" in skip else owl_profile
    runs = start_java(sources, reasoner, skip, cache_dir, owl_profile)
    findings: list[Finding] = []
    try:
        graph = sources.merged()
        locator = sources.locator()
        closure = functools.cache(lambda: rl_closure(graph))  # made once, if a check needs it
        python_checks: list[tuple[str, Callable[[], list[Finding]]]] = [
            ("KCF-AGENT-ACTIONS", lambda: domain.check_agent_actions(graph, locator)),
            ("KCF-SLOTS", lambda: domain.check_slots(graph, locator)),
            ("KCF-CYCLE", lambda: domain.check_cycles(graph, locator)),
            ("KCF-INFERRED-EQUIVALENT", lambda: equivalence.inferred_findings(graph, locator, closure())),
        ]
        for check, run in (c for c in python_checks if c[0] not in skip):
            ran.append(check)
            findings += run()
        findings += run_query_checks(sources, graph, shipped_checks, ran, allow_service)
        findings += run_shacl(sources, graph, shipped_shapes, ran, skipped)
        findings += run_mapping(sources, ran, skipped)
        if reasoner == "owlrl":
            findings += logic.owlrl_findings(sources, closure())
        java_findings, dropped = logic.finish_java_checks(runs, sources)
        findings += java_findings
    finally:
        for started in (runs.profile, runs.hermit):
            if started is not None:
                started.abandon()
    if "KCF-DL-PROFILE" not in skip:
        ran.append("KCF-DL-PROFILE")
    if owl_profile != "DL":
        ran.append("KCF-OWL-PROFILE")
    if dropped:
        skipped.update({"KCF-INCONSISTENT": dropped, "KCF-UNSAT": dropped})
    else:
        ran += ["KCF-INCONSISTENT", "KCF-UNSAT"]
    return findings


def start_java(
    sources: Sources, reasoner: str, skip: set[str], cache_dir: Path, owl_profile: str
) -> logic.JavaRuns:
    """The OWL API profile check (unless skipped) and HermiT (unless the reasoner is another or both its
    checks are skipped), started in the background."""
    return logic.start_java_checks(
        sources,
        profile="KCF-DL-PROFILE" not in skip or owl_profile != "DL",
        reasoner=reasoner if not {"KCF-INCONSISTENT", "KCF-UNSAT"} <= skip else "none",
        cache_dir=cache_dir,
        owl_profile=owl_profile,
    )


def run_query_checks(
    sources: Sources, graph: object, shipped_checks: Path, ran: list[str], allow_service: bool = False
) -> list[Finding]:
    """The check queries (shipped, and the validated folders' ``checks/*.rq``); a check file that cannot run
    (bad header, refused by :mod:`kcf.semantic.sandbox`: an update, a SERVICE, a FROM beyond the loaded
    graphs; not a SELECT or ASK, evaluation error) is a KCF-USER-CHECK error naming it, and the other checks
    still run."""
    from kcf.semantic.sparql import read_query_text

    locator = sources.locator()
    store = rule_store(graph)  # type: ignore[arg-type]
    findings: list[Finding] = []
    for path in queries.check_query_paths(sources.check_queries, shipped_checks):
        try:
            text = sources.queries.get(path) or read_query_text(path)
            ran.append(query_header(text).get("id", "KCF-USER-CHECK"))
            findings += queries.run_check_query(
                path, text, graph, locator, allow_service=allow_service, store=store  # type: ignore[arg-type]
            )
        except QueryError as error:
            message = f"the check query cannot run: {error.message}"
            where = {"file": display_path(path), "line": error.line}
            findings.append(Finding("KCF-USER-CHECK", "error", message, **where))  # type: ignore[arg-type]
    ran.append("KCF-USER-CHECK")
    return findings


def run_shacl(
    sources: Sources, graph: object, shipped_shapes: Path, ran: list[str], skipped: dict[str, str]
) -> list[Finding]:
    """KCF-SHACL: the validated folders' shapes files, else the shipped ``ontologies/shapes.ttl``."""
    shapes = dict(sources.shapes_graphs)
    if not shapes and shipped_shapes.is_file():
        extra = Sources()
        parsed = parse_ontology(extra, shipped_shapes)
        if parsed is not None:
            shapes[shipped_shapes] = parsed
    if not shapes:
        skipped["KCF-SHACL"] = "no SHACL shapes file"
        return []
    ran.append("KCF-SHACL")
    locator = sources.locator()
    findings: list[Finding] = []
    for path, shapes_graph in sorted(shapes.items()):
        findings += queries.shacl_findings(graph, shapes_graph, locator, path)  # type: ignore[arg-type]
    return findings


def run_mapping(sources: Sources, ran: list[str], skipped: dict[str, str]) -> list[Finding]:
    """KCF-MAPPING-GAP over the experiment files (skipped when none was given)."""
    if not sources.experiments:
        skipped["KCF-MAPPING-GAP"] = "no experiment file given"
        return []
    ran.append("KCF-MAPPING-GAP")
    folders = sorted({path.parent for path in sources.ontology_graphs}, key=lambda p: (len(p.parts), str(p)))
    return mapping.mapping_gap_findings(
        sources.experiments, sources.locator(), folders[0] if folders else None
    )
