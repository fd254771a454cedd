"""Subcommands of ``kcf``, one module per area; each exposes ``register(subparsers)``.

A handler is set with ``parser.set_defaults(handler=fn)``; ``fn(args)`` returns an ``ExitStatus``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

ROOT_HELP = "the root ontology file of the folder (default: the one no other ontology of the catalog imports)"
"""The help of ``--root``, on every command that takes ``--ontologies``."""


def add_cache_option(parser: argparse.ArgumentParser) -> None:
    """``--no-cache``, on every command that loads ontologies."""
    parser.add_argument(
        "--no-cache",
        action="store_true",
        help="load and reason afresh, without reading or writing the cache of the closed ontologies",
    )


def knowledge_cache(args: argparse.Namespace) -> Path | None:
    """Where the closed ontologies are cached (:mod:`kcf.semantic.cache`): the user cache folder, or None
    under ``--no-cache``."""
    if getattr(args, "no_cache", False):
        return None
    from platformdirs import user_cache_path

    return user_cache_path("kcf")
