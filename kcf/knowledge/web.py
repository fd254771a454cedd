"""HTTP requests to the one server the user named, and nowhere else.

:func:`request` opens a URL with an opener made of the HTTP and HTTPS handlers only: no ``file:`` or ``ftp:``
handler, and no redirect handler, so a server cannot send kcf to another host or to a local file (a 3xx is an
error like a 4xx). Answers are read up to a limit. Used by the repository client
(:mod:`kcf.knowledge.client`) and by the shared description store (:mod:`kcf.knowledge.graphs`).
"""

from __future__ import annotations

import json
import urllib.error
import urllib.parse
import urllib.request
from dataclasses import dataclass
from typing import Any

from kcf.errors import KnowledgeError

SCHEMES = ("http://", "https://")


@dataclass(frozen=True)
class Answer:
    """An HTTP answer: status, content type and body (read up to the caller's limit)."""

    status: int
    content_type: str
    body: bytes

    def json(self) -> Any:
        try:
            return json.loads(self.body)
        except (ValueError, RecursionError):
            raise KnowledgeError(
                f"the server answered HTTP {self.status} with a body that is not JSON"
            ) from None


def _opener() -> urllib.request.OpenerDirector:
    opener = urllib.request.OpenerDirector()
    for handler in (
        urllib.request.HTTPHandler(),
        urllib.request.HTTPSHandler(),
        urllib.request.HTTPDefaultErrorHandler(),
        urllib.request.HTTPErrorProcessor(),
    ):
        opener.add_handler(handler)
    return opener


def is_url(text: str) -> bool:
    """True for an ``http://`` or ``https://`` URL (a repository given by URL rather than by folder)."""
    return text.startswith(SCHEMES)


def request(
    url: str,
    *,
    method: str = "GET",
    body: bytes | None = None,
    headers: dict[str, str] | None = None,
    limit: int,
    timeout: float = 60.0,
) -> Answer:
    """Send one request; the answer whatever its status (a 4xx is for the caller to read).

    Raises:
        KnowledgeError: not an http(s) URL, no connection, a redirect, or a body over ``limit`` bytes.
    """
    if not is_url(url):
        raise KnowledgeError("not an http:// or https:// URL", file=url)
    prepared = urllib.request.Request(url, data=body, method=method, headers=headers or {})
    try:
        with _opener().open(prepared, timeout=timeout) as response:
            return Answer(
                response.status, response.headers.get("Content-Type", ""), _read(response, limit, url)
            )
    except urllib.error.HTTPError as error:
        if 300 <= error.code < 400:
            raise KnowledgeError(
                f"the server redirects (HTTP {error.code}); kcf follows no redirect", file=url
            ) from None
        return Answer(error.code, error.headers.get("Content-Type", ""), _read(error, limit, url))
    except (urllib.error.URLError, OSError) as error:
        reason = getattr(error, "reason", error)
        if body is not None and isinstance(reason, (BrokenPipeError, ConnectionResetError)):
            raise KnowledgeError(
                f"the server closed the connection while the request ({len(body)} bytes) was sent",
                file=url,
                hint="a body far over the server's upload limit is cut off without an answer",
            ) from None
        raise KnowledgeError(f"cannot reach the server: {reason}", file=url) from None


def _read(stream: Any, limit: int, url: str) -> bytes:
    data = stream.read(limit + 1)
    if len(data) > limit:
        raise KnowledgeError(f"the server's answer is over {limit} bytes", file=url)
    return data


def join(base: str, path: str, **query: str) -> str:
    """``base`` + ``path`` with ``query`` encoded (values are never spliced unescaped)."""
    suffix = f"?{urllib.parse.urlencode(query)}" if query else ""
    return base.rstrip("/") + path + suffix
