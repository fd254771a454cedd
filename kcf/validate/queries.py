"""Query checks (``queries/checks/*.rq``, as ROBOT ``verify``: any row returned is a violation) and the SHACL
shapes of ``ontologies/shapes.ttl`` (pySHACL).

A check query may start with header comments that name its check and severity::

    # id: KCF-ACTION-CLASS
    # severity: error
    # title: concrete action without an abstract action class

Without ``# id:`` the check is ``KCF-USER-CHECK``; without ``# severity:`` it is an error. The row's
``?element`` (or its first variable) is the element reported, ``?message`` (if selected) the message; every
other bound variable is appended to the message. The shared ``queries/prefixes.rq`` is prepended, as for every
kcf query.
"""

from __future__ import annotations

import re
from pathlib import Path

from rdflib import BNode, Graph, Literal, URIRef
from rdflib.namespace import RDF

from kcf.errors import QueryError
from kcf.semantic.sandbox import run_sandboxed
from kcf.semantic.sparql import parse_query_text
from kcf.validate.findings import Finding
from kcf.validate.sources import SHACL, Locator, display_path, query_with_prefixes

HEADER = re.compile(r"^#\s*(id|severity|title)\s*:\s*(.+?)\s*$", re.MULTILINE)
SEVERITIES = ("error", "warning", "info")


def query_header(text: str) -> dict[str, str]:
    """The ``# key: value`` header of a check query.

    >>> query_header("# id: KCF-LABEL\\n# severity: warning\\nSELECT ...")
    {'id': 'KCF-LABEL', 'severity': 'warning'}
    """
    return {key: value for key, value in HEADER.findall(text)}


def term_text(term: object, locator: Locator) -> str:
    """An RDF term for a message: a compact IRI, ``[]`` for a blank node, a literal's text."""
    if isinstance(term, URIRef):
        return locator.compact(str(term))
    if isinstance(term, BNode):
        return "[]"
    return str(term)


def run_check_query(
    path: Path, text: str, graph: Graph, locator: Locator, *, allow_service: bool = False
) -> list[Finding]:
    """Run one check query over ``graph``: a SELECT gives one finding per returned row, an ASK one finding
    when it answers true. It runs inside the rules of :mod:`kcf.semantic.sandbox`: no update, no FROM beyond
    the loaded graphs, no SERVICE unless ``allow_service``.

    Raises:
        QueryError: a bad ``# severity:`` header, a query refused by the sandbox, a CONSTRUCT/DESCRIBE query,
            or a failure while evaluating.
    """
    header = query_header(text)
    check = header.get("id", "KCF-USER-CHECK")
    severity = header.get("severity", "error").lower()
    if severity not in SEVERITIES:
        raise QueryError(f"severity must be one of {', '.join(SEVERITIES)}, not {severity!r}", file=str(path))
    title = header.get("title", path.stem.replace("-", " ").replace("_", " "))
    full, _ = query_with_prefixes(path, text)
    prepared = parse_query_text(text, full[: len(full) - len(text)], str(path))
    result = run_sandboxed(graph, prepared, allow_service=allow_service, file=str(path), text=text)
    if result.type == "ASK":
        if not result.askAnswer:
            return []
        return [Finding(check, severity, f"{title} [{path.name}]", file=display_path(path))]  # type: ignore[arg-type]
    if result.type != "SELECT":
        raise QueryError(
            f"a check query is a SELECT (a finding per row) or an ASK (a finding if true), not {result.type}",
            file=str(path),
        )
    return [row_finding(check, severity, title, path, row, result.vars or [], locator) for row in result]


def row_finding(
    check: str, severity: str, title: str, path: Path, row: object, variables: list, locator: Locator
) -> Finding:
    """The finding for one row of a SELECT check: ``?element`` (or the first variable), ``?message`` (or the
    title), the other bound variables appended as ``name=value``."""
    names = [str(v) for v in variables]
    values = dict(zip(names, row, strict=False))  # type: ignore[call-overload]
    element = values.get("element", row[0] if names else None)  # type: ignore[index]
    message = str(values["message"]) if values.get("message") is not None else title
    extras = [
        f"{name}={term_text(value, locator)}"
        for name, value in values.items()
        if value is not None and name not in ("element", "message") and value != element
    ]
    if extras:
        message += f" ({', '.join(extras)})"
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
    return Finding(check, severity, f"{message} [{path.name}]", **where)  # type: ignore[arg-type]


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
            text += f" (found {term_text(value, locator)!r})"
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
