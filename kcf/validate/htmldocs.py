"""HTML documentation of an ontology folder, for CI to publish (``kcf docs --out DIR``).

- One page per ontology file, made by pyLODE (its ``OntPub`` profile, the library ontology engineers use for
  this: classes with their labels, comments and hierarchy, properties, the ontology's metadata).
- ``index.html``: the pages, every agent type with its action table (Q-table column, displacement, classes
  most specific first, sight), and every resolved mapping table: χ_A for every pair of agent types and χ_S for
  every pair of tasks (target element, source elements and weights, meeting class, level).

pyLODE is an optional dependency (``pip install kcf[docs]``); without it the index is still written and the
message says how to get the per-ontology pages. pyLODE configures Python's root logger when it is imported;
the logging set-up is put back as it was.
"""

from __future__ import annotations

import html
import logging
from pathlib import Path
from typing import TYPE_CHECKING

from kcf.errors import KcfError
from kcf.fileio import atomic_write_text

if TYPE_CHECKING:
    from kcf.model import Match
    from kcf.semantic.oitm import KnowledgeBase

STYLE = (
    "body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;margin:1em 0}"
    "td,th{border:1px solid #999;padding:2px 6px}"
)


def write_ontology_docs(kb: KnowledgeBase, out_dir: Path, *, pages: bool = True) -> list[Path]:
    """Write the documentation of ``kb``'s ontologies to ``out_dir``; the written files, index last.

    Args:
        kb: the loaded knowledge base (its files, agent types, tasks and mappings).
        out_dir: the folder (created if needed); each file is written atomically.
        pages: also write the pyLODE page of every ontology file.

    Raises:
        KcfError: ``pages`` and pyLODE is not installed.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    written = [*(ontology_pages(kb, out_dir) if pages else [])]
    index = out_dir / "index.html"
    atomic_write_text(index, index_html(kb, [path.name for path in written]))
    return [*written, index]


def ontology_pages(kb: KnowledgeBase, out_dir: Path) -> list[Path]:
    """One pyLODE page per ontology file of ``kb``, named after the file (``actions.html``...)."""
    OntPub = _pylode()
    written = []
    for path, graph in kb.ontologies.graphs.items():
        target = out_dir / f"{path.stem}.html"
        atomic_write_text(target, OntPub(ontology=graph).make_html())
        written.append(target)
    return written


def _pylode() -> type:
    """pyLODE's ``OntPub``, imported with the root logger put back as it was (pyLODE sets it to DEBUG)."""
    root = logging.getLogger()
    handlers, level = root.handlers[:], root.level
    try:
        from pylode import OntPub
    except ImportError as error:
        raise KcfError(
            "pyLODE is not installed: kcf docs makes the ontology pages with it",
            hint="pip install 'kcf[docs]' (or kcf docs --no-pages for the index alone)",
        ) from error
    finally:
        root.handlers[:] = handlers
        root.setLevel(level)
    return OntPub


def _table(header: list[str], rows: list[list[str]]) -> str:
    head = "".join(f"<th>{html.escape(cell)}</th>" for cell in header)
    cells = ["".join(f"<td>{html.escape(cell)}</td>" for cell in row) for row in rows]
    body = "".join(f"<tr>{row}</tr>" for row in cells)
    return f"<table><tr>{head}</tr>{body}</table>"


def _match_rows(matches: tuple[Match, ...]) -> list[list[str]]:
    rows = []
    for match in matches:
        sources = [f"{name} ({weight:g})" for name, weight in zip(match.sources, match.weights, strict=True)]
        level = "" if match.level is None else str(match.level)
        rows.append([match.target, ", ".join(sources) or "nothing", ", ".join(match.meet_classes), level])
    return rows


def index_html(kb: KnowledgeBase, pages: list[str]) -> str:
    """The index page: the ontology pages, the agent types with their actions, every mapping table."""
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>kcf ontologies</title>",
        f"<style>{STYLE}</style></head><body><h1>kcf ontologies</h1>",
    ]
    if pages:
        links = "".join(f"<li><a href='{html.escape(page)}'>{html.escape(page)}</a></li>" for page in pages)
        parts.append(f"<h2>Ontologies</h2><ul>{links}</ul>")
    parts.append("<h2>Agent types</h2>")
    for agent in kb.agent_types.values():
        sight = f"{agent.role}; sight {agent.sight_metric} &lt;= {agent.sight_radius}"
        parts.append(f"<h3>{html.escape(agent.name)}: {html.escape(agent.label)}</h3><p>{sight}</p>")
        rows = [
            [str(action.index), action.name, action.label, str(action.dx), str(action.dy)]
            + [", ".join(action.classes)]
            for action in agent.actions
        ]
        parts.append(_table(["index", "action", "label", "dx", "dy", "classes, most specific first"], rows))
    from kcf.semantic.tables import mapping_tables

    header = ["target", "sources (weights)", "meeting class", "level"]
    titles = {"chi_A": "χ<sub>A</sub>: action mappings", "chi_S": "χ<sub>S</sub>: state mappings"}
    for mapping, tables in mapping_tables(kb).items():
        parts.append(f"<h2>{titles[mapping]} (source → target)</h2>")
        for (source, target), matches in tables.items():
            parts.append(f"<h3>{html.escape(source)} → {html.escape(target)}</h3>")
            parts.append(_table(header, _match_rows(matches)))
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
