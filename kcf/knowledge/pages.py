"""The read-only web pages of ``kcf serve``: server-rendered HTML (Jinja2, autoescaped), no JavaScript.

- ``/``: the items (agent type, task, episodes, measured performance, source items, date, size), filtered by
  ``agent`` and ``task``, sorted by any column (``sort``, ``order``), a page at a time (``page``,
  ``per_page`` up to :data:`MAX_PAGE_SIZE`).
- ``/items/{id}``: the description as a table, the blob's link and checksum, its learning curve drawn as an
  inline SVG (:mod:`kcf.knowledge.curve`; ``/items/{id}/curve.svg`` alone) and the lineage drawn as an SVG
  graph (:mod:`kcf.knowledge.drawing`).
- ``/select``: a GET form (agent type, task, grid); the item :meth:`Repository.select` returns and the ranked
  alternatives, each with its reason.
- ``/sparql``: a query form with examples; the results as a table, through the protocol endpoint's own
  :class:`~kcf.knowledge.service.QueryRunner` (same sandbox, time limit, result limit and query slots).
- ``/runs``: with ``kcf serve --runs DIR``, the run directories under DIR that hold a ``kcf report``
  (``report.html``) and each report with its figures; only files inside DIR are served.

:class:`PageRouter` sends a GET to a page when the client asks for HTML (``Accept`` ranks ``text/html``
above JSON, as browsers do); programs that ask for JSON, or for anything (``*/*``), get the API as before.
``/``, ``/runs`` and ``/items/{id}/curve.svg`` are pages for every client. No page writes: there is no POST
form.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import jinja2
from starlette.applications import Starlette
from starlette.requests import Request
from starlette.responses import Response
from starlette.routing import Route

from kcf.errors import KcfError
from kcf.knowledge.pagedata import PAGE_POLICY, Asker, PageData, PageError

TEMPLATES = Path(__file__).resolve().parent / "templates"
ITEM_PAGE = re.compile(r"/items/[^/]+")
CURVE_PICTURE = re.compile(r"/items/[^/]+/curve\.svg")
NEGOTIATED = ("/items", "/select", "/sparql")


def wants_html(accept: str) -> bool:
    """True when ``accept`` ranks HTML above JSON (a browser), false for ``*/*`` or a JSON type.

    >>> wants_html("text/html,application/xhtml+xml,application/xml;q=0.9,*/*;q=0.8")
    True
    >>> wants_html("*/*"), wants_html("application/json"), wants_html("application/json, text/html;q=0.5")
    (False, False, False)
    """
    ranks: dict[str, float] = {}
    for part in accept.split(","):
        kind, *parameters = (piece.strip() for piece in part.split(";"))
        quality = 1.0
        for parameter in parameters:
            name, _, value = parameter.partition("=")
            if name.strip() == "q":
                try:
                    quality = float(value)
                except ValueError:
                    quality = 0.0
        ranks[kind.lower()] = max(quality, ranks.get(kind.lower(), 0.0))
    html = max(ranks.get("text/html", 0.0), ranks.get("application/xhtml+xml", 0.0))
    data = max(ranks.get("application/json", 0.0), ranks.get("application/sparql-results+json", 0.0))
    return html > 0 and html > data


class PageRouter:
    """ASGI middleware: a GET for a page goes to ``pages``, everything else to the API (``app``)."""

    def __init__(self, app: Any, pages: Any) -> None:
        self.app, self.pages = app, pages

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] == "http" and scope["method"] in ("GET", "HEAD") and self._is_page(scope):
            await self.pages(scope, receive, send)
        else:
            await self.app(scope, receive, send)

    @staticmethod
    def _is_page(scope: dict[str, Any]) -> bool:
        path = scope["path"]
        if path == "/" or path == "/runs" or path.startswith("/runs/") or CURVE_PICTURE.fullmatch(path):
            return True
        if path not in NEGOTIATED and not ITEM_PAGE.fullmatch(path):
            return False
        accept = dict(scope.get("headers") or []).get(b"accept", b"").decode("latin-1")
        return wants_html(accept)


def environment() -> jinja2.Environment:
    """The templates, every value autoescaped (``.html`` and ``.svg`` alike)."""
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )


def create_pages(
    repo: Any, ask: Asker, status_of: Callable[[KcfError], int], runs: Path | None = None
) -> Starlette:
    """The pages of ``repo``: ``ask`` answers SPARQL (the protocol endpoint's runner), ``status_of`` gives the
    HTTP status of an error, ``runs`` is the folder of run directories (None: no ``/runs``)."""
    templates = environment()
    data = PageData(repo, ask, runs)

    def page(
        name: str, build: Callable[[Request], dict[str, Any]], media: str = "text/html"
    ) -> Callable[[Request], Response]:
        def endpoint(request: Request) -> Response:
            try:
                context = build(request)
            except PageError as error:
                return render("error.html", {"title": "Error", "message": error.message}, error.status)
            except KcfError as error:
                return render("error.html", {"title": "Error", "message": str(error)}, status_of(error))
            if isinstance(context, Response):
                return context
            return render(name, context, 200, media)

        return endpoint

    def render(name: str, context: dict[str, Any], status: int, media: str = "text/html") -> Response:
        text = templates.get_template(name).render(runs_enabled=runs is not None, **context)
        headers = {"Content-Security-Policy": PAGE_POLICY}
        return Response(text, status_code=status, media_type=media, headers=headers)

    def missing(request: Request) -> Response:
        return render("error.html", {"title": "Not found", "message": "no such page"}, 404)

    routes = [
        Route("/", page("index.html", data.index)),
        Route("/items", page("index.html", data.index)),
        Route("/items/{item_id}", page("item.html", data.item)),
        Route("/items/{item_id}/curve.svg", page("curve.svg", data.curve_picture, "image/svg+xml")),
        Route("/select", page("select.html", data.select)),
        Route("/sparql", page("sparql.html", data.sparql)),
        Route("/runs", page("runs.html", data.runs)),
        Route("/runs/{name}/", page("runs.html", data.report)),
        Route("/runs/{name}/{file:path}", page("runs.html", data.report_file)),
        Route("/{rest:path}", missing),
    ]
    return Starlette(routes=routes)
