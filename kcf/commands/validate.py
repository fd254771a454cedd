"""``kcf validate``: check ontologies, queries and experiments; exit 0 clean, 1 findings, 2 usage error.

A thin shell over :func:`kcf.validate.validate`: it parses the options, renders the report in the chosen
format (to stdout, or atomically to ``--output``) and maps it to an :class:`~kcf.errors.ExitStatus`.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from kcf.commands.oitm import add_allow_service
from kcf.errors import ExitStatus, KcfError
from kcf.vocabulary import CONSISTENCY_REASONERS, OWL_PROFILES, REPORT_FORMATS, VALIDATE_MAX_FILE_SIZE

SIZE_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30}


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``validate`` to the ``kcf`` command."""
    parser = subparsers.add_parser(
        "validate",
        help="check the ontologies, queries and experiments (syntax, imports, OWL 2 DL, HTL, SHACL)",
        description="Check ontologies for CI and Protégé users. Exit 0: clean; 1: findings at or above "
        "--fail-on; 2: usage error or unreadable input. --list-checks lists the checks.",
    )
    parser.add_argument(
        "paths",
        nargs="*",
        type=Path,
        metavar="PATHS",
        help="files or folders (default: ontologies/ queries/ experiments/ of the working directory)",
    )
    parser.add_argument(
        "--reasoner",
        choices=CONSISTENCY_REASONERS,
        default="hermit",
        help="DL reasoner for consistency and unsatisfiable classes (default: hermit)",
    )
    parser.add_argument(
        "--format",
        dest="output_format",
        choices=REPORT_FORMATS,
        default="text",
        help="text (table), json, junit (XML) or github (Actions annotations)",
    )
    parser.add_argument(
        "--fail-on", choices=("error", "warning"), default="error",
        help="lowest severity that makes the exit status 1 (default: error)",
    )
    parser.add_argument(
        "--output", type=Path, metavar="FILE", help="write the report to FILE (atomically) instead of stdout"
    )
    parser.add_argument(
        "--skip",
        action="append",
        default=[],
        metavar="CHECK",
        help="a check identifier not to run (repeatable), e.g. KCF-DL-PROFILE",
    )
    add_profiles(parser)
    add_allow_service(parser, "a check query")
    parser.add_argument(
        "--list-checks", action="store_true", help="print the checks (id, severity, what) and exit"
    )
    add_limits(parser)
    parser.set_defaults(handler=run)


def add_profiles(parser: argparse.ArgumentParser) -> None:
    """``--profile`` (the OWL 2 profile) and ``--profile-file`` (the severity profile)."""
    parser.add_argument(
        "--profile",
        dest="owl_profile",
        choices=OWL_PROFILES,
        default="DL",
        help="OWL 2 profile checked besides DL (KCF-OWL-PROFILE): EL, QL or RL (default: DL alone)",
    )
    parser.add_argument(
        "--profile-file",
        type=Path,
        metavar="FILE",
        help="severity profile: one 'CHECK-ID error|warning|info|skip' a line, as ROBOT report --profile",
    )


def add_limits(parser: argparse.ArgumentParser) -> None:
    """``--max-file-size``: the largest file read (issue 13: a 50 MB ontology took 455 s and 2.8 GB)."""
    parser.add_argument(
        "--max-file-size",
        type=file_size,
        default=VALIDATE_MAX_FILE_SIZE,
        metavar="SIZE",
        help=f"largest file read, e.g. 500K, 64M, 1G (default: {VALIDATE_MAX_FILE_SIZE // 2**20}M)",
    )


def file_size(text: str) -> int:
    """An argparse type: a size in bytes, with an optional K, M or G (binary units, ``64M``, ``1.5G``).

    >>> file_size("64M"), file_size("512k"), file_size("1000")
    (67108864, 524288, 1000)
    """
    found = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([kKmMgG]?)(?:i?B)?\s*", text)
    if found is None or float(found.group(1)) <= 0:
        raise argparse.ArgumentTypeError(f"expected a size such as 64M or 500K, got {text[:40]!r}")
    return int(float(found.group(1)) * SIZE_UNITS[found.group(2).upper()])


def default_paths(working_dir: Path) -> list[Path]:
    """``ontologies/``, ``queries/``, ``experiments/`` of the working directory (those that exist), so that
    ``kcf validate`` in any project checks that project.

    Raises:
        KcfError: the working directory has none of them: validating something else (kcf's own ontologies)
            would let a CI job or a pre-commit hook run from the wrong folder pass.
    """
    names = ("ontologies", "queries", "experiments")
    found = [working_dir / name for name in names if (working_dir / name).is_dir()]
    if not found:
        raise KcfError(
            f"no {', '.join(name + '/' for name in names)} folder here ({working_dir}) and no PATHS given",
            hint="run it in your project's root, or name the folders: kcf validate path/to/ontologies",
        )
    return [path.relative_to(working_dir) for path in found]


def run(args: argparse.Namespace) -> ExitStatus:
    """Validate, print (or write) the report, and map it to the exit status: 0 clean, 1 findings at or
    above ``--fail-on`` (2, a usage error or unreadable input, comes from the KcfError raised)."""
    from kcf.validate import validate
    from kcf.validate.formats import render, render_checks
    from kcf.validate.loading import load_sources
    from kcf.validate.runner import check_options
    from kcf.validate.severity import read_profile_file

    if args.list_checks:
        print(render_checks())
        return ExitStatus.OK
    paths = args.paths or default_paths(Path.cwd())
    severities = read_profile_file(args.profile_file) if args.profile_file else {}
    check_options(args.reasoner, args.skip, args.owl_profile)  # a usage error before minutes of parsing
    sources = load_sources(paths, max_file_size=args.max_file_size, progress=say)
    report = validate(
        sources, reasoner=args.reasoner, skip=args.skip, allow_service=args.allow_service,
        owl_profile=args.owl_profile, severities=severities,
    )
    import shutil

    # no terminal (a file, a pipe, a CI log): as wide as the rows, so that no IRI or path is broken
    width = None if args.output or not sys.stdout.isatty() else max(80, shutil.get_terminal_size().columns)
    text = render(report, args.output_format, fail_on=args.fail_on, width=width)
    if args.output:
        write_atomically(args.output, text + "\n")
        if args.output_format != "text":
            print(f"kcf validate: {len(report.findings)} finding(s); report written to {args.output}")
    else:
        print(text)  # `kcf validate | head`: the rest is dropped, the exit status still counts (kcf.cli)
    return ExitStatus.VIOLATIONS if report.exit_code(args.fail_on) else ExitStatus.OK


def say(message: str) -> None:
    """Progress on large inputs, on stderr (stdout may be a JSON or JUnit report)."""
    print(f"kcf validate: {message}", file=sys.stderr, flush=True)


def write_atomically(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`kcf.fileio.atomic_write_text`).

    Raises:
        KcfError: the folder cannot be created or the file cannot be written (exit status 2).
    """
    from kcf.fileio import atomic_write_text

    try:
        atomic_write_text(path, text)
    except OSError as error:
        raise KcfError(f"cannot write the report: {error.strerror or error}", file=str(path)) from error
