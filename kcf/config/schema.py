"""The experiment file (``experiments/*.yaml``): a strict, typed schema and its loader.

An experiment names a source task (inline or a reference to another YAML file), a target task with its
hunters, the transfer directions, and the learning/game/metric options. Loading checks the structure only:
unknown keys (with the near match), wrong types, out-of-range values, directions pointing outside the hunter
lists. Names are checked against the knowledge base later, by :func:`kcf.experiment.plan.build_plan`, which
reports through :meth:`ExperimentFile.error` with the same file/key path/line precision.

Every error is a :class:`~kcf.errors.ConfigError` naming the file, the key path and, when it can be found in
the YAML node tree, the line. Counts that size an allocation are bounded here (:data:`MAX_EPISODES`,
:data:`MAX_SEEDS`), before anything is planned; whether a run fits in memory is checked when it starts
(:mod:`kcf.experiment.budget`), before its run directory is created.

>>> text = "name: demo\\nsource: {task: 2v1, hunters: [hunter1, hunter2]}\\n" \\
...        "target: {task: 2v1, hunters: [hunter1, hunter2]}\\nepisodes: 200\\nseeds: 2\\n" \\
...        "transfer: [{target: 0, source: 0}]\\ngame: {preset: calibrated, step_cap: 5000}\\n"
>>> loaded = parse_experiment(text, file="demo.yaml")
>>> loaded.config.game.preset, loaded.config.game.rules.step_cap, loaded.config.seed_values
('calibrated', 5000, (0, 1))
>>> parse_experiment(text.replace("episodes", "episode"), file="demo.yaml")
Traceback (most recent call last):
...
kcf.errors.ConfigError: demo.yaml:4: episode: unknown key; did you mean 'episodes'?
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, StrictInt, field_validator
from pydantic_core import PydanticCustomError

from kcf.config.checks import check_experiment
from kcf.config.rules import GameSection, LearningConfig, StrictModel, Tau, validate_model
from kcf.config.yamlfile import Origin, YamlLocator, parse_yaml, read_yaml, shown, with_line
from kcf.errors import ConfigError
from kcf.vocabulary import DEFAULT_REASONER, PaperRow, Reasoner

RUN_NAME = re.compile(r"[A-Za-z0-9_.-]+")
"""The characters of an experiment name (it names a folder; :meth:`ExperimentConfig._check_name`)."""
MAX_EPISODES = 10**9
"""Most episodes of a run (source or target). Each episode is one int64 of the curve (8 GB at the bound), and
with ``step_cap`` at most 10**9 the kernel's int64 step counters cannot overflow."""
MAX_SEEDS = 10_000
"""Most seeds of an experiment (the paper: 20); each seed is three learning runs and two curves."""


def _whole(value: Any) -> bool:
    """True for a YAML integer (``true`` / ``false`` are booleans, not counts or positions)."""
    return isinstance(value, int) and not isinstance(value, bool)


def _positions(value: Any, *, what: str, example: str) -> Any:
    """Check an ``int | list[int]`` value of whole numbers >= 0 with a message a user can act on."""
    items = value if isinstance(value, list) else [value]
    if not isinstance(value, list | int) or isinstance(value, bool) or not items:
        raise PydanticCustomError("kcf", f"expected {example}, got {shown(value)}")
    for number, item in enumerate(items):
        if not _whole(item) or item < 0:
            where = f" (item {number})" if isinstance(value, list) else ""
            raise PydanticCustomError("kcf", f"{what} must be a whole number >= 0, got {shown(item)}{where}")
    return value


class TeamConfig(StrictModel):
    """A task and the agents that play it."""

    task: str
    """Task name in the state ontology (``kcf:taskName``), e.g. ``2v1``."""
    hunters: list[str] = Field(min_length=1)
    """Hunter agent type names (``kcf:agentName``) in play order; the same type may appear twice."""
    prey: str = "prey"
    """The prey's agent type name."""


class SourceConfig(TeamConfig):
    """The source task whose learned Q-tables are transferred. Unset options inherit the experiment's.

    Or, with ``select: repository``, no task at all: each target hunter reuses the knowledge that the
    knowledge repository selects for its type in the target task (``kcf run --repo``, or ``repo``).
    """

    task: str = ""
    hunters: list[str] = Field(default_factory=list)
    select: Literal["repository"] | None = None
    """``repository``: choose the source knowledge from the repository (Repository.select) at run time."""
    repo: str | None = None
    """With ``select``: the repository (a folder relative to this file, or a ``kcf serve`` URL); ``kcf run
    --repo`` takes precedence."""
    name: str | None = None
    """A label for the source (e.g. ``source_2v1``); defaults to the file name or ``source``."""
    episodes: StrictInt | None = Field(None, ge=1, le=MAX_EPISODES)
    """Episodes learned in the source task (default: the experiment's ``episodes``)."""
    learning: LearningConfig | None = None
    """Learning parameters of the source task (default: the experiment's ``learning``)."""
    game: GameSection | None = None
    """Game rules of the source task, written like the experiment's ``game`` (default: the experiment's)."""


class Direction(StrictModel):
    """A transfer direction: target hunter ``target`` reuses the knowledge of source hunter(s) ``source``."""

    target: StrictInt = Field(ge=0)
    """Position of the target hunter in ``target.hunters`` (0-based)."""
    source: int | list[int] | None = None
    """Position(s) of the source hunter(s) in ``source.hunters`` (several: each is a transfer source);
    required with a source task, not given with ``source: {select: repository}``."""
    tau: Tau | None = None
    """Weight of this source's knowledge (default: ``learning.tau``)."""

    @field_validator("source", mode="before")
    @classmethod
    def _check_source(cls, value: Any) -> Any:
        if value is None:  # no source position: a source selected from the repository
            return None
        example = "a position in source.hunters (0, 1, ...) or a list of positions"
        return _positions(value, what="a source position", example=example)

    @property
    def sources(self) -> tuple[int, ...]:
        if self.source is None:
            return ()
        return (self.source,) if isinstance(self.source, int) else tuple(self.source)


class MetricsConfig(StrictModel):
    """Options of the metrics beyond the window (see :mod:`kcf.results.metrics`)."""

    confidence: float = Field(0.95, gt=0.0, lt=1.0)
    """Level of the two-sided confidence intervals over seeds."""
    threshold_steps: float | None = Field(None, gt=0.0)
    """Time to threshold: the steps-per-episode level to reach. Default: ``threshold_factor`` times the
    without-transfer arm's asymptotic level."""
    threshold_factor: float = Field(1.5, gt=0.0)
    """Used when ``threshold_steps`` is not set."""


class ExperimentConfig(StrictModel):
    """One transfer experiment (a condition of Table I), as resolved from its YAML file."""

    name: str
    """Condition name; names the run directory ``runs/<name>`` and the rows of the report. One path
    component: letters, digits, ``_``, ``.`` and ``-``, but not ``.`` or ``..`` (which name the current or
    the parent folder: a run there would write into, and with ``--force`` delete from, a user's folder)."""
    description: str = ""
    """Free text shown in the report."""
    paper_row: PaperRow | None = None
    """Row of Table II this experiment reproduces (its values are shown beside ours)."""
    source: SourceConfig
    """The source task: inline, or the path of a YAML file (relative to this file) holding it."""
    target: TeamConfig
    """The target task and its hunters."""
    transfer: list[Direction] = Field(default_factory=list)
    """Transfer directions; a target hunter without one learns from scratch in both arms."""
    learning: LearningConfig = Field(default_factory=LearningConfig)
    """Q-learning and transfer parameters (paper defaults)."""
    episodes: StrictInt = Field(10_000, ge=1, le=MAX_EPISODES)
    """Episodes learned in the target task, per arm and seed (at most :data:`MAX_EPISODES`)."""
    seeds: int | list[Annotated[int, Field(ge=0)]] = 20
    """Number of seeds (0..n-1) or an explicit list of experiment seeds (at most :data:`MAX_SEEDS`)."""
    window: StrictInt = Field(100, ge=1)
    """Episodes at the start (JS, RJS) and at the end (DCS, RDCS) of a curve that the metrics use."""
    metrics: MetricsConfig = Field(default_factory=MetricsConfig)
    """Further metric options."""
    game: GameSection = Field(default_factory=GameSection)
    """Game rules, written ``game: {preset: NAME, <GameConfig key>: value, ...}`` (:class:`GameSection`)."""
    reasoner: Reasoner = DEFAULT_REASONER
    """Reasoner applied to the ontologies before the mappings are resolved."""
    ontology: Path | None = None
    """Ontology directory (relative to this file); default: the shipped ``ontologies/``."""
    allow_gaps: bool = False
    """Accept mappings with unmatched target actions or slots (they get no transferred value)."""

    @field_validator("name")
    @classmethod
    def _check_name(cls, value: str) -> str:
        if not RUN_NAME.fullmatch(value) or value in {".", ".."}:
            raise PydanticCustomError(
                "kcf",
                'a name is one folder name (runs/<name>): letters, digits, _ . -, not . or ..; got "{name}"',
                {"name": value},
            )
        return value

    @field_validator("seeds", mode="before")
    @classmethod
    def _check_seeds(cls, value: Any) -> Any:
        example = "a number of seeds (20) or a list of seeds ([3, 7, 11])"
        count = value if _whole(value) else len(value) if isinstance(value, list) else 0
        if count > MAX_SEEDS:
            raise PydanticCustomError("kcf", f"at most {MAX_SEEDS:,} seeds, got {count:,}")
        return _positions(value, what="a seed", example=example)

    @property
    def seed_values(self) -> tuple[int, ...]:
        """The experiment seeds, in order."""
        return tuple(range(self.seeds)) if isinstance(self.seeds, int) else tuple(self.seeds)

    @property
    def selects(self) -> bool:
        """The source is chosen from the knowledge repository (``source: {select: repository}``)."""
        return self.source.select is not None

    @property
    def source_episodes(self) -> int:
        return self.source.episodes or self.episodes

    @property
    def source_learning(self) -> LearningConfig:
        return self.source.learning or self.learning

    @property
    def source_game(self) -> GameSection:
        """The source task's game section: its own, or the experiment's."""
        return self.source.game or self.game

    @property
    def game_preset(self) -> str | None:
        """The preset the target task's rules start from (``game.preset``), for the metrics and the report."""
        return self.game.preset

    def resolved_data(self) -> dict[str, Any]:
        """The experiment as YAML data with every inherited value written out: loading it gives the same
        experiment (the run directory's ``config.yaml``)."""
        if self.selects:
            selected = self.source.model_dump(mode="json", include={"name", "select", "repo"})
            return {**self.model_dump(mode="json", exclude={"source"}), "source": selected}
        source = {
            **self.source.model_dump(mode="json", exclude={"select", "repo"}),
            "episodes": self.source_episodes,
            "learning": self.source_learning.model_dump(mode="json"),
            "game": self.source_game.model_dump(mode="json"),
        }
        return {**self.model_dump(mode="json", exclude={"source"}), "source": source}


@dataclass(frozen=True)
class ExperimentFile:
    """A loaded experiment: its resolved config and where each key came from (for error messages)."""

    config: ExperimentConfig
    origin: Origin

    @property
    def path(self) -> Path | None:
        return self.origin.path

    def error(self, key_path: str, message: str, hint: str | None = None) -> ConfigError:
        """A ConfigError at ``key_path`` with the file and line where that key is written."""
        return self.origin.error(key_path, message, hint)


def _source_section(raw: Any, base_dir: Path | None, file: str | None) -> tuple[Any, Path | None, str]:
    """The source mapping (read from its own file when ``source`` is a path), that file, its text."""
    if raw is None or isinstance(raw, dict):
        return raw, None, ""
    if not isinstance(raw, str):
        expected = "expected the path of a source-task file or a mapping with task and hunters"
        message = f"{expected}, got {shown(raw)}"
        raise ConfigError(message, file=file, element="source")
    path = Path(raw) if Path(raw).is_absolute() or base_dir is None else base_dir / raw
    if path.is_dir():
        raise ConfigError(f"source {shown(raw)} is a directory, not a YAML file", file=file, element="source")
    if not path.is_file():
        message = f"source file {shown(raw)} not found (looked for {str(path)[:200]})"
        raise ConfigError(message, file=file, element="source")
    text, data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(
            "a source-task file must be a YAML mapping with task and hunters"
            + (" (the file is empty)" if data is None else ""),
            file=str(path),
            line=1,
        )
    if "name" not in data:
        data = {**data, "name": path.stem}
    return data, path, text


def is_source_task(data: Any) -> bool:
    """A source-task file (``task``, ``hunters``...), not an experiment: no ``source`` or ``target`` key."""
    keys = set(data) if isinstance(data, dict) else set()
    return not {"source", "target"} & keys and bool({"task", "hunters"} & keys)


def prepared_data(text: str, file: str | None, base_dir: Path | None) -> tuple[dict[str, Any], Origin]:
    """The experiment's data (its source read from its file, its ontology folder resolved) and its origin;
    a ConfigError for malformed YAML, a source-task file, an unreadable source, no such ontology folder."""
    data = parse_yaml(text, file)
    locator = YamlLocator(text)
    if not isinstance(data, dict):
        empty = " (the file is empty)" if data is None else ""
        raise ConfigError(f"an experiment file must be a YAML mapping of keys{empty}", file=file, line=1)
    data = dict(data)
    if is_source_task(data):
        raise ConfigError(
            "this is a source-task file, not an experiment",
            file=file,
            line=1,
            hint="name it in an experiment with `source: <this file>` (see experiments/self_transfer.yaml)",
        )
    source, source_path, source_text = _source_section(data.get("source"), base_dir, file)
    source_locator = YamlLocator(source_text) if source_path else None
    if isinstance(source, dict):
        data["source"] = source if source_path else {"name": "source", **source}
    repo = source.get("repo") if isinstance(source, dict) else None
    if base_dir is not None and isinstance(repo, str) and "://" not in repo:
        data["source"] = {**data["source"], "repo": str((base_dir / repo).resolve())}
    if base_dir is not None and isinstance(data.get("ontology"), str):
        data["ontology"] = str((base_dir / data["ontology"]).resolve())
    if isinstance(data.get("ontology"), str) and not Path(data["ontology"]).is_dir():
        error = ConfigError(f"no ontology folder {data['ontology']}", file=file, element="ontology")
        raise with_line(error, locator)
    return data, Origin(Path(file) if file else None, locator, source_path, source_locator)


def parse_experiment(text: str, *, file: str | None = None, base_dir: Path | None = None) -> ExperimentFile:
    """Load an experiment from YAML text (``base_dir`` resolves the source file and the ontology dir)."""
    data, origin = prepared_data(text, file, base_dir)
    try:
        config = validate_model(ExperimentConfig, data, file=file)
    except ConfigError as err:
        raise origin.error(err.element or "", err.message, err.hint) from None
    loaded = ExperimentFile(config, origin)
    check_experiment(loaded)
    return loaded


def load_experiment(path: str | Path) -> ExperimentFile:
    """Load and structurally validate an experiment file (see the module docstring)."""
    path = Path(path)
    text, _ = read_yaml(path)
    return parse_experiment(text, file=str(path), base_dir=path.resolve().parent)


def with_overrides(
    loaded: ExperimentFile,
    *,
    seeds: int | None = None,
    episodes: int | None = None,
    source_episodes: int | None = None,
    game_preset: str | None = None,
    window: int | None = None,
) -> ExperimentFile:
    """The experiment with command-line overrides applied and re-validated (``--seeds``, ``--episodes``...).

    ``game_preset`` replaces the game rules of the experiment and of its source by that preset (the
    experiment's own overrides on top of its preset are dropped: a preset comparison compares presets); an
    unknown name is a ConfigError at ``game.preset`` without a file (it is not written in one).
    """
    data = loaded.config.model_dump()
    if seeds is not None:
        data["seeds"] = seeds
    if episodes is not None:
        data["episodes"] = episodes
    if source_episodes is not None:
        data["source"]["episodes"] = source_episodes
    if window is not None:
        data["window"] = window
    if game_preset is not None:
        data["game"] = validate_model(GameSection, {"preset": game_preset}, prefix="game")
        data["source"]["game"] = None
    try:
        config = validate_model(ExperimentConfig, data, file=str(loaded.path) if loaded.path else None)
    except ConfigError as err:
        raise loaded.error(err.element or "", err.message, err.hint) from None
    updated = ExperimentFile(config, loaded.origin)
    check_experiment(updated)
    return updated
