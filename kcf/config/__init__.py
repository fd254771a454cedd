"""Stage 1, config: the game and learning rules with their presets, the experiment file schema, YAML locating.

Nothing from YAML crosses this stage: files become frozen, strict pydantic models here. The names below are
imported on first use (:func:`kcf.lazy_export`): :mod:`kcf.config.presets` is plain data, without pydantic.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from kcf import lazy_export

if TYPE_CHECKING:
    from kcf.config.presets import GAME_PRESETS, PRESET_NAMES
    from kcf.config.rules import (
        GameConfig,
        LearningConfig,
        Sight,
        StrictModel,
        check_names,
        default_start_positions,
        validate_model,
    )
    from kcf.config.schema import (
        ExperimentConfig,
        ExperimentFile,
        load_experiment,
        parse_experiment,
        with_overrides,
    )

EXPORTS: dict[str, str] = {
    "GAME_PRESETS": "kcf.config.presets",
    "PRESET_NAMES": "kcf.config.presets",
    "GameConfig": "kcf.config.rules",
    "LearningConfig": "kcf.config.rules",
    "Sight": "kcf.config.rules",
    "StrictModel": "kcf.config.rules",
    "check_names": "kcf.config.rules",
    "default_start_positions": "kcf.config.rules",
    "validate_model": "kcf.config.rules",
    "ExperimentConfig": "kcf.config.schema",
    "ExperimentFile": "kcf.config.schema",
    "load_experiment": "kcf.config.schema",
    "parse_experiment": "kcf.config.schema",
    "with_overrides": "kcf.config.schema",
}
"""Public name -> the module defining it."""

__all__ = [
    "GAME_PRESETS",
    "PRESET_NAMES",
    "ExperimentConfig",
    "ExperimentFile",
    "GameConfig",
    "LearningConfig",
    "Sight",
    "StrictModel",
    "check_names",
    "default_start_positions",
    "load_experiment",
    "parse_experiment",
    "validate_model",
    "with_overrides",
]


def __getattr__(name: str) -> Any:
    return lazy_export(__name__, EXPORTS, name)
