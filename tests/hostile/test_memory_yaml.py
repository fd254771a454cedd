"""Experiment files that cost minutes of CPU or gigabytes from a few hundred bytes (issue 13, section 3).

A "billion laughs" of nested anchors and aliases, a recursive alias, deep nesting, huge counts: each is a
ConfigError naming the file, the key and the line, raised at once, with a short message.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from kcf.config.schema import MAX_EPISODES, MAX_SEEDS, load_experiment, parse_experiment
from kcf.config.yamlfile import MAX_YAML_BYTES, shown
from kcf.errors import ConfigError
from kcf.validate.sources import Sources
from kcf.validate.sources import parse_experiment as validate_experiment

TEAM = "{task: 2v1, hunters: [hunter1, hunter2]}"
HEAD = f"name: demo\nsource: {TEAM}\ntarget: {TEAM}\n"


def laughs(depth: int, key: str = "seeds") -> str:
    """``key`` holding nested anchors: level i is nine aliases of level i - 1 (9**depth values in all)."""
    levels = ["  l0: &l0 [1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    levels += [f"  l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]" for i in range(1, depth)]
    return HEAD + f"{key}:\n" + "\n".join(levels) + "\n"


def refused(text: str, match: str, seconds: float = 1.0) -> ConfigError:
    started = time.perf_counter()
    with pytest.raises(ConfigError, match=match) as caught:
        parse_experiment(text, file="bomb.yaml")
    assert time.perf_counter() - started < seconds
    assert len(str(caught.value)) < 300, "a message must never show an unbounded value"
    return caught.value


def test_an_alias_bomb_in_seeds_is_refused_at_once_with_a_short_message():
    # 531,441 values from 434 bytes: the message repr'd them all (1.9 MB, 0.5 s; nine levels took 110 s and
    # 3.7 GB, which this test must not cost where the bound is missing)
    text = laughs(6)
    assert len(text) < 500
    error = refused(text, "expands to more than 100,000 values through anchors")
    assert (error.file, error.element, error.line) == ("bomb.yaml", "seeds", 10)


def test_a_few_aliases_are_still_fine():
    text = HEAD.replace(f"source: {TEAM}\n", "") + "learning: &same {alpha: 0.2}\n"
    loaded = parse_experiment(text + "source: {task: 2v1, hunters: [hunter1, hunter2], learning: *same}\n")
    assert loaded.config.source_learning.alpha == 0.2


def test_a_recursive_alias_is_refused():
    refused(HEAD + "seeds: &loop [1, *loop]\n", "an alias refers to a value that contains it")


def test_deep_nesting_is_refused_before_the_scanner_spends_seconds_on_it():
    error = refused(HEAD + "seeds: " + "[" * 5000 + "]" * 5000 + "\n", "nested more than 50 deep")
    assert error.line == 4


def test_deep_block_nesting_is_a_config_error_not_a_recursion_error():
    nested = "".join(f"{' ' * level}k:\n" for level in range(1, 1000)) + " " * 1000 + "k: 1\n"
    refused(HEAD + "description:\n" + nested, "nested too deeply", seconds=5.0)


@pytest.mark.parametrize(
    ("value", "match"),
    [("1" * 5000, "a value cannot be read: Exceeds the limit"), ("2001-02-30", "day is out of range")],
)
def test_a_value_python_cannot_build_is_a_config_error(value, match):
    refused(HEAD + f"seeds: [{value}]\n", match)


def test_a_file_over_the_size_limit_is_not_read(tmp_path: Path):
    path = tmp_path / "big.yaml"
    path.write_text(HEAD + "# " + "x" * MAX_YAML_BYTES + "\n")
    with pytest.raises(ConfigError, match="an experiment file is at most 1,048,576") as caught:
        load_experiment(path)
    assert caught.value.file == str(path)


def test_validate_reports_an_alias_bomb_as_a_syntax_finding(tmp_path: Path):
    path = tmp_path / "experiments" / "bomb.yaml"
    path.parent.mkdir()
    path.write_text(laughs(9))
    sources = Sources()
    started = time.perf_counter()
    validate_experiment(sources, path)
    assert time.perf_counter() - started < 1.0
    (finding,) = sources.findings
    assert finding.check == "KCF-SYNTAX" and finding.line == 10 and "expands to more than" in finding.message


def test_shown_bounds_any_value():
    value: list = [1] * 9
    for _ in range(8):
        value = [value] * 9  # 387 million leaves, shared
    started = time.perf_counter()
    assert len(shown(value)) <= 80 and len(shown({"k" * 10**6: "v" * 10**6})) <= 80
    assert time.perf_counter() - started < 0.1


@pytest.mark.parametrize(
    ("line", "element", "match"),
    [
        ("episodes: 1000000000000000000", "episodes", f"less than or equal to {MAX_EPISODES}"),
        ("seeds: 1000000000000000000", "seeds", f"at most {MAX_SEEDS:,} seeds"),
        pytest.param(  # PyYAML reads 10,001 seeds in about a second
            f"seeds: {list(range(MAX_SEEDS + 1))}",
            "seeds",
            "at most 10,000 seeds, got 10,001",
            marks=pytest.mark.slow,
        ),
        ("game: {step_cap: 10000000000000000000}", "game.step_cap", "less than or equal to 1000000000"),
    ],
)
def test_counts_that_size_an_allocation_are_bounded(line, element, match):
    error = refused(HEAD + line + "\n", match, seconds=10.0)  # PyYAML reads 10,001 seeds in about a second
    assert error.element == element and error.line == 4


def test_source_episodes_are_bounded_too():
    text = HEAD.replace("hunter2]}", "hunter2], episodes: 10000000000}", 1)
    error = refused(text, "less than or equal to")
    assert error.element == "source.episodes"
