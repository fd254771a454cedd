"""Finished run directories, read back for the report: :func:`load_runs` (what ``kcf report`` reads).

Everything read here is input: ``metrics.json`` and ``config.yaml`` are parsed within bounds (JSON nesting,
:func:`kcf.config.yamlfile.read_yaml`), the run's ``episodes`` and ``seeds`` are checked against the schema's
bounds, and each seed result's curve must hold exactly the run's episodes, checked from its ``.npy`` header
before its data is read (:meth:`kcf.experiment.rundir.RunDirectory.read_seed`).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kcf.config.schema import MAX_EPISODES, MAX_SEEDS
from kcf.config.yamlfile import read_yaml
from kcf.errors import ConfigError
from kcf.experiment.plan import ARMS, Arm
from kcf.experiment.rundir import RunDirectory
from kcf.results.report import REPORTED_KEYS, RunData


def load_curves(
    run_dir: Path, seeds: Sequence[int], episodes: int | None = None
) -> dict[Arm, NDArray[np.int64]]:
    """Per arm, a ``(n_seeds, episodes)`` array of the seed results in ``run_dir``; every curve must hold
    ``episodes`` episodes (default: as many as the first one)."""
    directory = RunDirectory(run_dir)
    if episodes is None and seeds:
        episodes = len(directory.read_seed(ARMS[0], seeds[0]).steps)
    return {
        arm: np.stack([directory.read_seed(arm, seed, episodes).steps for seed in seeds]) for arm in ARMS
    }


def expand_run_dirs(paths: Sequence[str | Path]) -> list[Path]:
    """Run directories from the arguments: a run directory itself, or a directory holding several."""
    found: list[Path] = []
    for raw in paths:
        path = Path(raw)
        if (path / "run.json").is_file():
            found.append(path)
            continue
        children = sorted(p for p in path.glob("*/run.json"))
        if not children:
            raise ConfigError(
                "not a run directory (no run.json here or in its subdirectories)", file=str(path)
            )
        found += [child.parent for child in children]
    return found


def load_run(path: Path) -> RunData:
    """Read a finished run directory; a run without ``metrics.json`` is reported as unfinished."""
    metrics_path = path / "metrics.json"
    if not metrics_path.is_file():
        raise ConfigError(
            "the run has no metrics.json (not finished?)",
            file=str(path),
            hint="finish it with `kcf run FILE --resume --out RUN_DIR`",
        )
    rewrite = "rewrite them with `kcf run EXPERIMENT.yaml --resume --out RUN_DIR` (or RUN_DIR/config.yaml)"
    try:
        metrics = json.loads(metrics_path.read_text(encoding="utf-8"))
        _, config = read_yaml(path / "config.yaml")  # bounded, as every YAML kcf reads
    except (OSError, ValueError, RecursionError) as err:  # RecursionError: JSON nested thousands deep
        reason = "nested too deeply" if isinstance(err, RecursionError) else str(err)[:200]
        raise ConfigError(f"cannot read the run's results: {reason}", file=str(path), hint=rewrite) from None
    except ConfigError as err:
        message = f"cannot read the run's results: {err.message}"
        raise ConfigError(message, file=err.file, line=err.line, element=err.element, hint=rewrite) from None
    entry = next(iter(metrics.values()), None) if isinstance(metrics, dict) else None
    if not isinstance(config, dict) or not isinstance(entry, dict) or not REPORTED_KEYS <= set(entry):
        message = "metrics.json or config.yaml is not what kcf run writes"
        raise ConfigError(message, file=str(path), hint=rewrite)
    episodes, seeds = entry.get("episodes"), entry.get("seeds")
    if not _count(episodes, MAX_EPISODES) or not isinstance(seeds, list) or not 0 < len(seeds) <= MAX_SEEDS:
        message = "metrics.json's episodes or seeds are not what kcf run writes"
        raise ConfigError(message, file=str(metrics_path), hint=rewrite)
    curves = load_curves(path, seeds, episodes)
    return RunData(path, next(iter(metrics)), entry, config, curves, selected=_selected(path, rewrite))


def _selected(path: Path, rewrite: str) -> dict[str, Any] | None:
    """``selected_source.json`` (a source selected from the repository), None when the run has none."""
    file = path / "selected_source.json"
    if not file.is_file():
        return None
    try:
        selected = json.loads(file.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        selected = None
    picks = selected.get("picks") if isinstance(selected, dict) else None
    well_formed = isinstance(picks, list) and all(isinstance(p, dict) for p in picks)
    if not well_formed or not all(isinstance(pick.get("item"), dict) for pick in picks):
        raise ConfigError("selected_source.json is not what kcf run writes", file=str(file), hint=rewrite)
    return selected


def _count(value: Any, most: int) -> bool:
    """A whole number from 1 to ``most`` (JSON ``true`` is not one)."""
    return isinstance(value, int) and not isinstance(value, bool) and 1 <= value <= most


def load_runs(paths: Sequence[str | Path]) -> list[RunData]:
    """Every run directory named (or held by a named directory), each once, loaded for the report."""
    unique = list(dict.fromkeys(path.resolve() for path in expand_run_dirs(paths)))
    return [load_run(path) for path in unique]
