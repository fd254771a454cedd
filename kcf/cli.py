"""The ``kcf`` command: a thin shell over the library.

Each area registers its subcommands from its own module in :mod:`kcf.commands` (``oitm``: ``agents``,
``resolve``, ``query``; ``sim``: ``simulate``, ``bench``; ``experiment``: ``run``, ``report``, ``reproduce``;
``validate``: ``validate``; ``protege``: ``roundtrip``). The command modules are imported statically and
are cheap to import: each handler imports the library it needs when it runs, so ``kcf --version`` and
``kcf --help`` load no ontology, numba or rdflib. A handler returns an :class:`~kcf.errors.ExitStatus`; a
:class:`~kcf.errors.KcfError` (or a MemoryError) is printed in one or two lines (no traceback) and exits 2.

>>> main(["--version"])
kcf 0.1.0
0
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from kcf import __version__
from kcf.commands import diff, experiment, oitm, protege, sim, validate
from kcf.errors import ExitStatus, KcfError

COMMAND_MODULES = (oitm, sim, experiment, validate, protege, diff)  # diff: ``diff``


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every command module's subcommands registered."""
    parser = argparse.ArgumentParser(prog="kcf", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in COMMAND_MODULES:
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (the console script exits with it)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed the usage error (or the help: status 0)
        return int(ExitStatus.ERROR) if exc.code else int(ExitStatus.OK)
    if args.version:
        print(f"kcf {__version__}")
        return int(ExitStatus.OK)
    if not getattr(args, "handler", None):
        parser.print_help()
        return int(ExitStatus.ERROR)
    try:
        return int(ExitStatus(args.handler(args)))
    except KcfError as err:
        print(f"kcf {args.command}: error: {err}", file=sys.stderr)
        if err.hint:
            print(f"  hint: {err.hint}", file=sys.stderr)
        return int(ExitStatus.ERROR)
    except MemoryError as err:  # a limit kcf does not check beforehand: one line, not a traceback
        detail = f" ({str(err)[:200]})" if str(err) else ""
        print(f"kcf {args.command}: error: out of memory{detail}", file=sys.stderr)
        print("  hint: fewer --jobs, a smaller grid, or fewer episodes or seeds", file=sys.stderr)
        return int(ExitStatus.ERROR)
    except KeyboardInterrupt:
        print(f"kcf {args.command}: interrupted", file=sys.stderr)
        return int(ExitStatus.INTERRUPTED)


def run() -> None:  # pragma: no cover - console-script shim
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    run()
