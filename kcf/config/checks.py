"""Checks of an experiment across its keys, once each key is valid on its own (:mod:`kcf.config.schema`).

Seeds, the window against the episodes, the directions' positions and their τ sums (eq. 8), and the two
kinds of source: a source task (``task``, ``hunters``, a ``source`` position in every direction) or a source
selected from the knowledge repository (``source: {select: repository}``: no task, no positions). Every
error is a :class:`~kcf.errors.ConfigError` at the key path, with its file and line.
"""

from __future__ import annotations

from typing import Any

from kcf.config.rules import check_tau_sum
from kcf.config.schedule import tau_peak
from kcf.errors import ConfigError

ExperimentFile = Any
"""A :class:`kcf.config.schema.ExperimentFile` (named here without importing it: schema imports this)."""


def check_experiment(loaded: ExperimentFile) -> None:
    """Checks across keys: seeds, the window against the episodes, the directions' positions."""
    config, seen = loaded.config, set()
    if isinstance(config.seeds, int) and config.seeds < 1:
        raise loaded.error("seeds", f"need at least one seed, got {config.seeds}")
    if isinstance(config.seeds, list) and (not config.seeds or len(set(config.seeds)) != len(config.seeds)):
        raise loaded.error("seeds", "need a non-empty list of distinct seeds")
    if config.window > config.episodes:
        raise loaded.error(
            "window",
            f"the window ({config.window} episodes) is longer than the curve ({config.episodes} episodes)",
            hint="lower `window` or raise `episodes`",
        )
    _check_source_kind(loaded)
    for number, direction in enumerate(config.transfer):
        if direction.target >= len(config.target.hunters):
            raise loaded.error(
                f"transfer.{number}.target",
                f"target position {direction.target} is out of range: target.hunters has "
                f"{len(config.target.hunters)} hunters (positions 0..{len(config.target.hunters) - 1})",
            )
        for source in direction.sources:
            if source >= len(config.source.hunters):
                raise loaded.error(
                    f"transfer.{number}.source",
                    f"source position {source} is out of range: source.hunters has "
                    f"{len(config.source.hunters)} hunters (positions 0..{len(config.source.hunters) - 1})",
                )
            if (direction.target, source) in seen:
                message = f"direction {source} -> {direction.target} is given twice"
                raise loaded.error(f"transfer.{number}", message)
            seen.add((direction.target, source))
    _check_tau_sums(loaded)


SELECT_KEYS = {"name", "select", "repo"}
"""The keys of a source selected from the repository (its task, hunters and learning are the item's)."""


def _check_source_kind(loaded: ExperimentFile) -> None:
    """A source task needs task, hunters and every direction's source; a selected source takes none."""
    config = loaded.config
    source = config.source
    if not config.selects:
        hint = "or write `source: {select: repository}` to choose the knowledge from a repository"
        for key in ("task", "hunters"):
            if not getattr(source, key):
                raise loaded.error(f"source.{key}", "Field required", hint=hint)
        if source.repo is not None:
            raise loaded.error("source.repo", "a repository is named only with `select: repository`")
        for number, direction in enumerate(config.transfer):
            if direction.source is None:
                raise loaded.error(f"transfer.{number}.source", "Field required")
        return
    for key, field in type(source).model_fields.items():
        if key not in SELECT_KEYS and getattr(source, key) != field.get_default(call_default_factory=True):
            raise loaded.error(
                f"source.{key}",
                "a source selected from the repository takes no " + key,
                hint="the item brings its own task, agent type and learning; keep select, repo, name",
            )
    targets: set[int] = set()
    for number, direction in enumerate(config.transfer):
        if direction.target in targets:
            raise loaded.error(f"transfer.{number}", f"target {direction.target} is given twice")
        targets.add(direction.target)
        if direction.source is not None:
            raise loaded.error(
                f"transfer.{number}.source",
                "a source selected from the repository has no positions",
                hint="give only the target (and tau): that hunter reuses what the repository selects for it",
            )


def _check_tau_sums(loaded: ExperimentFile) -> None:
    """Eq. 8 needs the τ of one target hunter's sources to sum to less than 1 (:func:`check_tau_sum`)."""
    config, taus = loaded.config, {}
    for number, direction in enumerate(config.transfer):
        tau = tau_peak(config.learning.tau if direction.tau is None else direction.tau)
        taus.setdefault(direction.target, []).extend([tau] * max(1, len(direction.sources)))
        try:
            check_tau_sum(taus[direction.target], f"transfer.{number}", f"target hunter {direction.target}'s")
        except ConfigError as err:
            raise loaded.error(err.element or "", err.message, err.hint) from None
