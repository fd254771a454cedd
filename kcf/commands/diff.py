"""``kcf diff`` and ``kcf docs``, for CI: what an ontology edit changes; the ontologies' HTML pages.

``kcf diff``: what an ontology edit changes, in the ontologies and in every resolved mapping.

- ``kcf diff OLD NEW``: two ontology folders.
- ``kcf diff --git REV1..REV2 [--path ontologies]``: the folder at two git revisions of the repository of the
  working directory (``REV1..`` compares with the working tree).

``--format text|markdown|json`` (Markdown: a pull-request comment). Exit status 0 when no resolved mapping
changed (statements may have), 1 when one did, 2 on an error (a folder that does not load names its file).

``kcf docs --out DIR [--ontologies DIR] [--root FILE] [--no-pages]``: one pyLODE page per ontology file and an
``index.html`` with the agent types' action tables and every resolved mapping table
(:mod:`kcf.validate.htmldocs`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from kcf.commands import ROOT_HELP, add_cache_option, knowledge_cache
from kcf.commands.oitm import print_notes
from kcf.errors import ExitStatus, KcfError
from kcf.vocabulary import CLOSURE_REASONERS, DEFAULT_REASONER, DIFF_FORMATS


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``diff`` to the ``kcf`` command."""
    parser = subparsers.add_parser(
        "diff", help="what an ontology edit changes: statements by label, and every resolved mapping"
    )
    parser.add_argument("folders", nargs="*", type=Path, metavar="FOLDER", help="OLD and NEW folders")
    parser.add_argument("--git", metavar="REV1..REV2", help="compare the ontology folder at two revisions")
    parser.add_argument(
        "--path", type=Path, default=Path("ontologies"), help="the ontology folder in the repository (--git)"
    )
    parser.add_argument("--format", choices=DIFF_FORMATS, default="text", dest="output_format", help="format")
    parser.add_argument("--reasoner", choices=CLOSURE_REASONERS, default=DEFAULT_REASONER, help="reasoner")
    add_cache_option(parser)
    parser.set_defaults(handler=diff_command)

    docs = subparsers.add_parser("docs", help="HTML pages of the ontologies (pyLODE) and the mapping tables")
    docs.add_argument("--out", type=Path, required=True, metavar="DIR", help="where the pages go")
    docs.add_argument("--ontologies", type=Path, default=None, metavar="DIR", help="ontology folder")
    docs.add_argument("--root", default=None, metavar="FILE", help=ROOT_HELP)
    docs.add_argument("--reasoner", choices=CLOSURE_REASONERS, default=DEFAULT_REASONER, help="reasoner")
    docs.add_argument("--no-pages", action="store_true", help="only index.html (no pyLODE)")
    docs.set_defaults(handler=docs_command)


def docs_command(args: argparse.Namespace) -> ExitStatus:
    """Write the pages, say where."""
    from kcf.semantic.oitm import load_knowledge_base
    from kcf.validate.htmldocs import write_ontology_docs

    root = {"root": args.root} if args.root is not None else {}
    kb = load_knowledge_base(args.ontologies, args.reasoner, **root)
    print_notes(kb)
    kb.resolve_all()
    written = write_ontology_docs(kb, args.out, pages=not args.no_pages)
    print(f"kcf docs: {len(written)} page(s) written to {args.out} (open {written[-1]})")
    return ExitStatus.OK


def diff_command(args: argparse.Namespace) -> ExitStatus:
    """Compare, print the report, exit 1 when a mapping changed."""
    from kcf.validate.diff import diff_folders, git_folders, temporary_folder
    from kcf.validate.diff_format import render_diff

    cache_dir = knowledge_cache(args)
    with temporary_folder() as scratch:
        if args.git:
            if args.folders:
                raise KcfError("give either two folders or --git REV1..REV2, not both")
            old, new = git_folders(args.git, args.path, Path(scratch))
            first, _, second = args.git.partition("..")
            names = (f"{first}:{args.path.as_posix()}", f"{second or 'working tree'}:{args.path.as_posix()}")
        elif len(args.folders) == 2:
            old, new = args.folders
            names = (str(old), str(new))
        else:
            raise KcfError("kcf diff wants two folders (OLD NEW) or --git REV1..REV2")
        diff = diff_folders(
            old, new, reasoner=args.reasoner, cache_dir=cache_dir, names=names, on_load=print_notes
        )
    print(render_diff(diff, args.output_format))
    return ExitStatus.VIOLATIONS if diff.mappings_changed else ExitStatus.OK
