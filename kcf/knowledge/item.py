"""A knowledge item as plain data: what a pusher says about a learned Q-table, and what the repository adds.

:class:`ItemDescription` is what ``put`` takes (from Python, or as JSON over the service): the agent type and
task by name, the learning run (seed, episodes, game rules, learning parameters, code and ontology
fingerprints), its measured evaluation and, for knowledge learned with transfer, the items it was derived from
with the mapping used. :func:`description_from_json` reads it from untrusted JSON, field by field.
:class:`Item` is a stored item: the description plus what the repository derived from the blob itself (its
SHA-256, which is the item's id, its size and the ordered action and state IRIs that fix the table layout).

>>> mapping_hash_of({"action_sources": [[0]]}) == mapping_hash_of({"action_sources": [[0]]})
True
>>> description_from_json({"agent": "hunter1"})  # doctest: +ELLIPSIS
Traceback (most recent call last):
    ...
kcf.errors.KnowledgeError: description: task: a required field is missing
"""

from __future__ import annotations

import hashlib
import json
import re
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from kcf.errors import KnowledgeError
from kcf.model import Mapping

HEX_64 = re.compile(r"[0-9a-f]{64}")
"""A SHA-256 in hex: the only form an item id or a mapping hash takes."""
MAX_DESCRIPTION_BYTES = 1 * 2**20
"""Largest description (JSON) accepted: game rules and learning parameters take a few kilobytes."""


class ItemNotFound(KnowledgeError):
    """The repository holds no item with this id (HTTP 404 over the service)."""


class UploadTooLarge(KnowledgeError):
    """A blob over the repository's upload limit (HTTP 413 over the service)."""


@dataclass(frozen=True)
class Derivation:
    """One source of a transferred item: the source item and the resolved mapping (a ``prov:Plan``).

    Attributes:
        item: the source item's id.
        mapping: :func:`mapping_hash` of the mapping's index tables.
        source_agent, target_agent, source_task, target_task: the mapping's ends, by name.
    """

    item: str
    mapping: str
    source_agent: str
    target_agent: str
    source_task: str
    target_task: str


@dataclass(frozen=True)
class ItemDescription:
    """What a pusher says about a learned Q-table.

    Attributes:
        agent: the agent type (``kcf:agentName``) whose table it is.
        task: the task (``kcf:taskName``) it was learned in.
        grid_size: the side of the grid (with the task, it fixes the number of states).
        seed: the learning run's seed.
        episodes: the episodes the run was given.
        game: the game rules, as JSON data.
        learning: the learning parameters (alpha, gamma, epsilon...), as JSON data.
        code_fingerprint: :func:`kcf.experiment.fingerprint.code_fingerprint` of the code that learned it.
        ontology_fingerprint: the fingerprint of the ontologies its spaces were read from.
        mean_steps_last_100: mean steps per episode over the last 100 episodes learned.
        episodes_learned: the episodes actually learned.
        derived_from: the sources of knowledge learned with transfer (empty: learned from scratch).
        label: a free-text label for people.
        run_key: the identity of the learning run (the runner's content key of everything it depends on),
            shared by the tables of every hunter the run learned.
        position: the hunter's position in the run's team.
    """

    agent: str
    task: str
    grid_size: int
    seed: int
    episodes: int
    game: dict[str, Any] = field(default_factory=dict)
    learning: dict[str, Any] = field(default_factory=dict)
    code_fingerprint: str = ""
    ontology_fingerprint: str = ""
    mean_steps_last_100: float = 0.0
    episodes_learned: int = 0
    derived_from: tuple[Derivation, ...] = ()
    label: str = ""
    run_key: str = ""
    position: int = 0

    def as_json(self) -> dict[str, Any]:
        """The description as JSON data (what :func:`description_from_json` reads)."""
        return asdict(self)


@dataclass(frozen=True)
class Item:
    """A stored item: its description and what the repository read from the blob.

    Attributes:
        id: the SHA-256 of the blob (hex).
        description: what the pusher said.
        byte_size: the blob's size.
        actions: the agent's action IRIs in column order.
        slots: the task's state slot IRIs in order.
    """

    id: str
    description: ItemDescription
    byte_size: int
    actions: tuple[str, ...]
    slots: tuple[str, ...]

    def as_json(self) -> dict[str, Any]:
        return {
            "id": self.id,
            **self.description.as_json(),
            "byte_size": self.byte_size,
            "actions": list(self.actions),
            "slots": list(self.slots),
        }


_FIELDS: dict[str, tuple[type | tuple[type, ...], bool]] = {
    "agent": (str, True),
    "task": (str, True),
    "grid_size": (int, True),
    "seed": (int, True),
    "episodes": (int, True),
    "game": (dict, False),
    "learning": (dict, False),
    "code_fingerprint": (str, False),
    "ontology_fingerprint": (str, False),
    "mean_steps_last_100": ((int, float), False),
    "episodes_learned": (int, False),
    "derived_from": (list, False),
    "label": (str, False),
    "run_key": (str, False),
    "position": (int, False),
}


def description_from_json(data: Any, *, where: str = "description") -> ItemDescription:
    """An :class:`ItemDescription` from untrusted JSON data, every field's type checked.

    Raises:
        KnowledgeError: not an object, an unknown or missing field, a value of the wrong type or out of range.
    """
    if not isinstance(data, dict):
        raise KnowledgeError("a description must be a JSON object", file=where)
    unknown = sorted(set(data) - set(_FIELDS))
    if unknown:
        raise KnowledgeError(f"unknown field(s) {', '.join(unknown)[:200]}", file=where, element=unknown[0])
    values: dict[str, Any] = {}
    for name, (kind, required) in _FIELDS.items():
        if name not in data:
            if required:
                raise KnowledgeError("a required field is missing", file=where, element=name)
            continue
        value = data[name]
        if isinstance(value, bool) or not isinstance(value, kind):
            raise KnowledgeError(
                f"expected {_kind_name(kind)}, got {type(value).__name__}", file=where, element=name
            )
        values[name] = value
    for name in ("grid_size", "seed", "episodes", "episodes_learned", "position"):
        if name in values and not 0 <= values[name] < 2**63:
            raise KnowledgeError("must be a non-negative 64-bit integer", file=where, element=name)
    if "mean_steps_last_100" in values:
        values["mean_steps_last_100"] = float(values["mean_steps_last_100"])
    values["derived_from"] = tuple(
        _derivation(entry, where, number) for number, entry in enumerate(values.get("derived_from", []))
    )
    return ItemDescription(**values)


def _kind_name(kind: type | tuple[type, ...]) -> str:
    kinds = kind if isinstance(kind, tuple) else (kind,)
    return " or ".join(
        {"str": "a string", "int": "an integer", "float": "a number", "dict": "an object", "list": "a list"}[
            k.__name__
        ]
        for k in kinds
    )


def _derivation(entry: Any, where: str, number: int) -> Derivation:
    element = f"derived_from[{number}]"
    names = [f.name for f in Derivation.__dataclass_fields__.values()]
    if not isinstance(entry, dict) or sorted(entry) != sorted(names):
        raise KnowledgeError(f"needs exactly the fields {', '.join(names)}", file=where, element=element)
    if not all(isinstance(entry[name], str) and 0 < len(entry[name]) <= 200 for name in names):
        raise KnowledgeError("every field is a non-empty string", file=where, element=element)
    for name in ("item", "mapping"):
        if not HEX_64.fullmatch(entry[name]):
            raise KnowledgeError(f"{name} must be a SHA-256 in hex", file=where, element=f"{element}.{name}")
    return Derivation(**entry)


def mapping_hash(mapping: Mapping) -> str:
    """The SHA-256 identifying a resolved mapping: its ends and four index tables (dtype, shape, bytes)."""
    return mapping_hash_of(
        {
            "ends": [mapping.source_agent, mapping.target_agent, mapping.source_task, mapping.target_task],
            "action_sources": mapping.action_sources,
            "action_weights": mapping.action_weights,
            "state_combos": mapping.state_combos,
            "state_weights": mapping.state_weights,
        }
    )


def mapping_hash_of(tables: dict[str, Any]) -> str:
    """SHA-256 over named tables: each name, then (arrays) dtype, shape and bytes, or (other) its JSON."""
    digest = hashlib.sha256()
    for name in sorted(tables):
        value = tables[name]
        digest.update(name.encode() + b"\0")
        if isinstance(value, np.ndarray):
            digest.update(f"{value.dtype.str}{value.shape}".encode() + np.ascontiguousarray(value).tobytes())
        else:
            digest.update(json.dumps(value, sort_keys=True).encode())
        digest.update(b"\0")
    return digest.hexdigest()


def check_id(item_id: str) -> str:
    if not isinstance(item_id, str) or not HEX_64.fullmatch(item_id):
        raise KnowledgeError(
            "an item id is a SHA-256 in hex (64 characters 0-9a-f)", element=str(item_id)[:80]
        )
    return item_id
