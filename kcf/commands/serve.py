"""``kcf serve --repo PATH [--host 127.0.0.1] [--port 8000] [--token-file FILE] [--runs DIR]``: the repository
over HTTP, with read-only web pages for a browser (and the reports of the run directories in DIR).

Reads are open; pushes need the bearer token from ``KCF_TOKEN`` or ``--token-file`` (without one, the server
accepts no push). ``--description-server URL`` keeps the descriptions in an ``oxigraph serve`` instead of the
folder's own store, so several ``kcf serve`` can share them. The server holds the folder's store open and
locked while it runs: other processes push through its URL.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from kcf.errors import ExitStatus, KnowledgeError


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``serve`` to the ``kcf`` command."""
    from kcf.commands.oitm import _common

    serve = subparsers.add_parser("serve", help="serve a knowledge repository over HTTP (FastAPI + uvicorn)")
    serve.add_argument("--repo", type=Path, required=True, metavar="PATH", help="the repository folder")
    serve.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    serve.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    serve.add_argument("--token-file", type=Path, help="file holding the bearer token for pushes")
    serve.add_argument("--max-upload", type=int, default=None, metavar="BYTES", help="largest blob accepted")
    serve.add_argument(
        "--query-timeout", type=float, default=10.0, metavar="S", help="seconds a /sparql query may run"
    )
    serve.add_argument(
        "--description-server", metavar="URL", help="an oxigraph serve holding the descriptions"
    )
    serve.add_argument(
        "--runs", type=Path, metavar="DIR", help="show the reports of the run directories in DIR at /runs"
    )
    _common(serve)
    serve.set_defaults(handler=serve_command)


def serve_command(args: argparse.Namespace) -> ExitStatus:
    """Run the service until interrupted."""
    from kcf.commands.oitm import _load
    from kcf.vocabulary import KNOWLEDGE_UPLOAD_LIMIT

    try:
        import uvicorn

        import kcf.knowledge.pages  # noqa: F401  (Jinja2, for the web pages)
        from kcf.knowledge.service import create_app
    except ImportError as error:
        raise KnowledgeError(
            f"kcf serve needs FastAPI, uvicorn and Jinja2: {error}", hint='pip install "kcf[serve]"'
        ) from None
    from kcf.knowledge import Repository

    if args.runs is not None and not args.runs.is_dir():
        raise KnowledgeError("--runs names no folder", file=str(args.runs))
    token = read_token(args.token_file) if args.token_file else os.environ.get("KCF_TOKEN") or None
    if token is None:
        print("kcf serve: no token (KCF_TOKEN or --token-file): pushes are refused", file=sys.stderr)
    options = {"max_upload_bytes": args.max_upload or KNOWLEDGE_UPLOAD_LIMIT}
    repo = Repository(
        args.repo,
        kb=_load(args),
        resident=not args.description_server,
        description_server=args.description_server,
        **options,
    )
    try:
        app = create_app(repo, token, query_timeout=args.query_timeout, runs=args.runs)
        uvicorn.run(app, host=args.host, port=args.port, log_level="warning")
    finally:
        repo.close()
    return ExitStatus.OK


def read_token(path: Path) -> str:
    """A bearer token from a file (its first line), bounded in size."""
    try:
        with open(path, "rb") as stream:
            text = stream.read(4097).decode("utf-8").strip()
    except (OSError, UnicodeDecodeError) as error:
        raise KnowledgeError(f"cannot read the token: {error}", file=str(path)) from None
    if not text or len(text) > 4096 or "\n" in text:
        raise KnowledgeError("a token file holds one line of at most 4096 characters", file=str(path))
    return text
