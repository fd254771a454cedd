"""The named game presets: bundles of the paper's open rules (README "Where the paper is silent").

Plain data, no pydantic: the command line lists the names (``--preset`` choices) without loading the config
models. :func:`preset_rules` is the one lookup of a name; :class:`kcf.config.rules.GameSection` validates a
preset's values with the keys written beside it.

>>> preset_rules("calibrated")["adjacency"]
4
>>> preset_rules("paper")
Traceback (most recent call last):
...
kcf.errors.ConfigError: preset: unknown game preset 'paper'; known: calibrated, closest-levels, text
"""

from __future__ import annotations

import copy
from typing import Any

from kcf.errors import ConfigError

GAME_PRESETS: dict[str, dict[str, Any]] = {
    # Follows the paper's text: the prey flees what it sees; a flee move can be blocked; 8-neighbourhood
    # capture (4-neighbourhood with a fleeing prey is never captured: see docs/calibration.md); sight of one
    # cell around every agent, the reading under which the 3-vs-1 first-100 levels match Table II.
    "text": {
        "adjacency": 8,
        "prey_policy": "flee",
        "prey_flee_blocked": "stay",
        "long_move": "stop_before_obstacle",
        "sight_all": {"metric": "chebyshev", "radius": 1},
    },
    # Calibrated to the paper's 2-vs-1 curve levels: 4-neighbourhood capture, random prey, the sight ranges
    # of the ontology (Fig. 6 reading), all-or-nothing 2-cell moves.
    "calibrated": {
        "adjacency": 4,
        "prey_policy": "random",
        "prey_flee_blocked": "stay",
        "long_move": "all_or_nothing",
    },
    # The closest to all four rows of Table II found by benchmarks/calibrate.py (docs/calibration.md):
    # 4-neighbourhood capture tested after every single move, random prey, 2-cell moves that stop before an
    # obstacle, every hunter sees a Chebyshev square of radius 4. First-100 levels of all four conditions
    # without transfer within 0.7-1.3x of the paper's; worst row ~3x (3-vs-1 last-100 levels too low,
    # with-transfer first-100 of the hunter-3 conditions too high), against ~6x for "calibrated".
    # No preset found reproduces every row within 1.5x.
    "closest-levels": {
        "adjacency": 4,
        "capture_check": "after_each_move",
        "prey_policy": "random",
        "prey_flee_blocked": "stay",
        "long_move": "stop_before_obstacle",
        "sight_hunters": {"metric": "chebyshev", "radius": 4},  # every hunter type, a new one too
    },
}

PRESET_NAMES: tuple[str, ...] = tuple(sorted(GAME_PRESETS))
"""The preset names, sorted (for ``--preset`` choices and messages)."""


def preset_rules(name: str) -> dict[str, Any]:
    """The rules of the game preset ``name``, as plain data (a copy: the caller may change it).

    Raises:
        ConfigError: there is no such preset (element ``preset``); the message lists the known names.
    """
    if not isinstance(name, str) or name not in GAME_PRESETS:
        raise ConfigError(f"unknown game preset {name!r}; known: {', '.join(PRESET_NAMES)}", element="preset")
    return copy.deepcopy(GAME_PRESETS[name])
