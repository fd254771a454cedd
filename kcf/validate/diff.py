"""``kcf diff``: what an ontology edit changes, for a pull request.

Two things, between an old and a new ontology folder (or the ``ontologies/`` of two git revisions,
:func:`git_folders`):

- the semantic difference of the ontologies as written: classes and individuals added or removed, and every
  statement added or removed (blank nodes matched by structure, a symmetric axiom in either orientation the
  same, as :func:`kcf.validate.protege.differences` compares), each term shown by its label;
- the difference of every resolved mapping: χ_A for every pair of agent types, χ_S for every pair of tasks,
  each target element whose sources or meeting classes changed ("hunter3_long_right: was {hunter1_right} at
  MoveRight, now {hunter1_front, hunter1_right} at Move"), and every pair that appeared or disappeared.

:func:`diff_folders` returns an :class:`OntologyDiff`; :mod:`kcf.validate.diff_format` renders it as text,
Markdown (a pull-request comment) or JSON. ``OntologyDiff.mappings_changed`` decides the exit status.
"""

from __future__ import annotations

import subprocess
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from rdflib import BNode, Graph, Literal, URIRef
from rdflib.namespace import OWL, RDF, RDFS

from kcf.errors import KcfError
from kcf.model import Match

if TYPE_CHECKING:
    from kcf.semantic.oitm import KnowledgeBase


@dataclass(frozen=True)
class StatementChange:
    """A statement added (``+``) or removed (``-``), each term shown by its label."""

    sign: str
    subject: str
    predicate: str
    value: str


@dataclass(frozen=True)
class MappingChange:
    """One changed row of a mapping table, or a pair of agent types or tasks that appeared or disappeared.

    Attributes:
        mapping: ``chi_A`` (actions, between agent types) or ``chi_S`` (state slots, between tasks).
        source: the source agent type or task.
        target: the target agent type or task.
        element: the target element whose row changed ("" for a whole pair).
        before: the old row ("{hunter1_right} at MoveRight"), None when it did not exist.
        after: the new row, None when it no longer exists.
    """

    mapping: str
    source: str
    target: str
    element: str
    before: str | None
    after: str | None


@dataclass(frozen=True)
class OntologyDiff:
    """What changed between two ontology folders.

    Attributes:
        old: the old folder (or ``REV:path``).
        new: the new folder (or ``REV:path``).
        classes_added: labels of the classes only in ``new``.
        classes_removed: labels of the classes only in ``old``.
        individuals_added: labels of the named individuals only in ``new``.
        individuals_removed: labels of the named individuals only in ``old``.
        statements: every statement added or removed.
        mappings: every changed mapping row.
    """

    old: str
    new: str
    classes_added: tuple[str, ...]
    classes_removed: tuple[str, ...]
    individuals_added: tuple[str, ...]
    individuals_removed: tuple[str, ...]
    statements: tuple[StatementChange, ...]
    mappings: tuple[MappingChange, ...]

    @property
    def mappings_changed(self) -> bool:
        """Whether any resolved mapping changed (``kcf diff`` exits 1 then)."""
        return bool(self.mappings)


def diff_folders(
    old: Path,
    new: Path,
    *,
    reasoner: str = "owlrl",
    cache_dir: Path | None = None,
    names: tuple[str, str] | None = None,
    on_load: Callable[[KnowledgeBase, str], None] | None = None,
) -> OntologyDiff:
    """Compare the ontologies of ``old`` and ``new`` and every mapping they resolve.

    Args:
        old: the old ontology folder.
        new: the new ontology folder.
        reasoner: the reasoner both are closed under before the mappings are resolved.
        cache_dir: the knowledge-base cache (:mod:`kcf.semantic.cache`), or None.
        names: how to call the two sides in the output (default: the folders).
        on_load: called with each knowledge base and its side's name as it is loaded (the CLI prints the
            loader's notes).

    Raises:
        OntologyError: either folder does not load (naming the file and element).
    """
    from kcf.semantic.oitm import load_knowledge_base

    before = load_knowledge_base(old, reasoner, cache_dir=cache_dir)  # type: ignore[arg-type]
    after = load_knowledge_base(new, reasoner, cache_dir=cache_dir)  # type: ignore[arg-type]
    old_name, new_name = names or (str(old), str(new))
    for kb, name in ((before, old_name), (after, new_name)):
        if on_load is not None:
            on_load(kb, name)
        kb.resolve_all()  # every pair by the unbound queries: seconds, not a second per pair
    old_graph, new_graph = before.ontologies.merged, after.ontologies.merged
    labels = Labels(new_graph, old_graph)
    return OntologyDiff(
        old=old_name,
        new=new_name,
        classes_added=labels.names(_named(new_graph, OWL.Class) - _named(old_graph, OWL.Class)),
        classes_removed=labels.names(_named(old_graph, OWL.Class) - _named(new_graph, OWL.Class)),
        individuals_added=labels.names(
            _named(new_graph, OWL.NamedIndividual) - _named(old_graph, OWL.NamedIndividual)
        ),
        individuals_removed=labels.names(
            _named(old_graph, OWL.NamedIndividual) - _named(new_graph, OWL.NamedIndividual)
        ),
        statements=statement_changes(old_graph, new_graph, labels),
        mappings=tuple(mapping_changes(before, after)),
    )


class Labels:
    """Shows RDF terms by their ``rdfs:label`` (English first), else as a CURIE of the shared prefixes."""

    def __init__(self, *graphs: Graph) -> None:
        from kcf.semantic.sparql import prefix_map

        self.prefixes = prefix_map()
        self.labels: dict[URIRef, str] = {}
        for graph in reversed(graphs):  # the first graph's label wins
            for subject, label in graph.subject_objects(RDFS.label):
                if isinstance(subject, URIRef) and isinstance(label, Literal):
                    if label.language in (None, "en") or subject not in self.labels:
                        self.labels[subject] = str(label)

    def curie(self, iri: URIRef) -> str:
        for prefix, namespace in self.prefixes.items():
            if str(iri).startswith(namespace):
                return f"{prefix}:{str(iri)[len(namespace) :]}"
        return f"<{iri}>"

    def show(self, term: object) -> str:
        """A term for the report: an IRI's label (or CURIE), ``[]`` for a blank node, a literal's n3 form."""
        if isinstance(term, URIRef):
            return self.labels.get(term) or self.curie(term)
        if isinstance(term, BNode):
            return "[]"
        if isinstance(term, Literal):
            return term.n3(namespace_manager=None) if term.language else str(term)
        return str(term)

    def names(self, iris: set[URIRef]) -> tuple[str, ...]:
        return tuple(sorted(f"{self.show(iri)} ({self.curie(iri)})" for iri in iris))


def _named(graph: Graph, kind: URIRef) -> set[URIRef]:
    return {node for node in graph.subjects(RDF.type, kind) if isinstance(node, URIRef)}


def statement_changes(old: Graph, new: Graph, labels: Labels) -> tuple[StatementChange, ...]:
    """Every statement only in ``old`` (``-``) or only in ``new`` (``+``), by label, sorted."""
    from kcf.validate.protege import differences

    removed, added = differences(old, new)
    changes = [
        StatementChange(sign, labels.show(subject), labels.show(predicate), labels.show(value))
        for sign, triples in (("-", removed), ("+", added))
        for subject, predicate, value in triples
    ]
    return tuple(sorted(changes, key=lambda change: (change.subject, change.sign, change.predicate)))


def describe(match: Match) -> str:
    """A mapping row: ``{source, ...} at MeetClass`` (``nothing`` when no source element meets it)."""
    if not match.sources:
        return "nothing"
    return f"{{{', '.join(match.sources)}}} at {', '.join(match.meet_classes)}"


def _rows(matches: tuple[Match, ...]) -> dict[str, str]:
    return {match.target: describe(match) for match in matches}


Tables = dict[tuple[str, str], dict[str, str]]
"""Mapping tables: (source, target) -> target element -> its row in words."""


def _pair_changes(mapping: str, old_rows: Tables, new_rows: Tables) -> list[MappingChange]:
    """The changed rows between two sets of mapping tables, keyed by (source, target)."""
    changes: list[MappingChange] = []
    for source, target in sorted(old_rows.keys() | new_rows.keys()):
        before, after = old_rows.get((source, target)), new_rows.get((source, target))
        if before is None or after is None:
            changes.append(
                MappingChange(mapping, source, target, "", None if before is None else "the whole table",
                              None if after is None else "the whole table")
            )
            continue
        for element in sorted(before.keys() | after.keys()):
            if before.get(element) != after.get(element):
                changes.append(
                    MappingChange(mapping, source, target, element, before.get(element), after.get(element))
                )
    return changes


def mapping_changes(old: KnowledgeBase, new: KnowledgeBase) -> list[MappingChange]:
    """The χ_A rows that differ, for every pair of agent types of either side, then the χ_S rows, for every
    pair of tasks (:func:`kcf.semantic.tables.mapping_tables`)."""
    from kcf.semantic.tables import mapping_tables

    before, after = mapping_tables(old), mapping_tables(new)
    changes: list[MappingChange] = []
    for mapping in ("chi_A", "chi_S"):
        old_rows = {pair: _rows(matches) for pair, matches in before[mapping].items()}
        new_rows = {pair: _rows(matches) for pair, matches in after[mapping].items()}
        changes += _pair_changes(mapping, old_rows, new_rows)
    return changes


def git_folders(revisions: str, path: Path, into: Path, repository: Path | None = None) -> tuple[Path, Path]:
    """The ontology folder ``path`` at two git revisions, ``REV1..REV2``, written under ``into``.

    ``REV1..`` (or ``REV1`` alone) compares with the working tree. Only the files git holds at each
    revision are written (regular files: symbolic links are skipped), each checked to stay inside ``into``.

    Raises:
        KcfError: git is missing, the folder is in no repository, a revision is unknown, or the folder does
            not exist at a revision.
    """
    first, _, second = revisions.partition("..")
    if not first:
        raise KcfError(f"--git wants REV1..REV2 (or REV1.. for the working tree), got {revisions!r}")
    folders = []
    for label, revision in (("old", first), ("new", second)):
        folders.append(git_folder(revision, path, into / label, repository) if revision else None)
    if folders[1] is None:
        top = Path(_git(["rev-parse", "--show-toplevel"], repository or Path.cwd()).strip())
        folders[1] = top / (path.resolve().relative_to(top) if path.is_absolute() else path)
    return folders[0], folders[1]


def git_folder(revision: str, path: Path, target: Path, repository: Path | None = None) -> Path:
    """The ontology folder ``path`` (relative to the repository of ``repository`` or the working directory)
    as git holds it at ``revision``, written into ``target`` (created); returns ``target``.

    Raises:
        KcfError: as :func:`git_folders`.
    """
    top = Path(_git(["rev-parse", "--show-toplevel"], repository or Path.cwd()).strip())
    relative = path.resolve().relative_to(top) if path.is_absolute() else path
    target.mkdir(parents=True, exist_ok=True)
    _checkout_folder(top, revision, relative, target)
    return target


def _checkout_folder(repository: Path, revision: str, folder: Path, target: Path) -> None:
    """Write the regular files under ``folder`` at ``revision`` into ``target``."""
    if revision.startswith("-"):  # git would read it as an option
        raise KcfError(f"not a git revision: {revision!r}", file=str(repository))
    listing = _git(["ls-tree", "-r", "-z", "--full-tree", revision, "--", folder.as_posix()], repository)
    entries = [entry for entry in listing.split("\0") if entry]
    if not entries:
        raise KcfError(f"{folder.as_posix()} holds no file at revision {revision}", file=str(repository))
    root = target.resolve()
    for entry in entries:
        meta, _, name = entry.partition("\t")
        mode, kind, blob = meta.split()
        if kind != "blob" or mode == "120000":
            continue
        destination = (target / Path(name).relative_to(folder)).resolve()
        if root not in destination.parents:
            raise KcfError(f"a file of revision {revision} leaves its folder: {name!r}", file=str(repository))
        destination.parent.mkdir(parents=True, exist_ok=True)
        data = subprocess.run(
            ["git", "cat-file", "blob", blob], cwd=repository, capture_output=True, check=True
        ).stdout
        destination.write_bytes(data)


def _git(arguments: list[str], directory: Path) -> str:
    """The output of ``git ARGUMENTS`` in ``directory``; a KcfError with git's message when it fails."""
    try:
        done = subprocess.run(["git", *arguments], cwd=directory, capture_output=True, text=True, timeout=60)
    except FileNotFoundError as error:
        raise KcfError("git not found: kcf diff --git runs git") from error
    except subprocess.TimeoutExpired as error:
        raise KcfError(f"git {arguments[0]} did not answer in 60 s") from error
    if done.returncode != 0:
        message = (done.stderr.strip().splitlines() or ["failed"])[-1]
        raise KcfError(f"git {arguments[0]}: {message}", file=str(directory))
    return done.stdout


def temporary_folder() -> tempfile.TemporaryDirectory[str]:
    """Where :func:`git_folders` writes the two revisions (removed when the command ends)."""
    return tempfile.TemporaryDirectory(prefix="kcf-diff-")
