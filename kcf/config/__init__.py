"""Stage 1, config: the game and learning rules with their presets, the experiment file schema, YAML locating.

Nothing from YAML crosses this stage: files become frozen, strict pydantic models here.
"""

from kcf.config.rules import (
    GAME_PRESETS,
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

__all__ = [
    "GAME_PRESETS",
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
