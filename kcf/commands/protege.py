"""``kcf roundtrip``: open and save the ontologies with the OWL API, as Protégé does, and say what changed.

``kcf roundtrip --out DIR [--ontologies DIR] [--root FILE] [--format turtle|rdfxml|owlxml|both|all] [--json]``
writes the saved copy (every ontology of the imports closure, and the catalog) to ``--out`` and compares each
file with its copy, statement by statement. It exits 0 when every statement survived unchanged, 1 when the
OWL API dropped or added some (listed: an undeclared property it had to guess a declaration for, say), 2 on
an error.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from kcf.commands import ROOT_HELP
from kcf.errors import ExitStatus
from kcf.paths import ONTOLOGY_DIR
from kcf.vocabulary import ROUND_TRIP_FORMATS

if TYPE_CHECKING:  # the handler imports rdflib and the OWL API tooling when it runs
    from kcf.validate.protege import FileDifference

#: At most this many changed statements are printed per file (all of them with --json).
SHOWN_PER_FILE = 10


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``roundtrip`` to the ``kcf`` command."""
    parser = subparsers.add_parser(
        "roundtrip",
        help="save the ontologies again with the OWL API (as Protégé does) and report what changed",
    )
    parser.add_argument("--ontologies", type=Path, default=None, metavar="DIR", help="ontology folder")
    parser.add_argument("--root", default=None, metavar="FILE", help=ROOT_HELP)
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="where the saved copy goes")
    parser.add_argument(
        "--format",
        choices=ROUND_TRIP_FORMATS,
        default="turtle",
        help="turtle (same names, default), rdfxml (.owl names), owlxml (.owx names), both (RDF/XML in "
        "OUT/rdfxml) or all (also OWL/XML in OUT/owlxml)",
    )
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.set_defaults(handler=roundtrip_command)


def roundtrip_command(args: argparse.Namespace) -> ExitStatus:
    """Run the round trip, compare, print one line per file (and the changed statements)."""
    from kcf.validate.protege import compare_round_trip, round_trip

    directory = args.ontologies if args.ontologies is not None else ONTOLOGY_DIR
    round_trip(directory, args.out, args.format, root=args.root)
    report = compare_round_trip(directory, args.out, args.format, root=args.root)
    changed = [item for item in report if item.lost or item.added]
    if args.json:
        json.dump([_as_dict(item) for item in report], sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        for item in report:
            _print(item)
        verdict = "some statements changed" if changed else "every statement survived"
        print(f"{len(report)} file(s) saved to {args.out}: {verdict}")
    return ExitStatus.VIOLATIONS if changed else ExitStatus.OK


def _print(item: FileDifference) -> None:
    if not (item.lost or item.added):
        print(f"{item.source.name} -> {item.saved}: {item.statements} statements, all kept")
        return
    print(f"{item.source.name} -> {item.saved}: {len(item.lost)} lost, {len(item.added)} added")
    for sign, triples in (("-", item.lost), ("+", item.added)):
        lines = sorted(" ".join(term.n3() for term in triple) for triple in triples)
        for line in lines[:SHOWN_PER_FILE]:
            print(f"  {sign} {line}")
        if len(lines) > SHOWN_PER_FILE:
            print(f"  {sign} ... and {len(lines) - SHOWN_PER_FILE} more (--json lists them all)")


def _as_dict(item: FileDifference) -> dict[str, object]:
    return {
        "ontology": item.ontology,
        "source": str(item.source),
        "saved": str(item.saved),
        "statements": item.statements,
        "lost": sorted(" ".join(term.n3() for term in triple) for triple in item.lost),
        "added": sorted(" ".join(term.n3() for term in triple) for triple in item.added),
    }
