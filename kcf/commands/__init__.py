"""Subcommands of ``kcf``, one module per area; each exposes ``register(subparsers)``.

A handler is set with ``parser.set_defaults(handler=fn)``; ``fn(args)`` returns an ``ExitStatus``.
"""
