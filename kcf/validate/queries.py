"""Query checks (``queries/checks/*.rq``, as ROBOT ``verify``: any row returned is a violation) and the SHACL
shapes of ``ontologies/shapes.ttl`` (pySHACL).

A check query may start with header comments that name its check and severity::

    # id: KCF-ACTION-CLASS
    # severity: error
    # title: concrete action without an abstract action class

Without ``# id:`` the check is ``KCF-USER-CHECK``; without ``# severity:`` it is an error; ``# enforce: load``
marks a rule the readers enforce too (:mod:`kcf.semantic.rules`, which runs every check for both). The row's
``?element`` (or its first variable) is the element reported, ``?message`` (if selected) the message; every
other bound variable is appended to the message. The shared ``queries/prefixes.rq`` is prepended, as for every
kcf query.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rdflib import BNode, Graph, Literal, URIRef
from rdflib.namespace import RDF

from kcf.semantic.rules import Violation, run_rule
from kcf.validate.findings import Finding
from kcf.validate.sources import SHACL, Locator, display_path, query_with_prefixes


def term_text(term: object, locator: Locator) -> str:
    """An RDF term for a message: a compact IRI, ``[]`` for a blank node, a literal's text."""
    if isinstance(term, URIRef):
        return locator.compact(str(term))
    if isinstance(term, BNode):
        return "[]"
    return str(term)


def datatype_text(term: object, locator: Locator) -> str:
    """`` of type xsd:integer`` for a typed literal, `` (a language-tagged string)``, else nothing: a SHACL
    datatype violation then says which datatype it found beside the one expected.

    >>> datatype_text(Literal(0), Locator({}))
    ' of type xsd:integer'
    """
    if not isinstance(term, Literal):
        return ""
    if term.language:
        return f" of type rdf:langString (@{term.language})"
    datatype = term.datatype or "http://www.w3.org/2001/XMLSchema#string"
    return f" of type {locator.compact(str(datatype))}"


def run_check_query(
    path: Path, text: str, graph: Graph, locator: Locator, *, allow_service: bool = False, store: Any = None
) -> list[Finding]:
    """Run one check query over ``graph`` through the function the readers use
    (:func:`kcf.semantic.rules.run_rule`; ``store``: the graph in Oxigraph, made once for every check), one
    finding per violation.

    Raises:
        QueryError: a bad ``# severity:`` header, a query refused by the sandbox, a CONSTRUCT/DESCRIBE query,
            or a failure while evaluating.
    """
    full, _ = query_with_prefixes(path, text)
    prefixes = full[: len(full) - len(text)]
    violations = run_rule(path, text, graph, prefixes, allow_service=allow_service, store=store)
    return [violation_finding(violation, path, locator) for violation in violations]


def violation_finding(violation: Violation, path: Path, locator: Locator) -> Finding:
    """The finding for one violation: its element located (file, line), the extra variables appended to the
    message as ``name=value``."""
    message = violation.message
    extras = [f"{name}={term_text(value, locator)}" for name, value in violation.extras]
    if extras:
        message += f" ({', '.join(extras)})"
    element = violation.element
    where: dict[str, object] = {"file": display_path(path)}
    if isinstance(element, URIRef):
        found, line = locator.locate(str(element))
        where = {
            "element": locator.compact(str(element)),
            "iri": str(element),
            "file": display_path(found) if found else display_path(path),
            "line": line,
        }
    elif element is not None:
        where["element"] = term_text(element, locator)
    return Finding(violation.check, violation.severity, f"{message} [{path.name}]", **where)  # type: ignore[arg-type]


def check_query_paths(given: list[Path], shipped_dir: Path) -> list[Path]:
    """The shipped check queries, with a given file of the same name replacing the shipped one."""
    chosen = {path.name: path for path in sorted(shipped_dir.glob("*.rq"))} if shipped_dir.is_dir() else {}
    for path in given:
        chosen[path.name] = path
    return [chosen[name] for name in sorted(chosen)]


def shacl_findings(data: Graph, shapes: Graph, locator: Locator, shapes_file: Path) -> list[Finding]:
    """KCF-SHACL: pySHACL's results (sh:Violation = error, sh:Warning = warning, sh:Info = info)."""
    import pyshacl

    _, results, _ = pyshacl.validate(
        data, shacl_graph=shapes, inference="none", advanced=True, allow_warnings=True, allow_infos=True
    )
    severity_of = {
        URIRef(SHACL + "Violation"): "error",
        URIRef(SHACL + "Warning"): "warning",
        URIRef(SHACL + "Info"): "info",
    }
    findings = []
    for result in results.subjects(RDF.type, URIRef(SHACL + "ValidationResult")):
        focus = results.value(result, URIRef(SHACL + "focusNode"))
        path = results.value(result, URIRef(SHACL + "resultPath"))
        message = results.value(result, URIRef(SHACL + "resultMessage"))
        severity = severity_of.get(results.value(result, URIRef(SHACL + "resultSeverity")), "error")  # type: ignore[arg-type]
        text = str(message) if isinstance(message, Literal) else "violates a shape"
        value = results.value(result, URIRef(SHACL + "value"))
        if value is not None and value != focus:
            text += f" (found {term_text(value, locator)!r}{datatype_text(value, locator)})"
        if isinstance(path, URIRef) and not text.startswith(locator.compact(str(path))):
            text = f"{locator.compact(str(path))}: {text}"
        where: dict[str, object] = {"file": display_path(shapes_file)}
        if isinstance(focus, URIRef):
            found, line = locator.locate(str(focus))
            where = {
                "element": locator.compact(str(focus)),
                "iri": str(focus),
                "file": display_path(found) if found else None,
                "line": line,
            }
        findings.append(Finding("KCF-SHACL", severity, text, **where))  # type: ignore[arg-type]
    return findings
