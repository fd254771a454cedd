"""Typed, strict configuration of the pursuit game and of the learners.

Every open rule of the paper is an option here, with a docstring under each field; named presets bundle
them (see README, "Where the paper is silent"). Nothing from YAML crosses this stage: loaders turn mappings
into these frozen pydantic models, and a misspelled key is an error naming the key path and the near match.

>>> GameConfig().adjacency
8
>>> GameConfig.preset("calibrated").prey_policy
'random'
>>> GameSection(preset="calibrated", step_cap=5000).rules.step_cap
5000
>>> validate_model(LearningConfig, {"tau": 1.5})
Traceback (most recent call last):
...
kcf.errors.ConfigError: tau: τ = 1.5 must lie in (0, 1)
"""

from __future__ import annotations

import difflib
import numbers
from collections.abc import Iterable
from collections.abc import Mapping as AnyMapping
from typing import Annotated, Any, Literal, TypeVar

from pydantic import (
    AfterValidator,
    BaseModel,
    Field,
    ValidationError,
    field_validator,
    model_serializer,
    model_validator,
)
from pydantic_core import PydanticCustomError

from kcf.config.presets import GAME_PRESETS as GAME_PRESETS  # re-exported: the names, as plain data
from kcf.config.presets import preset_rules
from kcf.config.schedule import SCHEDULES, TauSchedule
from kcf.config.strict import StrictModel as StrictModel  # re-exported: the base of every model
from kcf.errors import ConfigError
from kcf.vocabulary import SightMetric


def check_tau(tau: object, element: str) -> float:
    """τ of eq. 8 as a float: a real number strictly between 0 and 1 (the one place this rule is written).

    Raises:
        ConfigError: naming ``element``, for anything else (NaN, a string, 0, 1...).

    >>> check_tau(0.3, "tau")
    0.3
    >>> check_tau(1.0, "transfer.0.tau")
    Traceback (most recent call last):
    ...
    kcf.errors.ConfigError: transfer.0.tau: τ = 1.0 must lie in (0, 1)
    """
    if isinstance(tau, bool) or not isinstance(tau, numbers.Real) or not 0.0 < tau < 1.0:
        raise ConfigError(f"τ = {tau!r} must lie in (0, 1)", element=element)
    return float(tau)


def check_tau_sum(taus: Iterable[float], element: str, whose: str = "its") -> None:
    """Eq. 8 weighs a hunter's own value by 1 - Σ τ: the τ of one hunter's sources must sum to less than 1.

    Raises:
        ConfigError: naming ``element``; ``whose`` names the hunter in the message.

    >>> check_tau_sum([0.5, 0.5], "transfer.1", "target hunter 0's")
    Traceback (most recent call last):
    ...
    kcf.errors.ConfigError: transfer.1: the τ of target hunter 0's sources sum to 1; eq. 8 needs a sum below 1
    """
    total = sum(taus)
    if total >= 1.0:
        raise ConfigError(
            f"the τ of {whose} sources sum to {total:g}; eq. 8 needs a sum below 1",
            element=element,
            hint="give each source of this hunter a smaller `tau`, or drop a source",
        )


def _tau_field(value: float) -> float:
    try:
        return check_tau(value, "tau")
    except ConfigError as err:
        raise PydanticCustomError("tau", err.message) from None


Tau = Annotated[float, AfterValidator(_tau_field)]
"""A config field holding τ of eq. 8, checked by :func:`check_tau`."""


class Sight(StrictModel):
    """A sight range: a cell at distance <= ``radius`` in ``metric`` from the agent is seen."""

    metric: SightMetric = "chebyshev"
    """Shape of the range: chebyshev = square, manhattan = diamond, euclidean = disc."""
    radius: int = Field(1, ge=0)
    """Distance in cells; 0 sees nothing but its own cell."""


class GameConfig(StrictModel):
    """Rules of the pursuit game (Sec. IV-A, IV-C) that the paper leaves open."""

    grid_size: int = Field(7, ge=2, le=64)
    """N of the N x N grid (the paper: 7)."""
    adjacency: Literal[4, 8] = 8
    """Capture neighbourhood: 4 (von Neumann) or 8 (Moore). All hunters must be adjacent to the prey."""
    capture_check: Literal["end_of_round", "after_each_move"] = "end_of_round"
    """When capture is tested: once after the whole round (the paper: "at the end of turn"), or after every
    single agent's move."""
    prey_policy: Literal["flee", "random"] = "flee"
    """``flee``: random when it sees no hunter, moves away from a single seen hunter, uniform among the escape
    directions when it sees several (the paper's text). ``random``: uniform over its actions, always."""
    prey_flee_probability: float = Field(1.0, ge=0.0, le=1.0)
    """With ``flee``: when the prey sees a hunter it flees with this probability and moves at random
    otherwise (one extra random draw per such move when below 1)."""
    prey_flee_blocked: Literal["stay", "choose_free"] = "stay"
    """``stay``: the prey picks its escape move by distance alone, ignoring walls and agents; if that move is
    blocked it stays. ``choose_free``: it only considers moves that would succeed."""
    long_move: Literal["stop_before_obstacle", "all_or_nothing"] = "stop_before_obstacle"
    """A multi-cell straight move (hunter 3's 2-cell moves): ``stop_before_obstacle`` advances cell by cell
    and stops before the first occupied or off-grid cell; ``all_or_nothing`` fails whole (agent stays) if any
    cell on the way or the final cell is blocked. A jump (knight move) only checks its final cell."""
    sight_hunters: Sight | None = None
    """If set, replaces the sight range of every hunter type, whatever its name (one added to the ontology
    later too); the prey keeps the ontology's."""
    sight: dict[str, Sight] = Field(default_factory=dict)
    """Per agent type name, a sight range that replaces the one in the ontology (after ``sight_hunters``)."""
    sight_all: Sight | None = None
    """If set, replaces every agent type's sight range (after ``sight``)."""
    start_positions: dict[str, list[tuple[int, int]]] = Field(default_factory=dict)
    """Per task name, ``[(x, y), ...]``: hunters in order, then prey.
    Default: :func:`default_start_positions`."""
    step_cap: int = Field(100_000, ge=1, le=10**9)
    """An episode that reaches this many steps ends uncaptured; capped episodes are counted and reported.
    At most 10**9, so that the kernel's int64 step counters cannot overflow."""

    @staticmethod
    def preset(name: str | None, **overrides: Any) -> GameConfig:
        """The rules of a named preset (None: the defaults) with overrides; see :class:`GameSection`.

        Raises:
            ConfigError: an unknown preset name, or an override that is no rule or out of range.
        """
        return validate_model(GameSection, {**overrides, "preset": name}).rules


class GameSection(StrictModel):
    """The ``game`` key of an experiment: the rules of a named preset with the keys written beside it.

    Written flat, as ``{preset: NAME, <GameConfig key>: value, ...}``: the rules are the preset's
    (:func:`kcf.config.presets.preset_rules`; no preset: :class:`GameConfig`'s defaults) with the other keys
    on top. It is built from that form only, so the preset named and the rules always agree, and it dumps
    back to it: a dumped section loads as the same rules and preset.

    >>> section = GameSection(preset="calibrated", step_cap=5000)
    >>> section.preset, section.rules.adjacency, section.rules.step_cap
    ('calibrated', 4, 5000)
    >>> {key: section.model_dump()[key] for key in ("preset", "adjacency", "step_cap")}
    {'preset': 'calibrated', 'adjacency': 4, 'step_cap': 5000}
    >>> validate_model(GameSection, {"preset": "calibrated", "adjacenci": 8}, prefix="game")
    Traceback (most recent call last):
    ...
    kcf.errors.ConfigError: game.adjacenci: unknown key; did you mean 'adjacency'?
    """

    preset: str | None = None
    """The preset the rules start from (a name of :data:`kcf.config.presets.GAME_PRESETS`); None: none."""
    rules: GameConfig = Field(default_factory=GameConfig)
    """The resolved rules: what the simulator plays (and what keys stored knowledge)."""

    @model_validator(mode="before")
    @classmethod
    def _resolve(cls, data: Any) -> Any:
        """``{preset: NAME, key: value...}`` -> ``{preset, rules}``; errors keep their key path."""
        if data is None or isinstance(data, cls):
            return {} if data is None else data
        if not isinstance(data, AnyMapping):
            raise PydanticCustomError("kcf", f"expected a mapping, got {type(data).__name__}")
        keys = dict(data)
        name = keys.pop("preset", None)
        try:
            rules = validate_model(GameConfig, {**({} if name is None else preset_rules(name)), **keys})
        except ConfigError as err:
            # raised from a validator, a ValidationError is reported under this section's own key path
            loc = tuple(str(err.element).split("."))
            error = {"type": PydanticCustomError("kcf", err.message), "loc": loc, "input": data}
            raise ValidationError.from_exception_data(cls.__name__, [error]) from None
        return {"preset": name, "rules": rules}

    @model_serializer(mode="wrap")
    def _flat(self, handler: Any) -> dict[str, Any]:
        """Dumped in the written form: ``preset`` (when set) beside every rule."""
        data = handler(self)
        return {**({"preset": self.preset} if self.preset else {}), **data["rules"]}


class LearningConfig(StrictModel):
    """Q-learning (eq. 1-2), Boltzmann selection (eq. 3) and transfer (eq. 8); paper defaults (Sec. IV-D)."""

    alpha: float = Field(0.1, gt=0.0, le=1.0)
    """Learning rate α, 0 < α <= 1."""
    gamma: float = Field(0.99, gt=0.0, le=1.0)
    """Discount rate γ, 0 < γ <= 1."""
    reward: float = 1.0
    """Reward r given to every hunter on capture (0 otherwise)."""
    temperature: float = Field(0.01, gt=0.0)
    """Boltzmann temperature T."""
    q0: float = 0.0
    """Default (initial) Q-value."""
    tau: Tau | TauSchedule = 0.5
    """Weight τ of the transferred knowledge in eq. 8, 0 < τ < 1, or a schedule of it over the episodes
    (:mod:`kcf.config.schedule`: ``{schedule: linear, start: 0.9, end: 0.0, episodes: 2000}``)."""
    aggregation: Literal["mean", "max"] = "mean"
    """How several matched source actions / state slots are combined into one transferred value."""

    @field_validator("tau", mode="wrap")
    @classmethod
    def _check_tau(cls, value: Any, handler: Any) -> Any:
        """A number checked by :func:`check_tau`, or a schedule mapping (errors name the key inside it)."""
        if isinstance(value, AnyMapping):
            return _parse_schedule(value)
        return value if isinstance(value, TauSchedule) else _tau_field(value)


def _parse_schedule(value: Any) -> TauSchedule:
    """A τ schedule from its YAML mapping; a PydanticCustomError naming the key inside it otherwise (the
    near match of a misspelt one), so that the error reads ``learning.tau: episode: unknown key; ...``."""
    name = value.get("schedule")
    model = SCHEDULES.get(name) if isinstance(name, str) else None
    if model is None:
        raise PydanticCustomError(
            "kcf", f"schedule: expected one of {', '.join(SCHEDULES)}, got {name!r} (or give τ as a number)"
        )
    try:
        return validate_model(model, value)
    except ConfigError as err:
        raise PydanticCustomError("kcf", str(err).replace("{", "(").replace("}", ")")) from None


def check_names(game: GameConfig, agent_names: Iterable[str], task_names: Iterable[str]) -> None:
    """Refuse a ``sight`` key that is no agent type and a ``start_positions`` key that is no task.

    Such keys would otherwise be ignored silently (a misspelled ``hunter3`` keeps the ontology's sight).

    >>> check_names(GameConfig(sight={"huntr3": {"radius": 2}}), ["hunter1", "hunter3"], ["2v1"])
    Traceback (most recent call last):
    ...
    kcf.errors.ConfigError: game.sight.huntr3: unknown agent type; did you mean 'hunter3'?
    """
    for key, known, kind in (
        ("sight", sorted(agent_names), "agent type"),
        ("start_positions", sorted(task_names), "task"),
    ):
        for name in getattr(game, key):
            if name not in known:
                near = difflib.get_close_matches(name, known, n=1)
                hint = f"did you mean {near[0]!r}?" if near else f"known: {', '.join(known)}"
                raise ConfigError(f"unknown {kind}; {hint}", element=f"game.{key}.{name}")


def default_start_positions(task: str, n_hunters: int, n_prey: int, grid_size: int) -> list[tuple[int, int]]:
    """Initial positions (hunters in order, then prey) when the config gives none.

    Fig. 5(b): the 3-vs-1 task starts in the four corners (hunters in three, the prey in the fourth).
    Fig. 5(a) is not legible in the text; for 2-vs-1 the hunters start in the two bottom corners and the prey
    in the centre. Other layouts: hunters along the bottom row from both ends, prey from the centre outwards.

    >>> default_start_positions("2v1", 2, 1, 7)
    [(0, 0), (6, 0), (3, 3)]
    >>> default_start_positions("3v1", 3, 1, 7)
    [(0, 0), (6, 0), (0, 6), (6, 6)]
    """
    last = grid_size - 1
    corners = [(0, 0), (last, 0), (0, last), (last, last)]
    if n_hunters + n_prey == 4 and n_prey == 1:
        return corners
    if n_hunters == 2 and n_prey == 1:
        return [corners[0], corners[1], (last // 2, last // 2)]
    hunters = [((i // 2) if i % 2 == 0 else last - i // 2, 0) for i in range(n_hunters)]
    centre = last // 2
    prey = [(centre + (i + 1) // 2 * (1 if i % 2 else -1), centre) for i in range(n_prey)]
    return hunters + prey


Model = TypeVar("Model", bound=BaseModel)


def validate_model(model: type[Model], data: Any, *, file: str | None = None, prefix: str = "") -> Model:
    """Build ``model`` from plain data, turning the first validation error into a :class:`ConfigError`.

    The error names the key path (``game.adjacency``) and, for an unknown key, the closest known key.

    >>> validate_model(LearningConfig, {"alfa": 0.2}, file="x.yaml")
    Traceback (most recent call last):
    ...
    kcf.errors.ConfigError: x.yaml: alfa: unknown key; did you mean 'alpha'?
    """
    built, errors = model_errors(model, data, file=file, prefix=prefix)
    if errors:
        raise errors[0]
    assert built is not None
    return built


def model_errors(
    model: type[Model], data: Any, *, file: str | None = None, prefix: str = ""
) -> tuple[Model | None, list[ConfigError]]:
    """``model`` built from plain data, or None and every validation error (one per key path, unknown keys
    first: "tsk: did you mean task?" explains a "task: Field required" too), as :func:`validate_model` words
    them. ``kcf validate`` reports them all; ``kcf run`` stops at the first.

    >>> _, errors = model_errors(LearningConfig, {"alfa": 0.2, "gamma": 2})
    >>> [str(error) for error in errors]
    ["alfa: unknown key; did you mean 'alpha'?", 'gamma: Input should be less than or equal to 1']
    """
    if data is None:
        data = {}
    if not isinstance(data, AnyMapping):
        message = f"expected a mapping, got {type(data).__name__}"
        return None, [ConfigError(message, file=file, element=prefix or None)]
    try:
        return model.model_validate(dict(data)), []
    except ValidationError as err:
        found: dict[str, ConfigError] = {}
        meant: set[str] = set()  # keys a misspelt key stands for: their "Field required" says nothing more
        for entry in sorted(err.errors(), key=lambda e: e["type"] != "extra_forbidden"):
            loc = [str(p) for p in entry["loc"]]
            path = ".".join([p for p in [prefix, *loc] if p])
            if path in found or (entry["type"] == "missing" and path in meant):
                continue
            message = entry["msg"]
            if entry["type"] == "extra_forbidden":
                known = _known_keys(model, loc[:-1])
                near = difflib.get_close_matches(loc[-1], known, n=1)
                message = "unknown key" + (
                    f"; did you mean {near[0]!r}?" if near else f"; known: {', '.join(known)}"
                )
                meant.update(".".join([p for p in [prefix, *loc[:-1], name] if p]) for name in near)
            found[path] = ConfigError(message, file=file, element=path)
        return None, list(found.values())


def _known_keys(model: type[BaseModel], loc: list[str]) -> list[str]:
    """Field names of the (nested) model at ``loc``; falls back to the top model's fields."""
    current: Any = model
    for part in loc:
        field = getattr(current, "model_fields", {}).get(part)
        annotation = getattr(field, "annotation", None)
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            current = annotation
    return sorted(getattr(current, "model_fields", {}))
