"""What a validation run finds: :class:`Finding`, the catalogue of checks, and :class:`ValidationReport`.

Every check has an identifier (``KCF-SYNTAX``, ``KCF-UNSAT``...), a default severity, a one-line description
and a hint on how to fix it (the table in docs/validate.md is this catalogue).

>>> finding = Finding("KCF-LABEL", "error", "no rdfs:label", element="act:hunter9_jump",
...                   file="ontologies/actions.ttl", line=12)
>>> finding.location
'ontologies/actions.ttl:12'
>>> report = ValidationReport(findings=(finding,), checks_run=("KCF-LABEL", "KCF-CYCLE"))
>>> report.counts()
{'error': 1, 'warning': 0, 'info': 0}
>>> report.exit_code(fail_on="error"), report.exit_code(fail_on="warning")
(1, 1)
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Literal

from kcf.vocabulary import CATALOG_NAME

Severity = Literal["error", "warning", "info"]
SEVERITY_RANK: dict[str, int] = {"info": 0, "warning": 1, "error": 2}


@dataclass(frozen=True)
class CheckInfo:
    """One kind of check: identifier, default severity, what it verifies and how to fix a finding."""

    check_id: str
    severity: Severity
    what: str
    fix: str


CHECKS: dict[str, CheckInfo] = {
    info.check_id: info
    for info in (
        CheckInfo(
            "KCF-SYNTAX",
            "error",
            "every ontology file (.ttl/.owl/.rdf/.owx/..., parsed by its content), .rq query, catalog and "
            "experiment file parses",
            "fix the file at the line given (Protégé: reopen the file and read its parser message)",
        ),
        CheckInfo(
            "KCF-IMPORT",
            "error",
            f"every owl:imports resolves offline through ontologies/{CATALOG_NAME}",
            f'add <uri name="IRI" uri="file.ttl"/> to {CATALOG_NAME} or fix the imported IRI',
        ),
        CheckInfo(
            "KCF-DL-PROFILE",
            "error",
            "the ontologies are in the OWL 2 DL profile (OWL API OWL2DLProfile)",
            "declare the entity, or remove the construct DL reasoners cannot handle",
        ),
        CheckInfo(
            "KCF-OWL-PROFILE",
            "error",
            "with --profile EL, QL or RL: the ontologies are in that OWL 2 profile too (OWL API "
            "OWL2ELProfile, OWL2QLProfile, OWL2RLProfile)",
            "rewrite the axiom within the profile (e.g. OWL 2 RL: no intersection on the superclass side)",
        ),
        CheckInfo(
            "KCF-INCONSISTENT",
            "error",
            "the ontologies are consistent (DL reasoner)",
            "remove one axiom of the explanation (e.g. one of two disjoint types of the individual)",
        ),
        CheckInfo(
            "KCF-UNSAT",
            "error",
            "no class is unsatisfiable (DL reasoner)",
            "remove one axiom of the explanation (e.g. a subclass axiom under two disjoint classes)",
        ),
        CheckInfo(
            "KCF-ACTION-CLASS",
            "error",
            "every concrete action is typed by an abstract action class (a subclass of kcf:Action)",
            "add rdf:type act:MoveFront (or another action class) to the action",
        ),
        CheckInfo(
            "KCF-ACTION-DISPLACEMENT",
            "error",
            "every concrete action has one integer kcf:dx and kcf:dy, and its classes and its displacement "
            "agree both ways (dy > 0 iff act:MoveFront, ..., (0, 0) iff act:Stay)",
            "add kcf:dx and kcf:dy (cells, x = right, y = front), or fix the type or the sign",
        ),
        CheckInfo(
            "KCF-SLOT-KIND",
            "error",
            "every state slot's class agrees with its kcf:slotKind (self: st:SelfLocation, hunter: "
            "st:CooperativeAgentCoordinates, prey: st:PreyCoordinates)",
            "type the slot by its kind's class, or fix its kcf:slotKind",
        ),
        CheckInfo(
            "KCF-UNDECLARED-CLASS",
            "error",
            "every rdf:type is a declared class (owl:Class) or an OWL/RDF/RDFS/SHACL term",
            "fix the misspelt type, or declare the class",
        ),
        CheckInfo(
            "KCF-AGENT-ACTIONS",
            "error",
            "every agent type has a name, a sight range and a complete "
            "action set (kcf:actionIndex 0..n-1, each once)",
            "give each kcf:hasAction action a distinct kcf:actionIndex from 0 to n-1",
        ),
        CheckInfo(
            "KCF-SLOTS",
            "error",
            "every task has complete state slots: self at index 0, one slot per other "
            "hunter and per prey, indexes 0..n-1 and ordinals 0..k-1",
            "add or renumber the task's kcf:hasSlot individuals",
        ),
        CheckInfo(
            "KCF-CYCLE",
            "error",
            "no cycle in the rdfs:subClassOf hierarchy (levels must be finite)",
            "remove one rdfs:subClassOf of the cycle (use owl:equivalentClass if they are the same)",
        ),
        CheckInfo(
            "KCF-INFERRED-EQUIVALENT",
            "warning",
            "no two named classes are equivalent after the OWL RL closure (each a subclass of the other) "
            "unless asserted so (owl:equivalentClass); an asserted subclass cycle is KCF-CYCLE's",
            "remove the axiom that makes the narrower class collapse onto the other (often an owl:unionOf "
            "holding its parent), or assert owl:equivalentClass if they are the same",
        ),
        CheckInfo(
            "KCF-LABEL",
            "error",
            "every class, property and individual has an rdfs:label",
            'add rdfs:label "..."@en (Protégé: Annotations, +)',
        ),
        CheckInfo(
            "KCF-COMMENT",
            "warning",
            "every class, property and individual has an rdfs:comment",
            'add rdfs:comment "..."@en',
        ),
        CheckInfo(
            "KCF-DUPLICATE-LABEL",
            "error",
            "no two entities share an rdfs:label (same text and language; ROBOT duplicate_label)",
            "give each entity its own label",
        ),
        CheckInfo(
            "KCF-MULTIPLE-LABELS",
            "error",
            "no entity has two rdfs:label values in one language (ROBOT multiple_labels)",
            "keep one label per language (another name is a skos:altLabel)",
        ),
        CheckInfo(
            "KCF-WHITESPACE",
            "warning",
            "no label or annotation value has leading, trailing or double whitespace "
            "(ROBOT annotation_whitespace)",
            "remove the extra spaces",
        ),
        CheckInfo(
            "KCF-ONTOLOGY-METADATA",
            "warning",
            "every ontology has a dcterms:title, dcterms:description, dcterms:license and owl:versionIRI",
            'add dcterms:title "..."@en (Protégé: Active ontology, Annotations) and the others',
        ),
        CheckInfo(
            "KCF-DEPRECATED-REFERENCE",
            "error",
            "no entity uses an entity marked owl:deprecated true (as a type, superclass, property or value)",
            "use the deprecated entity's replacement",
        ),
        CheckInfo(
            "KCF-DOMAIN-RANGE",
            "warning",
            "every object and datatype property has an rdfs:domain and an rdfs:range (OOPS! P11), except the "
            "eight kcf core properties waived on purpose (docs/validate.md, Waivers)",
            "add the rdfs:domain / rdfs:range, unless it would type every subject (then waive it)",
        ),
        CheckInfo(
            "KCF-EXPERIMENT",
            "error",
            "every experiment (and source-task) YAML file passes the strict schema kcf run applies "
            "(known keys, types, ranges, directions within the hunter lists)",
            "fix the key at the line given (an unknown key names the near match)",
        ),
        CheckInfo(
            "KCF-MAPPING-GAP",
            "error",
            "every transfer direction in experiments/*.yaml maps every target "
            "action and state slot to a source (unless the experiment allows gaps)",
            "type the action/slot by a class the source agent also uses, or set allow_gaps: true",
        ),
        CheckInfo(
            "KCF-SHACL",
            "error",
            "the SHACL shapes of ontologies/shapes.ttl hold (pySHACL)",
            "give the focus node the value the shape's message asks for",
        ),
        CheckInfo(
            "KCF-USER-CHECK",
            "error",
            "every query in queries/checks/*.rq returns no row (as ROBOT verify)",
            "fix the element the row names, or the query",
        ),
    )
}


@dataclass(frozen=True)
class Finding:
    """One problem found.

    Attributes:
        check: the check identifier (a key of :data:`CHECKS`, or the ``# id:`` of a query check).
        severity: ``error``, ``warning`` or ``info``.
        message: what is wrong, in one sentence.
        element: the element concerned, compact (``act:hunter1_front``), if any.
        file: the file concerned (relative to the working directory when possible), if any.
        line: the 1-based line in ``file``, if known.
        iri: the element's full IRI, if it has one.
        explanation: axioms or facts explaining the finding (a reasoner justification, a cycle), if any.
    """

    check: str
    severity: Severity
    message: str
    element: str | None = None
    file: str | None = None
    line: int | None = None
    iri: str | None = None
    explanation: tuple[str, ...] = ()

    @property
    def location(self) -> str:
        """``file:line``, ``file`` or ``''``."""
        if not self.file:
            return ""
        return f"{self.file}:{self.line}" if self.line else self.file

    def to_dict(self) -> dict[str, object]:
        """A JSON-ready dict (None fields kept, so the keys are always the same)."""
        return {
            "check": self.check,
            "severity": self.severity,
            "message": self.message,
            "element": self.element,
            "iri": self.iri,
            "file": self.file,
            "line": self.line,
            "explanation": list(self.explanation),
        }


@dataclass(frozen=True)
class ValidationReport:
    """The result of :func:`kcf.validate.validate`: the findings and which checks ran.

    Attributes:
        findings: every finding, sorted by file, line, check.
        checks_run: identifiers of the checks that ran (a check with no finding passed).
        skipped: check identifier -> why it did not run (e.g. "syntax errors first").
        files: the files that were read.
        elapsed_s: wall time of the run in seconds.
    """

    findings: tuple[Finding, ...] = ()
    checks_run: tuple[str, ...] = ()
    skipped: dict[str, str] = field(default_factory=dict)
    files: tuple[str, ...] = ()
    elapsed_s: float = 0.0

    def counts(self) -> dict[str, int]:
        """Number of findings per severity."""
        counts = {"error": 0, "warning": 0, "info": 0}
        for finding in self.findings:
            counts[finding.severity] += 1
        return counts

    def failing(self, fail_on: Severity = "error") -> list[Finding]:
        """The findings at or above ``fail_on``."""
        threshold = SEVERITY_RANK[fail_on]
        return [f for f in self.findings if SEVERITY_RANK[f.severity] >= threshold]

    def exit_code(self, fail_on: Severity = "error") -> int:
        """0 when nothing at or above ``fail_on`` was found, else 1 (2 is for errors raised earlier)."""
        return 1 if self.failing(fail_on) else 0

    def by_check(self) -> dict[str, list[Finding]]:
        """Findings grouped by check identifier, every check that ran present (possibly empty)."""
        groups: dict[str, list[Finding]] = {check: [] for check in self.checks_run}
        for finding in self.findings:
            groups.setdefault(finding.check, []).append(finding)
        return groups


def sort_findings(findings: Iterable[Finding]) -> tuple[Finding, ...]:
    """Findings in a stable, readable order: by file, line, check, element."""
    return tuple(
        sorted(findings, key=lambda f: (f.file or "~", f.line or 0, f.check, f.element or "", f.message))
    )
