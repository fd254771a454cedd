"""``kcf agents``, ``kcf resolve`` and ``kcf query``: the ontology side of kcf on the command line.

- ``kcf agents [--json]``: the agent types read from the ontology, their sight and actions.
- ``kcf resolve --source hunter1 --target hunter3 [--source-task 2v1 --target-task 3v1] [--json]``: the
  mapping table (target element -> source elements, the class where they met and its level) and its warnings.
- ``kcf query FILE.rq --bind target=hunter3 [--json | --csv] [--allow-service]``: any SPARQL query, run on the
  closed ontology; it reads no file and opens no connection (SERVICE only with ``--allow-service``).

Each takes ``--ontologies DIR`` (default: the shipped ``ontologies/``), ``--root FILE`` (default: found
through the catalog), ``--reasoner owlrl|hermit|none`` and
``--no-cache``. Without it the closed ontologies and what was read from them are cached in the user cache
folder (``$XDG_CACHE_HOME/kcf`` on Linux; :mod:`kcf.semantic.cache`), keyed by the files' contents and the
reasoner: a second run on unchanged files neither reasons nor runs the mapping queries.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from kcf.commands import ROOT_HELP, add_cache_option, knowledge_cache
from kcf.errors import ExitStatus
from kcf.vocabulary import CLOSURE_REASONERS, DEFAULT_REASONER, LEVEL

if TYPE_CHECKING:  # the handlers import rdflib, rich and the semantic stage when they run
    from rdflib import Graph
    from rdflib.term import Node
    from rich.console import Console

    from kcf.semantic.oitm import KnowledgeBase
    from kcf.semantic.sparql import LoadedQuery


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``agents``, ``resolve`` and ``query`` to the ``kcf`` command."""
    agents = subparsers.add_parser("agents", help="list the agent types and their actions from the ontology")
    _common(agents)
    agents.add_argument("--json", action="store_true", help="print JSON instead of a table")
    agents.set_defaults(handler=agents_command)

    resolve = subparsers.add_parser("resolve", help="resolve the inter-task mapping between two agent types")
    _common(resolve)
    resolve.add_argument("--source", required=True, help="source agent type (whose knowledge is reused)")
    resolve.add_argument("--target", required=True, help="target agent type (who reuses it)")
    resolve.add_argument(
        "--source-task", default="2v1", help="task the knowledge was learned in (default 2v1)"
    )
    resolve.add_argument(
        "--target-task", default=None, help="task it is reused in (default: the source task)"
    )
    resolve.add_argument("--json", action="store_true", help="print JSON (with the compiled arrays)")
    resolve.set_defaults(handler=resolve_command)

    query = subparsers.add_parser(
        "query", help="run a SPARQL query file on the ontology closed under reasoning"
    )
    _common(query)
    query.add_argument("file", help="a .rq file, or the name of one in queries/ (e.g. action_mapping)")
    query.add_argument(
        "--bind",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help='bind a variable: VALUE is a CURIE (agt:hunter3), an <IRI>, an agent/task name, or a "literal"',
    )
    add_allow_service(query, "the query")
    output = query.add_mutually_exclusive_group()
    output.add_argument("--json", action="store_true", help="print the solutions as JSON")
    output.add_argument("--csv", action="store_true", help="print the solutions as CSV")
    query.set_defaults(handler=query_command)


def add_allow_service(parser: argparse.ArgumentParser, queries: str) -> None:
    """``--allow-service`` (``kcf query``, ``kcf validate``): without it a SERVICE is refused."""
    parser.add_argument(
        "--allow-service",
        action="store_true",
        help=f"let a SERVICE <http(s)://...> in {queries} ask that endpoint (else kcf opens no connection)",
    )


def _common(parser: argparse.ArgumentParser) -> None:
    """The ``--ontologies`` and ``--reasoner`` options every ontology command takes."""
    parser.add_argument("--ontologies", type=Path, default=None, metavar="DIR", help="ontology folder")
    parser.add_argument("--root", default=None, metavar="FILE", help=ROOT_HELP)
    parser.add_argument(
        "--reasoner",
        choices=CLOSURE_REASONERS,
        default=DEFAULT_REASONER,
        help=f"reasoner (default {DEFAULT_REASONER})",
    )
    add_cache_option(parser)


def _load(args: argparse.Namespace) -> KnowledgeBase:
    """The knowledge base of ``--ontologies`` under ``--reasoner``, through the user cache unless
    ``--no-cache``."""
    from kcf.semantic.oitm import load_knowledge_base

    root = {"root": args.root} if args.root is not None else {}  # without: the root the catalog gives
    kb = load_knowledge_base(args.ontologies, args.reasoner, cache_dir=knowledge_cache(args), **root)
    print_notes(kb)
    return kb


def print_notes(kb: KnowledgeBase, side: str | None = None) -> None:
    """Print the loader's notes on ``kb`` to stderr, one ``note: ...`` line each (a file whose content is not
    in the format its name suggests): every command that loads ontologies tells the user the same way.
    ``side`` names the folder when a command loads two (``kcf diff``: ``note: OLD: ...``)."""
    for note in kb.notes:
        print(f"note: {side}: {note}" if side else f"note: {note}", file=sys.stderr)


def _console() -> Console:
    """A console on stdout as wide as the terminal (160 columns when piped), without syntax colouring."""
    import shutil

    from rich.console import Console

    width = shutil.get_terminal_size((160, 40)).columns if sys.stdout.isatty() else 160
    return Console(file=sys.stdout, width=max(width, 100), highlight=False)


def agents_command(args: argparse.Namespace) -> ExitStatus:
    """Print the agent types: role, sight, and each action's index, displacement and classes."""
    from kcf.semantic.hierarchy import local_name

    kb = _load(args)
    if args.json:
        listing = [
            {
                "name": agent.name,
                "iri": agent.iri,
                "label": agent.label,
                "role": agent.role,
                "sight_metric": agent.sight_metric,
                "sight_radius": agent.sight_radius,
                "actions": [
                    {
                        "index": action.index,
                        "name": action.name,
                        "label": action.label,
                        "dx": action.dx,
                        "dy": action.dy,
                        "classes": [local_name(c) for c in action.classes],
                    }
                    for action in agent.actions
                ],
            }
            for agent in kb.agent_types.values()
        ]
        print(json.dumps(listing, indent=2))
        return ExitStatus.OK
    from rich.table import Table

    console = _console()
    for agent in kb.agent_types.values():
        table = Table(
            title=f"{agent.name} ({agent.role}; sight {agent.sight_metric} <= {agent.sight_radius})"
        )
        for column in ("index", "action", "dx", "dy", "classes (most specific first)"):
            table.add_column(column)
        for action in agent.actions:
            classes = ", ".join(local_name(c) for c in action.classes)
            table.add_row(str(action.index), action.name, str(action.dx), str(action.dy), classes)
        console.print(table)
    return ExitStatus.OK


def resolve_command(args: argparse.Namespace) -> ExitStatus:
    """Print the χ_A and χ_S mapping tables, with meeting classes, levels and warnings."""
    from kcf.semantic.oitm import mapping_as_dict

    kb = _load(args)
    mapping = kb.resolve(args.source, args.target, args.source_task, args.target_task)
    if args.json:
        print(json.dumps(mapping_as_dict(mapping) | {"reasoner": kb.reasoner}, indent=2))
        return ExitStatus.OK
    from rich.table import Table

    console = _console()
    for title, matches in (
        (
            f"actions: {mapping.target_agent} (target) <- {mapping.source_agent} (source)",
            mapping.action_matches,
        ),
        (
            f"state slots: {mapping.target_task} (target) <- {mapping.source_task} (source)",
            mapping.slot_matches,
        ),
    ):
        table = Table(title=title)
        for column in ("target", "source(s)", "weight(s)", "met at", LEVEL):
            table.add_column(column)
        for match in matches:
            table.add_row(
                match.target,
                ", ".join(match.sources) or "(none: no transfer)",
                ", ".join(f"{weight:g}" for weight in match.weights),
                ", ".join(match.meet_classes),
                "" if match.level is None else str(match.level),
            )
        console.print(table)
    console.print(f"state combos (target slot filling each source slot): {mapping.state_combos.tolist()}")
    console.print(f"reasoner: {kb.reasoner}; ontologies: {kb.directory}", markup=False)
    for warning in mapping.warnings:
        console.print(f"warning: {warning}", markup=False)
    return ExitStatus.OK


def query_command(args: argparse.Namespace) -> ExitStatus:
    """Run a query file with ``--bind`` values on the closed graph and print its answer.

    A SELECT query prints its solutions (a table, ``--json`` or ``--csv``); an ASK query ``true`` or
    ``false``; a CONSTRUCT or DESCRIBE query the graph it builds (Turtle, ``--json``: JSON-LD, ``--csv``: one
    subject,predicate,object row per triple).

    The query reads the closed graph and nothing else (:mod:`kcf.semantic.sandbox`): an update, a ``FROM``
    naming no loaded graph and (without ``--allow-service``) a ``SERVICE`` are refused before it runs.

    Raises:
        QueryError: a bad ``--bind`` (no ``=``, unknown variable, a variable bound twice), a query file that
            is not UTF-8, a refused or a failing query.
    """
    from kcf.semantic.bindings import parse_bindings, plan_bindings
    from kcf.semantic.sparql import load_query, run_query

    query = load_query(args.file)
    kb = _load(args)
    bindings = parse_bindings(args.bind, query, kb)
    _note_unknown_iris(bindings, kb.graph)
    plan = plan_bindings(query, bindings)
    result = run_query(kb.graph, query, plan.initial, allow_service=args.allow_service)
    if result.type == "ASK":
        _print_ask(bool(result.askAnswer), args)
    elif result.type in ("CONSTRUCT", "DESCRIBE"):
        _print_graph(result.graph, args)  # type: ignore[arg-type]
    else:
        names = [str(variable) for variable in result.vars or []]
        solutions = [dict(zip(names, row, strict=True)) for row in result]  # type: ignore[arg-type]
        kept = [solution for solution in solutions if plan.keeps(solution)]
        _print_solutions(query, kept, args)
        if not kept:
            _note_bare_words(args.bind, kb)
    return ExitStatus.OK


def _note_bare_words(texts: list[str], kb: KnowledgeBase) -> None:
    """After an empty answer: say which ``--bind`` values were bare words bound as strings, not names (the
    likely cause: a misspelt agent type or task), with the near names."""
    import difflib

    for text in texts:
        value = text.partition("=")[2].strip()
        if re.fullmatch(r"[A-Za-z_][\w-]*", value) and value not in kb.agent_types and value not in kb.tasks:
            near = difflib.get_close_matches(value, [*kb.agent_types, *kb.tasks], n=3, cutoff=0.6)
            print(
                f"kcf query: note: {value!r} is no agent type ({', '.join(sorted(kb.agent_types))}) or task "
                f'({", ".join(sorted(kb.tasks))}); it was bound as the string "{value}"'
                + (f"; did you mean {' or '.join(near)}?" if near else ""),
                file=sys.stderr,
            )


def _note_unknown_iris(bindings: dict[str, Node], graph: Graph) -> None:
    """Warn about a ``--bind`` IRI that occurs nowhere in the closed graph (``agt:huntr1``: the query can only
    answer nothing for it), with the IRIs of the graph nearest to it."""
    import difflib

    from rdflib import URIRef

    from kcf.semantic.bindings import show_term

    for name, term in bindings.items():
        if not isinstance(term, URIRef) or any(
            pattern in graph for pattern in ((term, None, None), (None, term, None), (None, None, term))
        ):
            continue
        known = {show_term(node) for node in graph.all_nodes() if isinstance(node, URIRef)}
        near = difflib.get_close_matches(show_term(term), sorted(known), n=3, cutoff=0.6)
        print(
            f"kcf query: warning: --bind {name}={show_term(term)}: this IRI occurs nowhere in the ontologies"
            + (f"; did you mean {' or '.join(near)}?" if near else ""),
            file=sys.stderr,
        )


def _print_solutions(
    query: LoadedQuery, solutions: list[dict[str, Node | None]], args: argparse.Namespace
) -> None:
    """A SELECT query's solutions as a table, JSON or CSV."""
    from kcf.semantic.bindings import show_term

    columns = [name.lstrip("?") for name in query.variables] or sorted(
        {key for row in solutions for key in row}
    )
    if args.json:
        print(json.dumps([{key: _plain(row.get(key)) for key in columns} for row in solutions], indent=2))
    elif args.csv:
        import csv

        writer = csv.writer(sys.stdout, lineterminator="\n")
        writer.writerow(columns)
        for row in solutions:
            writer.writerow(["" if row.get(key) is None else show_term(row.get(key)) for key in columns])
    else:
        from rich.table import Table
        from rich.text import Text

        console = _console()
        console.print(f"{query.path.name}: {len(solutions)} solution(s)", markup=False)
        table = Table()
        for key in columns:
            table.add_column(key)
        for row in solutions:
            table.add_row(*(Text("" if row.get(key) is None else show_term(row.get(key))) for key in columns))
        console.print(table)  # Text cells: a "[bracketed]" label is data, not rich markup


def _print_ask(answer: bool, args: argparse.Namespace) -> None:
    """An ASK query's answer: ``true``/``false`` (JSON ``{"ask": true}``, CSV a one-column table)."""
    if args.json:
        print(json.dumps({"ask": answer}))
    elif args.csv:
        print(f"ask\n{str(answer).lower()}")
    else:
        print(str(answer).lower())


def _print_graph(graph: Graph, args: argparse.Namespace) -> None:
    """A CONSTRUCT/DESCRIBE query's graph: Turtle with the shared prefixes, JSON-LD, or CSV triples."""
    from kcf.semantic.bindings import show_term
    from kcf.semantic.sparql import prefix_map

    if args.csv:
        import csv

        writer = csv.writer(sys.stdout, lineterminator="\n")
        writer.writerow(["subject", "predicate", "object"])
        for triple in sorted(graph):
            writer.writerow([show_term(term) for term in triple])
        return
    for prefix, namespace in prefix_map().items():
        graph.bind(prefix, namespace, override=True)
    print(graph.serialize(format="json-ld" if args.json else "turtle").rstrip("\n"))


def _plain(term: Node | None) -> Any:
    """A term for JSON: IRIs as strings, literals as their Python value when JSON can hold it."""
    from rdflib import Literal

    if term is None:
        return None
    if isinstance(term, Literal):
        value = term.toPython()
        return value if isinstance(value, str | int | float | bool) else str(term)
    return str(term)
