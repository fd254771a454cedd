"""``kcf serve``: the repository over HTTP (FastAPI), with its OpenAPI document at ``/openapi.json``.

- ``POST /items`` (multipart: ``blob``, the ``.npz``; ``description``, its JSON) pushes; ``GET /items``,
  ``/items/{id}``, ``/items/{id}/blob``, ``/items/{id}/lineage`` and ``/select?agent=…&task=…`` read.
- ``/sparql`` is a read-only SPARQL 1.1 Protocol endpoint (``GET ?query=``, or ``POST`` as
  ``application/sparql-query`` or a form), over the descriptions and the ontologies: the repository's
  sandbox (:meth:`kcf.knowledge.repository.Repository.query`) refuses updates, ``SERVICE`` and any ``FROM`` of
  a graph it does not hold, and limits the time and the number of solutions.
- Reads are open. A write needs ``Authorization: Bearer TOKEN``, compared with :func:`hmac.compare_digest`:
  none is 401, a wrong one 403, and a server started without a token accepts no write (403). The body of a
  push is read up to the upload limit (plus room for the description) before anything is parsed: more is 413.
- Bad content is a 4xx with a JSON body ``{"error": ...}``; nothing is stored or overwritten.
- A browser (``Accept`` ranking ``text/html`` first) gets read-only HTML pages at ``/``, ``/items/{id}``,
  ``/select``, ``/sparql`` and ``/runs`` instead (:mod:`kcf.knowledge.pages`); programs get JSON as before.
"""

from __future__ import annotations

import asyncio
import hmac
import json
import threading
from pathlib import Path
from typing import Any
from urllib.parse import parse_qs

from fastapi import FastAPI, Request
from fastapi.responses import JSONResponse, Response

from kcf.errors import KcfError, QueryError, UnknownNameError
from kcf.knowledge.item import MAX_DESCRIPTION_BYTES, ItemNotFound, UploadTooLarge
from kcf.knowledge.repository import QUERY_TIMEOUT, Repository

MAX_QUERY_BYTES = 64 * 1024
#: How much of a body over the limit is read (and dropped) before the 413, so that the client reads it.
DRAIN_BYTES = 8 * 2**20
"""The longest SPARQL query the endpoint reads."""
SPARQL_JSON = "application/sparql-results+json"
QUERY_MARGIN = 1.0
"""The longest a /sparql request waits past its query's time limit, or for a query slot (see QueryRunner)."""
PUSH_BODY = {
    "required": True,
    "content": {
        "multipart/form-data": {
            "schema": {
                "type": "object",
                "required": ["blob", "description"],
                "properties": {
                    "blob": {"type": "string", "format": "binary", "description": "the Q-table (.npz)"},
                    "description": {"type": "string", "description": "the item's description (JSON)"},
                },
            }
        }
    },
}


class Refused(Exception):
    """A request refused with an HTTP status and a message (sent as ``{"error": message}``)."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status
        self.message = message


def status_of(error: KcfError) -> int:
    if isinstance(error, UploadTooLarge):
        return 413
    return 404 if isinstance(error, ItemNotFound | UnknownNameError) else 400


async def _kcf_error(request: Request, error: KcfError) -> JSONResponse:
    return JSONResponse({"error": str(error)}, status_code=status_of(error))


async def _refused(request: Request, error: Refused) -> JSONResponse:
    return JSONResponse({"error": error.message}, status_code=error.status)


def authorize(request: Request, token: str | None) -> None:
    """Refuse a write without the bearer token (401) or with another one (403), in constant time."""
    header = request.headers.get("authorization", "")
    if not header:
        raise Refused(401, "a push needs Authorization: Bearer TOKEN")
    given = header[7:] if header[:7].lower() == "bearer " else ""
    if token is None or not hmac.compare_digest(given.encode(), token.encode()):
        raise Refused(403, "the token is not this repository's (or it accepts no pushes)")


def create_app(
    repo: Repository, token: str | None, query_timeout: float = QUERY_TIMEOUT, runs: Path | None = None
) -> FastAPI:
    """The service for ``repo``; writes need ``token`` (None: no write is accepted). A browser gets the web
    pages (:mod:`kcf.knowledge.pages`), with the reports of the run directories in ``runs`` when given."""

    app = FastAPI(title="kcf knowledge repository", version="1", description=__doc__.split("\n\n")[0])
    app.add_exception_handler(KcfError, _kcf_error)  # type: ignore[arg-type]
    app.add_exception_handler(Refused, _refused)  # type: ignore[arg-type]

    @app.post("/items", status_code=201, openapi_extra={"requestBody": PUSH_BODY})
    async def push(request: Request) -> dict[str, Any]:
        """Push a Q-table with its description (needs the bearer token)."""
        authorize(request, token)
        blob, description = await _read_push(request, repo.blobs.max_bytes)
        return repo.put(blob, description).as_json()

    @app.get("/items")
    def list_items(
        agent: str | None = None, task: str | None = None, run_key: str | None = None
    ) -> list[dict[str, Any]]:
        """Every item (of one agent type, task or learning run), best mean steps first."""
        return [item.as_json() for item in repo.list(agent=agent, task=task, run_key=run_key)]

    @app.get("/items/{item_id}")
    def show(item_id: str) -> dict[str, Any]:
        """One item's description."""
        return repo.get(item_id).as_json()

    @app.get("/items/{item_id}/blob", response_class=Response)
    def blob(item_id: str) -> Response:
        """The item's Q-table (.npz), its SHA-256 checked."""
        return Response(repo.blob(item_id), media_type="application/zip")

    @app.get("/items/{item_id}/lineage")
    def lineage(item_id: str) -> dict[str, Any]:
        """The derivation tree of the item."""
        return repo.lineage(item_id).as_json()

    @app.get("/select")
    def select(agent: str, task: str, grid_size: int = 7, limit: int = 20) -> list[dict[str, Any]]:
        """The best ``limit`` choices for ``agent`` in ``task``: its own if known, else through OITM."""
        if not (2 <= grid_size <= 64 and 1 <= limit <= 1000):
            raise Refused(422, "grid_size must be between 2 and 64, limit between 1 and 1000")
        return [choice.as_json() for choice in repo.select(agent, task, grid_size, limit)]

    runner = QueryRunner(repo, query_timeout)
    _sparql_routes(app, runner)
    _add_pages(app, repo, runner, runs)
    return app


def _add_pages(app: FastAPI, repo: Repository, runner: QueryRunner, runs: Path | None) -> None:
    """The web pages in front of the API; their SPARQL goes through the endpoint's own ``runner``."""
    from kcf.knowledge.pages import PageRouter, create_pages

    def ask(query: str) -> tuple[dict[str, Any] | None, str]:
        try:
            return json.loads(runner.answer(query, None).body), ""
        except Refused as error:
            return None, f"{error.message} (HTTP {error.status})"

    app.add_middleware(PageRouter, pages=create_pages(repo, ask, status_of, runs))


class QueryRunner:
    """Runs the endpoint's queries, each in its own thread, at most ``slots`` at once, answering within
    ``timeout`` seconds.

    pyoxigraph cannot cancel a query, and a query that computes for long before its first solution (a COUNT
    over a large product) does not reach the repository's between-solutions deadline: such a query is answered
    503 at the deadline (plus :attr:`margin`) while its thread runs on, holding one slot, and when every slot
    is held new queries are answered 503 after waiting :attr:`margin` for one. The other endpoints are not
    affected.
    """

    def __init__(self, repo: Repository, timeout: float, slots: int = 2) -> None:
        self.repo, self.timeout = repo, timeout
        self.slots = threading.BoundedSemaphore(slots)
        #: Seconds waited past the deadline (for the repository's own time-limit error, a 400), and for a
        #: free slot: at most 1 s, and never more than the time limit itself (a 0.3 s limit: 503 by 0.6 s).
        self.margin = min(QUERY_MARGIN, timeout)

    def answer(self, query: str | None, update: str | None) -> Response:
        if update is not None:
            raise Refused(403, "this endpoint is read only: updates are refused")
        if not query:
            raise Refused(400, "no query given")
        if len(query.encode()) > MAX_QUERY_BYTES:
            raise Refused(413, f"the query is over {MAX_QUERY_BYTES} bytes")
        if not self.slots.acquire(timeout=self.margin):
            raise Refused(503, "too many queries are running; try again later")
        outcome: dict[str, Any] = {}
        worker = threading.Thread(target=self._run, args=(query, outcome), daemon=True)
        worker.start()
        worker.join(self.timeout + self.margin)
        if worker.is_alive():
            raise Refused(503, f"the query ran over its time limit ({self.timeout:g} s)")
        if "error" in outcome:
            raise Refused(400, str(outcome["error"]))
        return Response(json.dumps(outcome["results"]), media_type=SPARQL_JSON)

    def _run(self, query: str, outcome: dict[str, Any]) -> None:
        try:
            outcome["results"] = self.repo.query(query, timeout=self.timeout, bounded=False)
        except QueryError as error:
            outcome["error"] = error
        finally:
            self.slots.release()


def _sparql_routes(app: FastAPI, runner: QueryRunner) -> None:
    @app.get("/sparql")
    def sparql_get(query: str | None = None, update: str | None = None) -> Response:
        """SPARQL 1.1 Protocol query by GET (read only)."""
        return runner.answer(query, update)

    @app.post("/sparql")
    async def sparql_post(request: Request) -> Response:
        """SPARQL 1.1 Protocol query by POST: ``application/sparql-query``, or a form with ``query``."""
        kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
        body = await _bounded(request, MAX_QUERY_BYTES)
        if kind == "application/sparql-update":
            raise Refused(403, "this endpoint is read only: updates are refused")
        if kind == "application/sparql-query":
            return await asyncio.to_thread(runner.answer, body.decode("utf-8", "replace"), None)
        if kind == "application/x-www-form-urlencoded":
            form = parse_qs(body.decode("utf-8", "replace"))
            query, update = (form.get("query") or [None])[0], (form.get("update") or [None])[0]
            return await asyncio.to_thread(runner.answer, query, update)
        raise Refused(415, "send application/sparql-query or an application/x-www-form-urlencoded form")


async def _bounded(request: Request, limit: int) -> bytes:
    """The request body, refused with 413 once it is over ``limit`` bytes.

    Before the 413 goes out, up to :data:`DRAIN_BYTES` more of the body are read and dropped (nothing is
    kept): a server that answers and closes while the client still sends makes the client's TCP stack reset
    the connection, and the client sees a broken pipe instead of the 413. A larger body is cut off at once.
    """
    declared = request.headers.get("content-length", "")
    if declared.isdigit() and int(declared) > limit + DRAIN_BYTES:
        raise Refused(413, f"the request is over {limit} bytes")
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > limit + DRAIN_BYTES:
            break
        if size <= limit:
            chunks.append(chunk)
    if size > limit:
        raise Refused(413, f"the request is over {limit} bytes")
    return b"".join(chunks)


async def _read_push(request: Request, max_blob: int) -> tuple[bytes, Any]:
    """The blob and the description (JSON) of a push, the body bounded before it is parsed."""
    request._body = await _bounded(request, max_blob + MAX_DESCRIPTION_BYTES + 64 * 1024)
    if not request.headers.get("content-type", "").lower().startswith("multipart/form-data"):
        raise Refused(415, "a push is multipart/form-data with the parts blob and description")
    try:
        form = await request.form(max_files=1, max_fields=1, max_part_size=MAX_DESCRIPTION_BYTES)
    except Exception as error:  # starlette's MultiPartException, and the parser's errors
        raise Refused(400, f"cannot read the form: {error}") from None
    blob, description = form.get("blob"), form.get("description")
    if blob is None or isinstance(blob, str) or not isinstance(description, str):
        raise Refused(400, "a push needs a file part 'blob' and a text part 'description'")
    try:
        data = json.loads(description)
    except (ValueError, RecursionError) as error:
        raise Refused(400, f"the description is not JSON: {error}") from None
    return await blob.read(), data
