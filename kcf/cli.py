"""The ``kcf`` command: a thin shell over the library.

Each area registers its subcommands from its own module in :mod:`kcf.commands` (``oitm``: ``agents``,
``resolve``, ``query``; ``sim``: ``simulate``, ``bench``; ``experiment``: ``run``, ``report``, ``reproduce``;
``validate``: ``validate``; ``protege``: ``roundtrip``). The command modules are imported statically and
are cheap to import: each handler imports the library it needs when it runs, so ``kcf --version`` and
``kcf --help`` load no ontology, numba or rdflib. A handler returns an :class:`~kcf.errors.ExitStatus`; a
:class:`~kcf.errors.KcfError` is printed in one or two lines (no traceback) and exits 2, and so are the
failures no check can foresee: a MemoryError, an OSError (a full disk, ENOSPC), a RecursionError (input
nested too deeply), a UnicodeDecodeError (input that is not UTF-8).

A reader that leaves early (``kcf run exp.yaml | head -1``, ``kcf query ... | head``) changes nothing but
the output: the rest of stdout (and stderr) is dropped, the command finishes its work and exits with the
status it would have had (0 for a finished run). Not 141 (128 + SIGPIPE, a process killed by the closed
pipe): the run did finish and its results are on disk, and ``set -o pipefail`` must not fail a pipeline
because ``head`` stopped reading (:class:`ClosedPipeGuard`).

>>> main(["--version"])
kcf 0.1.0
0
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import os
import sys
from collections.abc import Iterator, Sequence
from typing import Any, TextIO

from kcf import __version__
from kcf.commands import diff, experiment, explain, knowledge, oitm, protege, serve, sim, sweep, validate
from kcf.errors import ExitStatus, KcfError

COMMAND_MODULES = (oitm, sim, experiment, sweep, validate, protege, diff, explain, knowledge, serve)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every command module's subcommands registered."""
    parser = argparse.ArgumentParser(prog="kcf", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in COMMAND_MODULES:
        module.register(sub)
    return parser


@functools.cache
def shared_parser() -> argparse.ArgumentParser:
    """:func:`build_parser`'s parser, built once a process (about 20 ms: every command's options), for the
    many :func:`main` calls of one process (a notebook, a script, the tests). It is only read: argparse keeps
    nothing of a parse in it, and :func:`_main` copies the list values of the result (a default list is the
    parser's own object). Its handlers are the functions registered when it was built: replace a function a
    handler calls, not the handler; no default is computed at build time (``--jobs``: when the run starts)."""
    return build_parser()


class ClosedPipeGuard:
    """A standard stream whose reader may leave: once a write or flush meets a closed pipe
    (BrokenPipeError), everything after is dropped, and the stream's file descriptor is pointed at
    ``os.devnull`` so that the interpreter's last flush does not fail again (the recipe of Python's
    ``signal`` documentation). Every other attribute is the stream's own.

    >>> class Closed:
    ...     def write(self, text): raise BrokenPipeError(32, "Broken pipe")
    >>> guard = ClosedPipeGuard(Closed())
    >>> guard.write("lost"), guard.closed_pipe
    (4, True)
    """

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.closed_pipe = False

    def write(self, text: str) -> int:
        if not self.closed_pipe:
            try:
                return self.stream.write(text)
            except BrokenPipeError:
                self._drop()
        return len(text)

    def flush(self) -> None:
        if not self.closed_pipe:
            try:
                self.stream.flush()
            except BrokenPipeError:
                self._drop()

    def _drop(self) -> None:
        self.closed_pipe = True
        with contextlib.suppress(OSError, ValueError, AttributeError):  # a stream without a descriptor
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, self.stream.fileno())
            os.close(devnull)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.stream, name)


@contextlib.contextmanager
def guarded_streams() -> Iterator[None]:
    """stdout and stderr in a :class:`ClosedPipeGuard` while the command runs, flushed at its end."""
    streams = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = ClosedPipeGuard(sys.stdout), ClosedPipeGuard(sys.stderr)  # type: ignore[assignment]
    try:
        yield
        sys.stdout.flush()
        sys.stderr.flush()
    finally:
        sys.stdout, sys.stderr = streams


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (the console script exits with it)."""
    with guarded_streams():
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    parser = shared_parser()
    try:
        args, extra = parser.parse_known_args(argv)
        for name, value in vars(args).items():
            if isinstance(value, list):
                setattr(args, name, list(value))  # never the parser's default list itself
        if extra and (not hasattr(args, "overrides") or any(item.startswith("-") for item in extra)):
            parser.error(f"unrecognized arguments: {' '.join(extra)}")
        if extra:  # ``kcf sweep``: key=value overrides may follow its options, as in Hydra
            args.overrides = [*args.overrides, *extra]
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
        return _error(args.command, str(err), err.hint)
    except MemoryError as err:  # a limit kcf does not check beforehand: one line, not a traceback
        detail = f" ({str(err)[:200]})" if str(err) else ""
        hint = "fewer --jobs, a smaller grid, or fewer episodes or seeds"
        return _error(args.command, f"out of memory{detail}", hint)
    except OSError as err:  # a full disk (ENOSPC) or an I/O error where kcf wrote or read without a check
        where = f": {err.filename}" if err.filename else ""
        return _error(args.command, f"{err.strerror or err}{where}", "what was written before is kept")
    except RecursionError:
        return _error(args.command, "the input is nested too deeply to be read", None)
    except UnicodeDecodeError as err:
        return _error(args.command, f"an input file is not UTF-8 text ({err.reason})", "save it as UTF-8")
    except KeyboardInterrupt:
        print(f"kcf {args.command}: interrupted", file=sys.stderr)
        return int(ExitStatus.INTERRUPTED)


def _error(command: str, message: str, hint: str | None) -> int:
    """Print ``kcf COMMAND: error: MESSAGE`` (and a hint) on stderr; the exit status of an error (2)."""
    print(f"kcf {command}: error: {message}", file=sys.stderr)
    if hint:
        print(f"  hint: {hint}", file=sys.stderr)
    return int(ExitStatus.ERROR)


def run() -> None:  # pragma: no cover - console-script shim
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    run()
