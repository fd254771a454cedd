"""What each web page of ``kcf serve`` shows, read from the repository (:mod:`kcf.knowledge.pages` routes and
renders it). Each method takes the request and returns the template's values, plain data only: the
templates escape every text."""

from __future__ import annotations

import json
import math
import urllib.parse
from collections import Counter
from collections.abc import Callable
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from starlette.requests import Request
from starlette.responses import FileResponse, Response

from kcf.errors import KcfError, KnowledgeError
from kcf.knowledge.curve import Curve, read_curve
from kcf.knowledge.drawing import curve_drawing, lineage_drawing
from kcf.knowledge.item import Derivation, check_id, mapping_hash
from kcf.knowledge.lineage import edges
from kcf.knowledge.select import Summary
from kcf.vocabulary import ITEM_PREFIX

DEFAULT_PAGE_SIZE = 50
MAX_PAGE_SIZE = 500
SORTS: dict[str, Callable[[Summary, Callable[[str], float]], Any]] = {
    "agent": lambda s, date: (s.agent, s.task, s.id),
    "task": lambda s, date: (s.task, s.agent, s.id),
    "episodes": lambda s, date: (s.episodes, s.id),
    "performance": lambda s, date: (s.mean_steps_last_100, s.id),
    "sources": lambda s, date: (len(s.derived_from), s.id),
    "date": lambda s, date: (date(s.id), s.id),
    "size": lambda s, date: (s.byte_size, s.id),
}
"""The sortable columns of ``/`` (performance: mean steps over the last 100 episodes, fewer is better)."""


class PageError(Exception):
    """A page that cannot be shown: its HTTP status and a message for the reader."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status, self.message = status, message


def number(request: Request, name: str, default: int, low: int, high: int) -> int:
    """The integer query parameter ``name`` (``default`` when absent), refused outside ``low..high``."""
    text = request.query_params.get(name, "")
    if not text:
        return default
    if not text.isdigit() or not low <= int(text) <= high:
        raise PageError(400, f"{name} must be a whole number from {low} to {high}")
    return int(text)


def pushed_at(path: Path) -> float:
    """When the blob at ``path`` was stored (its modification time; 0 when it is gone)."""
    try:
        return path.stat().st_mtime
    except OSError:
        return 0.0


def date_text(stamp: float) -> str:
    """A POSIX time as ``YYYY-MM-DD HH:MM`` UTC ("unknown" for 0)."""
    if not stamp:
        return "unknown"
    return datetime.fromtimestamp(stamp, timezone.utc).strftime("%Y-%m-%d %H:%M")


def pretty_json(value: Any) -> str:
    return json.dumps(value, indent=1, sort_keys=True)


Asker = Callable[[str], tuple[dict[str, Any] | None, str]]
"""Runs a SPARQL query: its JSON results, or None and why it was refused."""
MAX_DERIVED_DRAWN = 20
"""The items derived from an item that its picture shows (the table below it lists them all)."""
LINEAGE_DEPTH = 64
REPORT_FILES = (".html", ".png", ".svg", ".md")
"""What ``/runs/NAME/…`` serves from a run directory: its report and figures."""
PAGE_POLICY = "default-src 'none'; style-src 'unsafe-inline'; img-src 'self'; form-action 'self'"
"""The Content-Security-Policy of every page and report: no script runs, whatever a file holds."""



def examples(item_id: str) -> list[tuple[str, str]]:
    """The SPARQL examples of ``/sparql`` (the prefixes of ``REPOSITORY_NAMESPACES`` need no declaring)."""
    return [
        (
            "The lineage of an item",
            "# every item this one was derived from, directly or not, and the mapping of each step\n"
            "SELECT ?derived ?source ?plan ?sourceAgent ?targetAgent WHERE {\n"
            f"  <{ITEM_PREFIX}{item_id}> prov:wasDerivedFrom* ?derived .\n"
            "  ?derived prov:qualifiedDerivation ?step .\n"
            "  ?step prov:entity ?source ; prov:hadPlan ?plan .\n"
            "  ?plan kcf:sourceAgent ?sourceAgent ; kcf:targetAgent ?targetAgent .\n"
            "}",
        ),
        (
            "The best item per agent type",
            "# fewest mean steps over the last 100 episodes, per agent type\n"
            "SELECT ?agentName ?item ?meanSteps WHERE {\n"
            "  { SELECT ?agent (MIN(?mean) AS ?meanSteps) WHERE {\n"
            "      ?i kcf:agentType ?agent ; prov:wasGeneratedBy/mls:hasOutput ?e .\n"
            "      ?e mls:specifiedBy kcf:meanStepsLast100 ; mls:hasValue ?mean .\n"
            "    } GROUP BY ?agent }\n"
            "  ?item kcf:agentType ?agent ; prov:wasGeneratedBy/mls:hasOutput ?e .\n"
            "  ?e mls:specifiedBy kcf:meanStepsLast100 ; mls:hasValue ?meanSteps .\n"
            "  ?agent kcf:agentName ?agentName .\n"
            "} ORDER BY ?agentName",
        ),
        (
            "All mappings through act:MoveRight",
            "# the mappings used by the items whose source and target agents both have a rightward move\n"
            "SELECT DISTINCT ?plan ?sourceAgent ?targetAgent ?sourceAction ?targetAction WHERE {\n"
            "  ?plan a prov:Plan ; kcf:sourceAgent ?sourceAgent ; kcf:targetAgent ?targetAgent .\n"
            "  ?source kcf:agentName ?sourceAgent ; kcf:hasAction ?sourceAction .\n"
            "  ?target kcf:agentName ?targetAgent ; kcf:hasAction ?targetAction .\n"
            "  ?sourceAction a act:MoveRight . ?targetAction a act:MoveRight .\n"
            "} ORDER BY ?plan ?sourceAction ?targetAction",
        ),
    ]


class PageData:
    """The values of each page of ``repo`` (``runner``: the SPARQL endpoint's; ``runs``: the reports)."""

    def __init__(self, repo: Any, ask: Asker, runs: Path | None) -> None:
        self.repo, self.ask = repo, ask
        self.run_root = runs.resolve() if runs is not None else None
        self._dates: dict[str, float] = {}
        self._meets: dict[Derivation, str] = {}

    def date(self, item_id: str) -> float:
        if item_id not in self._dates:  # a blob is content-addressed: its time never changes
            self._dates[item_id] = pushed_at(self.repo.blobs.path(item_id))
        return self._dates[item_id]

    def names(self) -> dict[str, list[str]]:
        return {"agents": sorted(self.repo.kb.agent_types), "tasks": sorted(self.repo.kb.tasks)}

    def index(self, request: Request) -> dict[str, Any]:
        parameters = request.query_params
        agent, task = parameters.get("agent") or None, parameters.get("task") or None
        sort, order = parameters.get("sort", "performance"), parameters.get("order", "asc")
        if sort not in SORTS or order not in ("asc", "desc"):
            raise PageError(400, f"sort is one of {', '.join(SORTS)}, order asc or desc")
        size = number(request, "per_page", DEFAULT_PAGE_SIZE, 1, MAX_PAGE_SIZE)
        items = self.repo.list(agent=agent, task=task)
        items.sort(key=lambda summary: SORTS[sort](summary, self.date), reverse=order == "desc")
        pages = max(1, math.ceil(len(items) / size))
        current = number(request, "page", 1, 1, max(pages, 1))
        shown = items[(current - 1) * size : current * size]
        chosen = {"agent": agent or "", "task": task or "", "sort": sort, "order": order, "per_page": size}

        def link(**changes: Any) -> str:
            query = {key: value for key, value in {**chosen, **changes}.items() if value != ""}
            return "/?" + urllib.parse.urlencode(query)

        return {
            "title": "Knowledge repository",
            "items": [self._row(summary) for summary in shown],
            "total": len(items),
            "page": current,
            "pages": pages,
            "chosen": chosen,
            "columns": list(SORTS),
            "sort_links": {
                column: link(sort=column, order="desc" if (sort, order) == (column, "asc") else "asc", page=1)
                for column in SORTS
            },
            "previous": link(page=current - 1) if current > 1 else None,
            "next": link(page=current + 1) if current < pages else None,
            **self.names(),
        }

    def _row(self, summary: Summary) -> dict[str, Any]:
        return {"summary": summary, "date": date_text(self.date(summary.id))}

    def item(self, request: Request) -> dict[str, Any]:
        item_id = check_id(request.path_params["item_id"])
        item = self.repo.get(item_id)
        description = item.description
        listing = self.repo.list()
        derived = [summary for summary in listing if item_id in summary.derived_from]
        try:
            lineage = self.repo.lineage(item_id, LINEAGE_DEPTH)
            problem = None
        except KnowledgeError as error:
            lineage, problem = None, str(error)
        drawing = None
        steps: list[tuple[str, str, Derivation, str]] = []
        if lineage is not None:
            children = [(child, self._step(child.id, item_id)) for child in derived[:MAX_DERIVED_DRAWN]]
            drawing = lineage_drawing(lineage, children, self.meets)
            links = [(source.id, item.id, step) for item, source, step in edges(lineage)]
            links += [(item_id, child.id, step) for child, step in children]
            steps = [(source, target, step, self.meets(step)) for source, target, step in links]
        curve, curve_problem = self.curve(item_id)
        return {
            "title": f"Item {item_id[:12]}",
            "item": item,
            "summary": next((s for s in listing if s.id == item_id), None),
            "date": date_text(self.date(item_id)),
            "game": pretty_json(description.game),
            "learning": sorted(description.learning.items()),
            "learning_json": {key: json.dumps(value) for key, value in description.learning.items()},
            "derived": derived,
            "drawing": drawing,
            "steps": steps,
            "lineage_problem": problem,
            "drawn_derived": min(len(derived), MAX_DERIVED_DRAWN),
            "curve": curve_drawing(curve, item_id) if curve is not None else None,
            "curve_bin": curve.bin if curve is not None else 1,
            "curve_problem": curve_problem,
        }

    def curve_picture(self, request: Request) -> dict[str, Any]:
        """``/items/{id}/curve.svg``: the learning curve alone (404 when the item has none to show)."""
        item_id = check_id(request.path_params["item_id"])
        self.repo.get(item_id)
        curve, problem = self.curve(item_id)
        if curve is None:
            because = f" ({problem})" if problem else ""
            raise PageError(404, f"this item has no recorded learning curve{because}")
        return {"curve": curve_drawing(curve, item_id)}

    def curve(self, item_id: str) -> tuple[Curve | None, str | None]:
        """The item's stored learning curve (None: none stored) or, when it cannot be read, why not.

        Read from the blob in place (checked when it was pushed) by the bounded reader, without hashing it:
        a 147 MB table would cost a page 0.1 s. A bad curve is the page's message, never an error page."""
        try:
            return read_curve(self.repo.blobs.path(item_id)), None
        except KnowledgeError as error:
            return None, f"{error.element + ': ' if error.element else ''}{error.message}"

    def _step(self, child_id: str, source_id: str) -> Derivation:
        return next(d for d in self.repo.get(child_id).description.derived_from if d.item == source_id)

    def meets(self, step: Derivation) -> str:
        """The meeting classes of the mapping of ``step``, resolved on the repository's ontologies."""
        if step not in self._meets:
            try:
                mapping = self.repo.kb.resolve(
                    step.source_agent, step.target_agent, step.source_task, step.target_task
                )
            except KcfError:
                self._meets[step] = ""
            else:
                matches = [*mapping.action_matches, *mapping.slot_matches]
                classes = sorted({name for match in matches for name in match.meet_classes})
                text = ", ".join(classes)
                if mapping_hash(mapping) != step.mapping:
                    text += " (the ontologies now resolve another mapping than this item's)"
                self._meets[step] = text
        return self._meets[step]

    def select(self, request: Request) -> dict[str, Any]:
        parameters = request.query_params
        agent, task = parameters.get("agent", ""), parameters.get("task", "")
        grids = Counter(summary.grid_size for summary in self.repo.list())
        default_grid = grids.most_common(1)[0][0] if grids else 7
        grid = number(request, "grid_size", default_grid, 2, 64)
        choices = self.repo.select(agent, task, grid, 20) if agent and task else None
        return {
            "title": "What would a robot get?",
            "chosen": {"agent": agent, "task": task, "grid_size": grid},
            "grids": sorted({*grids, grid}),
            "choices": choices,
            **self.names(),
        }

    def sparql(self, request: Request) -> dict[str, Any]:
        query = request.query_params.get("query", "")
        listing = self.repo.list()
        sources = {source for summary in listing for source in summary.derived_from}
        leaves = [s.id for s in listing if s.derived_from and s.id not in sources]  # the longest lineages
        derived = leaves[0] if leaves else listing[0].id if listing else "0" * 64
        context: dict[str, Any] = {"title": "SPARQL", "query": query, "examples": examples(derived)}
        if not query:
            return context
        results, refusal = self.ask(query)
        if results is None:
            return {**context, "error": refusal}
        if "boolean" in results:
            return {**context, "boolean": results["boolean"]}
        names = results["head"]["vars"]
        rows = [[row.get(name) for name in names] for row in results["results"]["bindings"]]
        return {**context, "names": names, "rows": rows, "item_prefix": ITEM_PREFIX}

    def runs(self, request: Request) -> dict[str, Any]:
        folder = self._runs_folder()
        found = []
        for path in sorted(folder.iterdir()):
            if path.is_dir() and not path.name.startswith("."):
                found.append({"name": path.name, "report": (path / "report.html").is_file()})
        return {"title": "Runs", "runs": found, "folder": folder.name}

    def _runs_folder(self) -> Path:
        if self.run_root is None:
            raise PageError(404, "this server shows no runs (start it with kcf serve --runs DIR)")
        if not self.run_root.is_dir():
            raise PageError(404, f"the runs folder {self.run_root} is not there")
        return self.run_root

    def report(self, request: Request) -> Response:
        return self._serve(request.path_params["name"], "report.html")

    def report_file(self, request: Request) -> Response:
        return self._serve(request.path_params["name"], request.path_params["file"])

    def _serve(self, name: str, file: str) -> Response:
        """A report file of the run ``name``, only from inside the runs folder (no ``..``, no link out)."""
        folder = self._runs_folder()
        parts = [name, *file.split("/")]
        if any(part in ("", ".", "..") or part.startswith(".") or "\\" in part for part in parts):
            raise PageError(404, "no such report file")
        path = folder.joinpath(*parts)
        try:
            resolved = path.resolve(strict=True)
        except OSError:
            raise PageError(404, "no such report file (kcf report writes report.html)") from None
        if not resolved.is_relative_to(folder) or not resolved.is_file() or path.suffix not in REPORT_FILES:
            raise PageError(404, "no such report file")
        return FileResponse(resolved, headers={"Content-Security-Policy": PAGE_POLICY})
