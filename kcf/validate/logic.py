"""Description-logic checks: the OWL 2 DL profile (KCF-DL-PROFILE, OWL API) and consistency / unsatisfiable
classes (KCF-INCONSISTENT, KCF-UNSAT) with HermiT, or with OWL RL (owlrl) as a Java-free fallback.

The two Java tools run in parallel (:func:`start_java_checks`, then :func:`finish_java_checks`) so that
their JVM start-up overlaps with the Python checks.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from pathlib import Path

from rdflib import Graph, URIRef
from rdflib.namespace import OWL, RDF, RDFS

from kcf.errors import KcfError
from kcf.validate import java, jvm
from kcf.validate.findings import Finding
from kcf.validate.sources import Locator, Sources, display_path

IRI_IN_TEXT = re.compile(r"<([^<>\s]+)>")
ERROR_NS = "http://www.daml.org/2002/03/agents/agent-ont#"
MAX_EXPLANATIONS = 10  # unsatisfiable classes explained (the others are listed without a justification)
EXPLAIN_SECONDS = 30  # wall-time budget of all justifications together


@dataclass
class JavaRuns:
    """The started Java processes (None when a check is skipped)."""

    profile: jvm.Started | None = None
    hermit: jvm.Started | None = None
    files: list[Path] = field(default_factory=list)


def humanize(name: str) -> str:
    """``UseOfUndeclaredClass`` -> ``use of undeclared class``.

    >>> humanize("UseOfNonSimplePropertyInCardinalityRestriction")
    'use of non simple property in cardinality restriction'
    """
    return re.sub(r"(?<!^)(?=[A-Z])", " ", name).lower()


def compact_axiom(text: str, locator: Locator) -> str:
    """An OWL API axiom string with ``<IRI>`` written ``prefix:local``."""
    return IRI_IN_TEXT.sub(lambda match: locator.compact(match.group(1)), text)


def pellet_unavailable_reason() -> str:
    """Why Pellet cannot run here: owlready2 0.51's Pellet bundle needs a newer Java."""
    return (
        "owlready2's Pellet bundle includes classes compiled for Java 25 (class file 69) and fails on older "
        "Java runtimes with UnsupportedClassVersionError; use --reasoner hermit (default) or owlrl"
    )


def start_java_checks(
    sources: Sources, profile: bool, reasoner: str, cache_dir: Path, owl_profile: str = "DL"
) -> JavaRuns:
    """Compile (at first use) and start the profile and HermiT tools on the parsed ontology files; the profile
    tool checks OWL 2 DL and, for ``owl_profile`` EL, QL or RL, that profile too (KCF-OWL-PROFILE)."""
    runs = JavaRuns(files=sorted(sources.ontology_graphs))
    if not runs.files:
        return runs
    arguments = jvm.map_arguments(sources.import_map) + [str(path.resolve()) for path in runs.files]
    if profile:
        chosen = ["--profile", "DL"] + (["--profile", owl_profile] if owl_profile != "DL" else [])
        runs.profile = jvm.start(java.profile_tool(cache_dir), chosen + arguments)
    if reasoner == "hermit":
        budget = ["--max-explanations", str(MAX_EXPLANATIONS), "--explain-seconds", str(EXPLAIN_SECONDS)]
        runs.hermit = jvm.start(java.hermit_tool(cache_dir), budget + arguments)
    return runs


def finish_java_checks(runs: JavaRuns, sources: Sources) -> tuple[list[Finding], str | None]:
    """Collect the Java tools' output as findings; the second value says why the reasoner's answer was
    dropped (the ontologies are outside OWL 2 DL, where a DL reasoner's answer is undefined), else None."""
    locator = sources.locator()
    findings: list[Finding] = []
    if runs.profile is not None:
        findings += profile_findings(jvm.collect(runs.profile, "OWL API profile check"), locator)
    if runs.hermit is not None:
        records = jvm.collect(runs.hermit, "HermiT")
        if any(f.check == "KCF-DL-PROFILE" for f in findings):
            return findings, "outside OWL 2 DL (see KCF-DL-PROFILE): a DL reasoner's answer is undefined"
        findings += hermit_findings(records, sources, locator)
    return findings, None


def element_fields(iri: str | None, locator: Locator) -> dict[str, object]:
    """The ``element``, ``iri``, ``file`` and ``line`` fields of a finding about ``iri`` ({} for none)."""
    if not iri:
        return {}
    path, line = locator.locate(iri)
    return {
        "element": locator.compact(iri),
        "iri": iri,
        "file": display_path(path) if path else None,
        "line": line,
    }


def profile_findings(records: list[dict[str, object]], locator: Locator) -> list[Finding]:
    """KCF-DL-PROFILE findings (and KCF-SYNTAX for a file the OWL API cannot parse) from ProfileCheck's
    JSON records."""
    findings = []
    for record in records:
        if record["kind"] == "parse-error":
            findings.append(
                Finding(
                    "KCF-SYNTAX",
                    "error",
                    f"the OWL API cannot parse it: {record['message']}",
                    file=display_path(Path(str(record["file"]))),
                    line=record.get("line"),
                )
            )  # type: ignore[arg-type]
        elif record["kind"] == "violation":
            findings.append(violation_finding(record, locator))
    return findings


def violation_finding(record: dict[str, object], locator: Locator) -> Finding:
    """A KCF-DL-PROFILE finding for an OWL 2 DL violation, KCF-OWL-PROFILE for one of the profile chosen by
    ``--profile`` (EL, QL, RL)."""
    profile = str(record.get("profile", "DL"))
    entities = [str(e) for e in record.get("entities", [])]  # type: ignore[union-attr]
    axiom = compact_axiom(str(record.get("axiom", "")), locator)
    message = f"OWL 2 {profile}: {humanize(str(record['type']))}" + (f" in {axiom}" if axiom else "")
    # the offending entity is the first one the OWL API names before the "[axiom in ontology]" part
    named = IRI_IN_TEXT.findall(str(record.get("message", "")).split(" [")[0])
    where = element_fields(next(iter(named), entities[0] if entities else None), locator)
    check = "KCF-DL-PROFILE" if profile == "DL" else "KCF-OWL-PROFILE"
    return Finding(check, "error", message, **where)  # type: ignore[arg-type]


def hermit_findings(records: list[dict[str, object]], sources: Sources, locator: Locator) -> list[Finding]:
    """KCF-INCONSISTENT and KCF-UNSAT findings, with their justifications, from HermitCheck's JSON records.

    Raises:
        KcfError: HermiT reported that it could not reason at all.
    """
    findings = []
    for record in records:
        explanation = tuple(compact_axiom(str(a), locator) for a in record.get("explanation", []))  # type: ignore[union-attr]
        if record["kind"] == "error":
            raise KcfError(f"HermiT could not reason over the ontologies: {record['message']}")
        if record["kind"] == "inconsistent":
            individuals = [str(i) for i in record.get("individuals", [])] or [None]  # type: ignore[union-attr]
            for individual in individuals:
                findings.append(
                    Finding(
                        "KCF-INCONSISTENT",
                        "error",
                        "the ontologies are inconsistent"
                        + (f": no model has {locator.compact(individual)} as stated" if individual else "")
                        + " (HermiT)",
                        explanation=explanation,
                        **element_fields(individual, locator),
                    )
                )  # type: ignore[arg-type]
            findings += disjoint_type_findings(sources.merged(), locator, skip={str(i) for i in individuals})
        elif record["kind"] == "unsatisfiable":
            iri = str(record["class"])
            findings.append(
                Finding(
                    "KCF-UNSAT",
                    "error",
                    f"class {locator.compact(iri)} is unsatisfiable: it can have no member (HermiT)",
                    explanation=explanation,
                    **element_fields(iri, locator),
                )
            )  # type: ignore[arg-type]
    return findings


def superclasses(graph: Graph, cls: URIRef) -> dict[URIRef, tuple[URIRef, ...]]:
    """Every asserted named superclass of ``cls`` (itself included) with the chain that reaches it; follows
    rdfs:subClassOf and the members of an owl:equivalentClass intersection."""
    paths: dict[URIRef, tuple[URIRef, ...]] = {cls: (cls,)}
    stack = [cls]
    while stack:
        current = stack.pop()
        parents = [p for p in graph.objects(current, RDFS.subClassOf) if isinstance(p, URIRef)]
        for equivalent in graph.objects(current, OWL.equivalentClass):
            for members in graph.objects(equivalent, OWL.intersectionOf):
                parents += [m for m in graph.items(members) if isinstance(m, URIRef)]
        for parent in parents:
            if parent not in paths:
                paths[parent] = (*paths[current], parent)
                stack.append(parent)
    return paths


def disjoint_pairs(graph: Graph) -> set[frozenset[URIRef]]:
    """Pairs of named classes declared disjoint (owl:disjointWith, owl:AllDisjointClasses)."""
    pairs = {
        frozenset((a, b))
        for a, b in graph.subject_objects(OWL.disjointWith)
        if isinstance(a, URIRef) and isinstance(b, URIRef)
    }
    for group in graph.subjects(RDF.type, OWL.AllDisjointClasses):
        for members in graph.objects(group, OWL.members):
            items = [m for m in graph.items(members) if isinstance(m, URIRef)]
            pairs |= {frozenset((a, b)) for i, a in enumerate(items) for b in items[i + 1 :]}
    return pairs


def disjoint_type_findings(
    graph: Graph, locator: Locator, skip: frozenset[str] | set[str] = frozenset()
) -> list[Finding]:
    """KCF-INCONSISTENT for every individual asserted (through its classes' superclasses) in two disjoint
    classes, with the chain of subclass axioms as the explanation."""
    pairs = disjoint_pairs(graph)
    findings = []
    individuals = {s for s in graph.subjects(RDF.type, OWL.NamedIndividual) if isinstance(s, URIRef)}
    for individual in sorted(individuals - {URIRef(s) for s in skip}):
        chains: dict[URIRef, tuple[URIRef, ...]] = {}
        for cls in graph.objects(individual, RDF.type):
            if isinstance(cls, URIRef) and cls != OWL.NamedIndividual:
                for superclass, chain in superclasses(graph, cls).items():
                    chains.setdefault(superclass, chain)
        clash = next((pair for pair in sorted(pairs, key=sorted) if pair <= set(chains)), None)
        if clash is None:
            continue
        first, second = sorted(clash)
        explanation = tuple(
            f"{locator.compact(str(individual))} a {' ⊑ '.join(locator.compact(str(c)) for c in chains[c])}"
            for c in (first, second)
        ) + (f"{locator.compact(str(first))} disjoint with {locator.compact(str(second))}",)
        findings.append(
            Finding(
                "KCF-INCONSISTENT",
                "error",
                f"{locator.compact(str(individual))} is a member of the disjoint classes "
                f"{locator.compact(str(first))} "
                f"and {locator.compact(str(second))}",
                explanation=explanation,
                **element_fields(str(individual), locator),
            )
        )  # type: ignore[arg-type]
    return findings


def owlrl_findings(sources: Sources, closure: Graph | None = None) -> list[Finding]:
    """KCF-INCONSISTENT / KCF-UNSAT by the OWL RL closure (owlrl): its clash messages become findings.

    OWL RL only detects a clash that involves individuals; for classes, the asserted hierarchy is searched for
    a class below two disjoint classes (:func:`told_unsatisfiable_findings`); a DL reasoner finds more.
    ``closure``: the merged graph's OWL RL closure, if already made.
    """
    from kcf.semantic.rlclosure import rl_closure

    locator = sources.locator()
    graph = sources.merged()
    closure = rl_closure(graph) if closure is None else closure
    findings: list[Finding] = []
    errors = [
        str(m)
        for node in closure.subjects(RDF.type, URIRef(ERROR_NS + "ErrorMessage"))
        for m in closure.objects(node, URIRef(ERROR_NS + "error"))
    ]
    named = {str(s) for s in graph.subjects(RDF.type, OWL.NamedIndividual)}
    for message in sorted(errors):
        iris = re.findall(r"https?://[^\s,()'\"]+", message)
        individual = next((iri for iri in reversed(iris) if iri in named), iris[-1] if iris else None)
        findings.append(
            Finding(
                "KCF-INCONSISTENT",
                "error",
                f"OWL RL clash: {compact_text(message, locator)}",
                **element_fields(individual, locator),
            )
        )  # type: ignore[arg-type]
    if errors:  # owlrl names the clash, kcf's chain of asserted types explains it
        explained = {f.element: f.explanation for f in disjoint_type_findings(graph, locator)}
        findings = [
            replace(f, explanation=explained[f.element]) if f.element in explained else f for f in findings
        ]
    findings += told_unsatisfiable_findings(graph, locator)
    return findings


def told_unsatisfiable_findings(graph: Graph, locator: Locator) -> list[Finding]:
    """KCF-UNSAT for every named class whose asserted superclasses include two disjoint classes: the part of
    unsatisfiability OWL RL can see without a member (a DL reasoner finds more)."""
    pairs = disjoint_pairs(graph)
    findings = []
    for cls in sorted(c for c in graph.subjects(RDF.type, OWL.Class) if isinstance(c, URIRef)):
        chains = superclasses(graph, cls)
        clash = next((pair for pair in sorted(pairs, key=sorted) if pair <= set(chains)), None)
        if clash is None:
            continue
        first, second = sorted(clash)
        explanation = tuple(
            " ⊑ ".join(locator.compact(str(c)) for c in chains[end]) for end in (first, second)
        )
        explanation += (f"{locator.compact(str(first))} disjoint with {locator.compact(str(second))}",)
        findings.append(
            Finding(
                "KCF-UNSAT",
                "error",
                f"class {locator.compact(str(cls))} is unsatisfiable: it is below the disjoint classes "
                f"{locator.compact(str(first))} and {locator.compact(str(second))} (asserted hierarchy)",
                explanation=explanation,
                **element_fields(str(cls), locator),  # type: ignore[arg-type]
            )
        )
    return findings


def compact_text(text: str, locator: Locator) -> str:
    """``text`` with every http(s) IRI in it written ``prefix:local``."""
    return re.sub(r"https?://[^\s,()'\"]+", lambda m: locator.compact(m.group(0)), text)
