"""``kcf explain``: why one element of a resolved mapping maps where it does.

- ``kcf explain --source hunter1 --target hunter3 --action long_right``: the target action's classes (asserted
  and inferred, with the axioms placing it in each), every source action's classes and its most specific class
  in common with the target, the meeting class(es), and the target's more specific classes no source has.
- ``kcf explain --slot third_hunter --source-task 2v1 --target-task 3v1``: the same for a state slot.
- ``kcf explain --unsat [--ontologies DIR] [--max N]`` (or ``--inconsistent``): up to N justifications
  (default 5) of each unsatisfiable class (of the inconsistency) HermiT finds
  (:mod:`kcf.validate.justifications`); exit status 1 if there is such a problem.

``--format text`` (default), ``markdown`` (for an issue) or ``json``. Names are taken as ``kcf resolve`` takes
them; an action or slot may be given without its owner's prefix (``long_right`` for ``hunter3_long_right``).
The logic is :mod:`kcf.semantic.explain`; this module parses and prints.
"""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING

from kcf.commands.oitm import _common, _load
from kcf.errors import ExitStatus, MappingError

if TYPE_CHECKING:
    from kcf.semantic.explain import ClassReason, ElementReasons, Explanation
    from kcf.validate.justifications import Problem

FORMATS = ("text", "markdown", "json")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``explain`` to the ``kcf`` command."""
    parser = subparsers.add_parser(
        "explain", help="show why a mapping is what it is: classes, axioms, meeting"
    )
    _common(parser)
    element = parser.add_mutually_exclusive_group(required=True)
    element.add_argument(
        "--action", metavar="NAME", help="an action of --target (long_right or hunter3_long_right)"
    )
    element.add_argument("--slot", metavar="NAME", help="a state slot of --target-task (third_hunter)")
    element.add_argument(
        "--unsat",
        action="store_true",
        help="every justification of each unsatisfiable class (HermiT, whatever --reasoner)",
    )
    element.add_argument(
        "--inconsistent", action="store_true", help="every justification of an inconsistency"
    )
    parser.add_argument(
        "--max", type=int, default=5, metavar="N", help="justifications per problem, at most (default 5)"
    )
    parser.add_argument("--source", help="source agent type (with --action)")
    parser.add_argument("--target", help="target agent type (with --action)")
    parser.add_argument("--source-task", default="2v1", help="task of the source slots (default 2v1)")
    parser.add_argument(
        "--target-task", default=None, help="task of the target slot (default: the source task)"
    )
    parser.add_argument("--format", choices=FORMATS, default="text", help="output format (default text)")
    parser.set_defaults(handler=explain_command)


def explain_command(args: argparse.Namespace) -> ExitStatus:
    """Print the explanation of one action (``--action``) or state slot (``--slot``)."""
    from kcf.semantic.explain import explain_action, explain_slot

    if args.unsat or args.inconsistent:
        return justifications_command(args)
    if args.action is not None and (args.source is None or args.target is None):
        raise MappingError("--action needs --source and --target (the agent types)")
    kb = _load(args)
    if args.action is not None:
        why = explain_action(kb, args.source, args.target, args.action)
    else:
        target_task = args.source_task if args.target_task is None else args.target_task
        why = explain_slot(kb, args.source_task, target_task, args.slot)
    if args.format == "json":
        print(json.dumps(why.as_dict(), indent=2, ensure_ascii=False))
    else:
        print("\n".join(markdown_lines(why) if args.format == "markdown" else text_lines(why)))
    return ExitStatus.OK


def _owner(why: Explanation) -> str:
    """``hunter3 action``, ``3v1 slot``."""
    return f"{why.target} {why.kind}"


def _met(why: Explanation) -> str:
    """The one-line answer: the sources and where they met."""
    head = f"{why.target_element.name} ({_owner(why)}) <-"
    if not why.sources:
        return f"{head} nothing: it shares no class below the top with {why.source}"
    if why.target_element.name in why.meet_classes:
        return (
            f"{head} itself: the same {why.kind} on both sides meets "
            f"itself, one level below its most specific class (level {why.level})"
        )
    return (
        f"{head} {why.source}: {', '.join(why.sources)}, met at "
        f"{', '.join(why.meet_classes)} (level {why.level})"
    )


def _reason(reason: ClassReason) -> str:
    """A class and why the element has it, on one line."""
    how = "asserted" if reason.asserted else "inferred: " + "; ".join(reason.chain)
    return f"{reason.name} (level {reason.level}, {how})"


def _meeting_chains(element: ElementReasons, meet_classes: tuple[str, ...]) -> list[str]:
    """The chain from an element up to each meeting class it has."""
    chains = {reason.name: reason for reason in element.classes}
    return [f"{name}: " + "; ".join(chains[name].chain) for name in meet_classes if name in chains]


def _target_chains(why: Explanation) -> list[str]:
    """The chain from the target element up to each meeting class."""
    return _meeting_chains(why.target_element, why.meet_classes)


def _why_not_lower(why: Explanation) -> list[str]:
    """Why no more specific class is shared."""
    if why.target_element.name in why.meet_classes:
        return [f"the {why.kind} itself is the most specific meeting point (self-transfer)"]
    if why.unshared:
        return [
            f"{reason.name} (level {reason.level}): no {why.kind} of {why.source} is a {reason.name}"
            for reason in why.unshared
        ]
    most = why.target_element.classes[0].name if why.target_element.classes else "(none)"
    return [
        f"{most} is the most specific class of {why.target_element.name}: there is nothing below it to share"
    ]


def text_lines(why: Explanation) -> list[str]:
    """The explanation as plain text."""
    lines = [_met(why), "", f"classes of {why.target_element.name} (most specific first):"]
    lines += [f"  {_reason(reason)}" for reason in why.target_element.classes]
    lines += ["", f"candidate {why.kind}s of {why.source}:"]
    for candidate in why.candidates:
        mark = "chosen" if candidate.chosen else "not chosen"
        common = ", ".join(candidate.best_common) or "nothing below the top"
        level = "" if candidate.level is None else f" (level {candidate.level})"
        lines.append(f"  {candidate.element.name} [{mark}]: most specific common class {common}{level}")
        if candidate.chosen:
            lines += [
                f"    chain to {chain}" for chain in _meeting_chains(candidate.element, candidate.best_common)
            ]
    lines += [f"chain of {why.target_element.name} to {chain}" for chain in _target_chains(why)]
    lines += ["", "why no more specific class is shared:"]
    lines += [f"  {line}" for line in _why_not_lower(why)]
    return lines


def markdown_lines(why: Explanation) -> list[str]:
    """The explanation as Markdown (for an issue or a pull request)."""
    lines = [
        f"### `kcf explain`: {why.target_element.name}",
        "",
        f"**{_met(why)}**",
        "",
        f"#### Classes of `{why.target_element.name}`",
        "",
        "| class | level | why |",
        "|---|---|---|",
    ]
    for reason in why.target_element.classes:
        how = "asserted" if reason.asserted else "<br>".join(reason.chain)
        lines.append(f"| `{reason.name}` | {reason.level} | {how} |")
    lines += [
        "",
        f"#### Candidate {why.kind}s of `{why.source}`",
        "",
        "| source | chosen | most specific common class | level |",
        "|---|---|---|---|",
    ]
    for candidate in why.candidates:
        common = ", ".join(f"`{name}`" for name in candidate.best_common) or "nothing below the top"
        level = "" if candidate.level is None else str(candidate.level)
        lines.append(
            f"| `{candidate.element.name}` | {'yes' if candidate.chosen else 'no'} | {common} | {level} |"
        )
    chains = [
        f"- `{candidate.element.name}` up to {chain}"
        for candidate in why.candidates
        if candidate.chosen
        for chain in _meeting_chains(candidate.element, candidate.best_common)
    ]
    chains += [f"- `{why.target_element.name}` (target) up to {chain}" for chain in _target_chains(why)]
    if chains:
        lines += ["", "#### Chains from the sources to the meeting class", "", *chains]
    lines += [
        "",
        "#### Why no more specific class is shared",
        "",
        *(f"- {line}" for line in _why_not_lower(why)),
    ]
    return lines


def justifications_command(args: argparse.Namespace) -> ExitStatus:
    """Print up to ``--max`` justifications of each unsatisfiable class (``--unsat``) or of the
    inconsistency (``--inconsistent``); exit status 1 when there is such a problem."""
    from dataclasses import asdict

    from kcf.paths import ONTOLOGY_DIR
    from kcf.validate.justifications import find_justifications

    kind = "unsatisfiable" if args.unsat else "inconsistent"
    directory = args.ontologies if args.ontologies is not None else ONTOLOGY_DIR
    problems = [problem for problem in find_justifications(directory, args.max) if problem.kind == kind]
    if args.format == "json":
        print(json.dumps([asdict(problem) for problem in problems], indent=2, ensure_ascii=False))
    elif not problems:
        print(f"no {'unsatisfiable class' if args.unsat else 'inconsistency'} in {directory} (HermiT)")
    else:
        markdown = args.format == "markdown"
        print("\n\n".join("\n".join(problem_lines(problem, args.max, markdown)) for problem in problems))
    return ExitStatus.VIOLATIONS if problems else ExitStatus.OK


def problem_lines(problem: Problem, maximum: int, markdown: bool = False) -> list[str]:
    """One problem and its justifications, as plain text (``--format text``) or as Markdown (``markdown``,
    for an issue: a heading, a numbered list, the axioms as code)."""
    if problem.element:
        title = f"Class {f'`{problem.element}`' if markdown else problem.element} is unsatisfiable"
    else:
        title = "The ontologies are inconsistent"
    count = f"{len(problem.justifications)} justification(s), at most {maximum} asked for:"
    lines = [f"### {title}", "", count] if markdown else [title, count]
    for number, why in enumerate(problem.justifications, 1):
        if markdown:
            lines += ["", f"{number}. justification {number}:", *(f"   - `{axiom}`" for axiom in why)]
        else:
            lines += ["", f"justification {number}:", *(f"  {axiom}" for axiom in why)]
    if not problem.justifications:
        lines += ["", "(the time budget ran out before the first justification was found)"]
    return lines
