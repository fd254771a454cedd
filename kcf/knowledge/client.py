"""A ``kcf serve`` repository, used through the same API as a folder (``Repository.open(URL)``).

Requests go to the URL the user gave and nowhere else (:mod:`kcf.knowledge.web`: no redirect is followed).
Every blob pulled is checked against its id (SHA-256) before it is returned, and loaded tables are checked
against the agent's and task's spaces read from the local ontologies, as in the embedded repository.
"""

from __future__ import annotations

import hashlib
import json
import secrets
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kcf.errors import KnowledgeError
from kcf.knowledge import web
from kcf.knowledge.item import (
    Derivation,
    Item,
    ItemDescription,
    ItemNotFound,
    check_id,
    description_from_json,
)
from kcf.knowledge.lineage import Lineage
from kcf.knowledge.select import Choice, Summary
from kcf.vocabulary import KNOWLEDGE_UPLOAD_LIMIT

ANSWER_LIMIT = KNOWLEDGE_UPLOAD_LIMIT + 2**20


def summary_from_json(data: dict[str, Any]) -> Summary:
    return Summary(**{**data, "derived_from": tuple(data["derived_from"])})


def item_from_json(data: dict[str, Any]) -> Item:
    own = {"id", "byte_size", "actions", "slots"}
    description = description_from_json({k: v for k, v in data.items() if k not in own}, where="server")
    return Item(data["id"], description, data["byte_size"], tuple(data["actions"]), tuple(data["slots"]))


def lineage_from_json(data: dict[str, Any]) -> Lineage:
    return Lineage(
        summary_from_json(data["item"]),
        tuple((Derivation(**source["mapping"]), lineage_from_json(source)) for source in data["sources"]),
    )


class RemoteRepository:
    """The repository served at ``url``.

    Args:
        url: the base URL of a ``kcf serve`` (``http://127.0.0.1:8000``).
        token: the bearer token for pushes.
        kb: the knowledge base to check pulled tables against (default: the shipped ontologies, on first use).
    """

    def __init__(self, url: str, *, token: str | None = None, kb: Any = None) -> None:
        self.url = url.rstrip("/")
        self.token = token
        self._kb = kb

    def close(self) -> None:
        return None

    def __enter__(self) -> RemoteRepository:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _get(self, path: str, **query: str) -> Any:
        answer = web.request(web.join(self.url, path, **query), limit=ANSWER_LIMIT)
        return self._checked(answer).json()

    def _checked(self, answer: web.Answer) -> web.Answer:
        if answer.status < 300:
            return answer
        try:
            message = str(json.loads(answer.body).get("error", ""))[:500]
        except (ValueError, AttributeError, RecursionError):
            message = answer.body[:200].decode("utf-8", "replace")
        kind = ItemNotFound if answer.status == 404 else KnowledgeError
        raise kind(f"HTTP {answer.status}: {message}", file=self.url)

    def put(self, blob: bytes | Path, description: ItemDescription | dict[str, Any]) -> Item:
        """Push (POST /items, multipart), with the bearer token."""
        data = blob.read_bytes() if isinstance(blob, Path) else blob
        text = json.dumps(description.as_json() if isinstance(description, ItemDescription) else description)
        boundary = secrets.token_hex(16)
        body = b"".join(
            [
                f'--{boundary}\r\nContent-Disposition: form-data; name="description"\r\n\r\n'.encode(),
                text.encode(),
                b"\r\n",
                f'--{boundary}\r\nContent-Disposition: form-data; name="blob"; filename="q.npz"\r\n'.encode(),
                b"Content-Type: application/zip\r\n\r\n",
                data,
                f"\r\n--{boundary}--\r\n".encode(),
            ]
        )
        headers = {"Content-Type": f"multipart/form-data; boundary={boundary}"}
        if self.token is not None:
            headers["Authorization"] = f"Bearer {self.token}"
        answer = web.request(
            web.join(self.url, "/items"), method="POST", body=body, headers=headers, limit=ANSWER_LIMIT
        )
        return item_from_json(self._checked(answer).json())

    def get(self, item_id: str) -> Item:
        return item_from_json(self._get(f"/items/{check_id(item_id)}"))

    def blob(self, item_id: str) -> bytes:
        """The item's blob, its SHA-256 checked here (not only by the server)."""
        answer = web.request(web.join(self.url, f"/items/{check_id(item_id)}/blob"), limit=ANSWER_LIMIT)
        data = self._checked(answer).body
        if hashlib.sha256(data).hexdigest() != item_id:
            raise KnowledgeError(
                "the blob the server sent does not hash to its id", file=self.url, element=item_id
            )
        return data

    def load(self, item_id: str) -> NDArray[np.float32]:
        """The item's Q-table, its hash and layout checked against the local ontologies."""
        from kcf.sim.qtable import load_q_table

        if self._kb is None:
            from kcf.semantic.oitm import load_knowledge_base

            self._kb = load_knowledge_base()
        description = self.get(item_id).description
        agent, task = self._kb.agent(description.agent), self._kb.task(description.task)
        with tempfile.TemporaryDirectory(prefix="kcf-pull-") as folder:
            path = Path(folder) / f"{item_id}.npz"
            path.write_bytes(self.blob(item_id))
            return load_q_table(path, agent=agent, task=task, grid_size=description.grid_size)

    def list(
        self, agent: str | None = None, task: str | None = None, run_key: str | None = None
    ) -> list[Summary]:
        pairs = (("agent", agent), ("task", task), ("run_key", run_key))
        query = {key: value for key, value in pairs if value is not None}
        return [summary_from_json(row) for row in self._get("/items", **query)]

    def select(self, agent: str, task: str, grid_size: int = 7, limit: int | None = None) -> list[Choice]:
        options = {} if limit is None else {"limit": str(limit)}
        rows = self._get("/select", agent=agent, task=task, grid_size=str(grid_size), **options)
        return [
            Choice(
                summary_from_json(row["item"]),
                row["known"],
                row["coverage"],
                row["relative_level"],
                row["reason"],
            )
            for row in rows
        ]

    def lineage(self, item_id: str) -> Lineage:
        return lineage_from_json(self._get(f"/items/{check_id(item_id)}/lineage"))

    def query(self, text: str, **limits: Any) -> dict[str, Any]:
        """A SPARQL query through the server's ``/sparql`` endpoint (its sandbox and limits apply)."""
        headers = {"Content-Type": "application/sparql-query", "Accept": "application/sparql-results+json"}
        answer = web.request(
            web.join(self.url, "/sparql"),
            method="POST",
            body=text.encode(),
            headers=headers,
            limit=ANSWER_LIMIT,
        )
        if answer.status == 400:
            from kcf.errors import QueryError

            raise QueryError(str(answer.json().get("error", ""))[:500])
        return self._checked(answer).json()

    def verify(self) -> list[str]:
        """Pull every item's blob and check its hash and layout; one line per problem."""
        problems = []
        for summary in self.list():
            try:
                self.load(summary.id)
            except KnowledgeError as error:
                problems.append(f"item {summary.id}: {error}")
        return problems
