"""``kcf knowledge list|show|push|pull|query|select|lineage|verify --repo PATH_OR_URL``.

``--repo`` is a folder (the embedded repository, created by the first push) or the URL of a ``kcf serve``.
Every subcommand takes ``--json``. ``push`` reads a Q-table file (``.npz``) and a description (JSON: agent,
task, grid_size, seed, episodes...; see docs/knowledge.md); ``pull`` writes an item's verified blob;
``verify`` rechecks every hash and description and exits 1 when it finds a problem. Pushes to a served
repository send the token of ``--token-file`` or ``KCF_TOKEN``.

>>> parser = __import__("argparse").ArgumentParser()
>>> register(parser.add_subparsers())
>>> parser.parse_args(["knowledge", "select", "--repo", "r", "--agent", "hunter3", "--task", "3v1"]).grid_size
7
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
from typing import Any

from kcf.commands.oitm import _common, _load
from kcf.errors import ExitStatus, KnowledgeError

LINEAGE_FORMATS = ("text", "dot", "png")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``knowledge`` (with its subcommands) to the ``kcf`` command."""
    knowledge = subparsers.add_parser(
        "knowledge", help="the knowledge repository: push, pull, select, lineage"
    )
    actions = knowledge.add_subparsers(dest="action", metavar="ACTION", required=True)
    commands = {
        "list": ("list the items (best mean steps first)", list_command),
        "show": ("show one item's description", show_command),
        "push": ("push a learned Q-table with its description", push_command),
        "pull": ("write an item's Q-table file (its hash checked)", pull_command),
        "query": ("a read-only SPARQL query over the descriptions and the ontologies", query_command),
        "select": (
            "choose knowledge for an agent in a task (own, else others' through OITM)",
            select_command,
        ),
        "lineage": ("the derivation tree of an item", lineage_command),
        "verify": ("recheck every item's hash and description", verify_command),
    }
    parsers = {}
    for name, (help_text, handler) in commands.items():
        parser = actions.add_parser(name, help=help_text)
        parser.add_argument("--repo", required=True, metavar="PATH_OR_URL", help="repository folder or URL")
        parser.add_argument("--json", action="store_true", help="print JSON")
        parser.add_argument("--token-file", type=Path, help="bearer token for pushes to a served repository")
        _common(parser)
        parser.set_defaults(handler=handler)
        parsers[name] = parser
    parsers["list"].add_argument("--agent", help="only this agent type's items")
    parsers["list"].add_argument("--task", help="only items of this task")
    for name in ("show", "pull", "lineage"):
        parsers[name].add_argument("id", help="the item's id (SHA-256 of its blob)")
    parsers["push"].add_argument("file", type=Path, help="the Q-table (.npz, as kcf writes it)")
    parsers["push"].add_argument("--description", type=Path, required=True, help="the description (JSON)")
    parsers["pull"].add_argument("--out", type=Path, required=True, help="the file to write")
    group = parsers["query"].add_mutually_exclusive_group(required=True)
    group.add_argument("file", nargs="?", type=Path, help="a .rq file")
    group.add_argument("--text", help="the query text")
    parsers["select"].add_argument("--agent", required=True, help="the agent type that observes the task")
    parsers["select"].add_argument("--task", required=True, help="the task it observes")
    parsers["select"].add_argument("--grid-size", type=int, default=7, help="the grid's side (default 7)")
    parsers["lineage"].add_argument(
        "--format", choices=LINEAGE_FORMATS, default="text", help="text, dot or png"
    )
    parsers["lineage"].add_argument("--out", type=Path, help="the file to write (png: required)")
    _register_cocreate(subparsers)


def _register_cocreate(subparsers: argparse._SubParsersAction) -> None:
    cycle = subparsers.add_parser(
        "cocreate", help="the paper's co-creation cycle: robots select, learn, push"
    )
    cycle.add_argument("--repo", required=True, metavar="PATH_OR_URL", help="repository folder or URL")
    cycle.add_argument("--out", type=Path, required=True, help="folder for cocreate.md/.json and lineage.png")
    cycle.add_argument("--episodes", type=int, default=300, help="episodes per robot and arm (default 300)")
    cycle.add_argument("--seed", type=int, default=0, help="the cycle's seed")
    cycle.add_argument("--grid-size", type=int, default=5, help="the grid's side (default 5)")
    cycle.add_argument(
        "--preset", default="closest-levels", help="game rules preset (default closest-levels)"
    )
    cycle.add_argument("--json", action="store_true", help="print JSON")
    cycle.add_argument("--token-file", type=Path, help="bearer token for pushes to a served repository")
    _common(cycle)
    cycle.set_defaults(handler=cocreate_command)


def open_repository(args: argparse.Namespace, kb: Any = None) -> Any:
    """The repository ``--repo`` names (a folder: on ``kb``, default the ontologies of ``--ontologies``)."""
    from kcf.commands.serve import read_token
    from kcf.knowledge import Repository
    from kcf.knowledge.web import is_url

    token = read_token(args.token_file) if args.token_file else os.environ.get("KCF_TOKEN") or None
    if is_url(args.repo):
        return Repository.open(args.repo, token=token, kb=kb)
    return Repository.open(Path(args.repo), kb=kb if kb is not None else _load(args))


def _print(args: argparse.Namespace, data: Any, text: str) -> None:
    print(json.dumps(data, indent=2) if args.json else text)


def list_command(args: argparse.Namespace) -> ExitStatus:
    with open_repository(args) as repo:
        items = repo.list(agent=args.agent, task=args.task)
    lines = [
        f"{i.id[:12]}  {i.agent:<8} {i.task:<4} grid {i.grid_size}  seed {i.seed:<20} "
        f"{i.mean_steps_last_100:9.1f} steps" + (f", {len(i.derived_from)} sources" if i.derived_from else "")
        for i in items
    ]
    _print(args, [item.as_json() for item in items], "\n".join(lines) or "(no items)")
    return ExitStatus.OK


def show_command(args: argparse.Namespace) -> ExitStatus:
    with open_repository(args) as repo:
        item = repo.get(args.id)
    data = item.as_json()
    _print(args, data, "\n".join(f"{key}: {json.dumps(value)}" for key, value in data.items()))
    return ExitStatus.OK


def push_command(args: argparse.Namespace) -> ExitStatus:
    from kcf.knowledge.item import MAX_DESCRIPTION_BYTES

    description = _read_json(args.description, MAX_DESCRIPTION_BYTES)
    with open_repository(args) as repo:
        limit = getattr(getattr(repo, "blobs", None), "max_bytes", None)
        blob = _read_bytes(args.file, limit)
        item = repo.put(blob, description)
    _print(args, item.as_json(), f"pushed {item.id}")
    return ExitStatus.OK


def pull_command(args: argparse.Namespace) -> ExitStatus:
    from kcf.fileio import atomic_write

    with open_repository(args) as repo:
        data = repo.blob(args.id)
    try:
        atomic_write(args.out, lambda stream: stream.write(data), binary=True)
    except OSError as error:
        raise KnowledgeError(f"cannot write: {error.strerror or error}", file=str(args.out)) from None
    _print(args, {"id": args.id, "file": str(args.out), "byte_size": len(data)}, f"wrote {args.out}")
    return ExitStatus.OK


def query_command(args: argparse.Namespace) -> ExitStatus:
    text = args.text if args.text is not None else _read_bytes(args.file, 2**20).decode("utf-8", "replace")
    with open_repository(args) as repo:
        results = repo.query(text)
    if args.json or "boolean" in results:
        print(json.dumps(results, indent=2) if args.json else str(results["boolean"]).lower())
        return ExitStatus.OK
    names = results["head"]["vars"]
    print("\t".join(names))
    for row in results["results"]["bindings"]:
        print("\t".join(row.get(name, {}).get("value", "") for name in names))
    return ExitStatus.OK


def select_command(args: argparse.Namespace) -> ExitStatus:
    with open_repository(args) as repo:
        choices = repo.select(args.agent, args.task, args.grid_size)
    lines = [
        f"{n + 1}. {c.item.id[:12]} {c.item.agent} in {c.item.task}: {c.reason}"
        for n, c in enumerate(choices)
    ]
    _print(args, [choice.as_json() for choice in choices], "\n".join(lines) or "(nothing to reuse)")
    return ExitStatus.OK


def lineage_command(args: argparse.Namespace) -> ExitStatus:
    from kcf.knowledge.lineage import format_tree, to_dot, write_dot, write_png

    with open_repository(args) as repo:
        lineage = repo.lineage(args.id)
    if args.format == "png" and args.out is None:
        raise KnowledgeError("--format png needs --out FILE.png")
    if args.out is not None:
        from kcf.fileio import atomic_write_text

        if args.format == "png":
            write_png(lineage, args.out)
        elif args.format == "dot":
            write_dot(lineage, args.out)
        else:
            atomic_write_text(args.out, format_tree(lineage) + "\n")
        _print(args, {"id": args.id, "file": str(args.out), "format": args.format}, f"wrote {args.out}")
        return ExitStatus.OK
    _print(
        args, lineage.as_json(), to_dot(lineage).rstrip() if args.format == "dot" else format_tree(lineage)
    )
    return ExitStatus.OK


def verify_command(args: argparse.Namespace) -> ExitStatus:
    with open_repository(args) as repo:
        problems = repo.verify()
        count = len(repo.list())
    _print(
        args, {"items": count, "problems": problems}, "\n".join(problems) or f"{count} item(s): all verified"
    )
    return ExitStatus.VIOLATIONS if problems else ExitStatus.OK


def cocreate_command(args: argparse.Namespace) -> ExitStatus:
    """Run the cycle, write its table, its JSON and the lineage of the last robot's knowledge as a PNG."""
    from kcf.experiment.cocreate import cocreate, format_joined, game_rules
    from kcf.fileio import atomic_write_text
    from kcf.knowledge.lineage import write_png

    if not (args.episodes >= 1 and 2 <= args.grid_size <= 16):
        raise KnowledgeError("--episodes must be at least 1 and --grid-size between 2 and 16")
    kb = _load(args)
    with open_repository(args, kb) as repo:
        joined = cocreate(
            repo, kb, episodes=args.episodes, seed=args.seed, game=game_rules(args.preset, args.grid_size)
        )
        lineage = repo.lineage(joined[-1].pushed)
    window = min(50, args.episodes)
    text = f"# kcf cocreate\n\n{format_joined(joined, window)}\n\n![lineage](lineage.png)\n"
    try:
        atomic_write_text(args.out / "cocreate.md", text)
        atomic_write_text(
            args.out / "cocreate.json", json.dumps([step.as_json() for step in joined], indent=2)
        )
        write_png(lineage, args.out / "lineage.png")
    except OSError as error:
        raise KnowledgeError(f"cannot write: {error.strerror or error}", file=str(args.out)) from None
    _print(args, [step.as_json() for step in joined], f"{format_joined(joined, window)}\n\nwrote {args.out}")
    return ExitStatus.OK


def _read_bytes(path: Path, limit: int | None) -> bytes:
    try:
        with open(path, "rb") as stream:
            data = stream.read() if limit is None else stream.read(limit + 1)
    except OSError as error:
        raise KnowledgeError(f"cannot read: {error.strerror or error}", file=str(path)) from None
    if limit is not None and len(data) > limit:
        raise KnowledgeError(f"the file is over the limit of {limit} bytes", file=str(path))
    return data


def _read_json(path: Path, limit: int) -> Any:
    try:
        return json.loads(_read_bytes(path, limit))
    except (ValueError, RecursionError) as error:
        raise KnowledgeError(f"not JSON: {error}", file=str(path)) from None
