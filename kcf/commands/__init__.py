"""Subcommands of ``kcf``, one module per area; each exposes ``register(subparsers)``.

A handler is set with ``parser.set_defaults(handler=fn)``; ``fn(args)`` returns an ``ExitStatus``.
"""

ROOT_HELP = "the root ontology file of the folder (default: the one no other ontology of the catalog imports)"
"""The help of ``--root``, on every command that takes ``--ontologies``."""
