"""The "closest-levels" game preset (docs/calibration.md): it exists, validates and says what the doc says.

No level is tested here: the levels are stochastic and slow to measure; benchmarks/calibrate.py prints them.
"""

from __future__ import annotations

import pytest

from kcf.config.presets import GAME_PRESETS
from kcf.config.rules import GameConfig, GameSection, Sight, validate_model
from kcf.errors import ConfigError


def test_preset_is_listed_and_validates() -> None:
    assert "closest-levels" in GAME_PRESETS
    game = validate_model(GameConfig, GAME_PRESETS["closest-levels"])
    assert game == GameConfig.preset("closest-levels")


def test_preset_holds_the_rules_docs_calibration_describes() -> None:
    game = GameConfig.preset("closest-levels")
    assert game.adjacency == 4
    assert game.capture_check == "after_each_move"
    assert game.prey_policy == "random"
    assert game.long_move == "stop_before_obstacle"
    square_of_four = Sight(metric="chebyshev", radius=4)
    assert game.sight_hunters == square_of_four  # every hunter type, whatever its name; not the prey
    assert game.sight == {} and game.sight_all is None
    assert game.grid_size == 7  # the paper's 7 x 7 world is not changed by the preset


def test_preset_accepts_overrides_and_rejects_unknown_keys() -> None:
    assert GameConfig.preset("closest-levels", step_cap=500).step_cap == 500
    with pytest.raises(ConfigError, match="adjacancy"):
        validate_model(GameConfig, {**GAME_PRESETS["closest-levels"], "adjacancy": 8})


def test_existing_presets_keep_their_rules() -> None:
    assert GameConfig.preset("calibrated").capture_check == "end_of_round"
    assert GameConfig.preset("calibrated").long_move == "all_or_nothing"
    assert GameConfig.preset("text").sight_all == Sight(metric="chebyshev", radius=1)


def test_a_game_section_names_its_preset_and_loads_back_from_its_dump() -> None:
    # the run directory's config.yaml is such a dump: it must give the same rules and the same preset name
    section = GameSection(preset="text", step_cap=500)
    assert section.preset == "text" and section.rules.prey_policy == "flee" and section.rules.step_cap == 500
    assert validate_model(GameSection, section.model_dump(mode="json")) == section
    assert GameSection().preset is None and GameSection().rules == GameConfig()


def test_an_unknown_preset_name_lists_the_known_ones() -> None:
    with pytest.raises(ConfigError, match="'paper'; known: calibrated, closest-levels, text") as caught:
        GameConfig.preset("paper")
    assert caught.value.element == "preset"
