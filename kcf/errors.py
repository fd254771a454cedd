"""The project's own error types and exit statuses.

Library code raises a :class:`KcfError` subclass that names the file, the line or the element concerned;
the CLI prints it in one or two lines and exits with :class:`ExitStatus`.

>>> err = OntologyError("action has no class", file="ontologies/actions.ttl", element="hunter9_jump")
>>> str(err)
'ontologies/actions.ttl: hunter9_jump: action has no class'
"""

from __future__ import annotations

from enum import IntEnum


class ExitStatus(IntEnum):
    """Every exit status of the ``kcf`` command (as pySHACL and httpie do); no command exits with another."""

    OK = 0
    VIOLATIONS = 1  # validation found problems at or above --fail-on; a round trip changed something
    ERROR = 2  # usage error, unreadable or invalid input
    INTERRUPTED = 130  # Ctrl-C or SIGTERM (128 + SIGINT, as shells report it); what was done is kept


class KcfError(Exception):
    """Base of every error kcf raises on bad input.

    Args:
        message: what is wrong, in one sentence.
        file: the file concerned, if any.
        line: the 1-based line in ``file``, if known.
        element: the element (IRI, key path, agent name...) concerned, if any.
        hint: an optional second line telling the user what to do.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        line: int | None = None,
        element: str | None = None,
        hint: str | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line
        self.element = element
        self.hint = hint

    def __str__(self) -> str:
        where = ""
        if self.file:
            where = self.file + (f":{self.line}" if self.line else "") + ": "
        elem = f"{self.element}: " if self.element else ""
        return f"{where}{elem}{self.message}"


class ConfigError(KcfError):
    """An experiment or game configuration is invalid (unknown key, wrong type, bad value)."""


class OntologyError(KcfError):
    """An ontology file cannot be read, does not resolve its imports, or lacks what kcf needs."""


class QueryError(KcfError):
    """A SPARQL query file cannot be parsed or run."""


class MappingError(KcfError):
    """An inter-task mapping cannot be resolved (unknown agent or task, no common class...)."""


class UnknownNameError(MappingError):
    """An agent type or task name is not in the ontology; ``known`` lists the names that are."""

    def __init__(self, kind: str, name: str, known: list[str], **kwargs: object) -> None:
        super().__init__(
            f"unknown {kind} {name!r}; known: {', '.join(sorted(known)) or '(none)'}",
            element=name,
            **kwargs,  # type: ignore[arg-type]
        )
        self.kind = kind
        self.name = name
        self.known = sorted(known)


class KnowledgeError(KcfError):
    """A stored Q-table (knowledge) is missing, corrupt or does not fit the agent's spaces."""
