"""Experiment-file validation, one error at a time: each names the file, the key path and the line."""

from __future__ import annotations

from pathlib import Path

import pytest

from kcf.config.schema import load_experiment, parse_experiment, with_overrides
from kcf.errors import ConfigError
from kcf.experiment.plan import build_plan
from kcf.paths import EXPERIMENT_DIR, ONTOLOGY_DIR

# A valid experiment; the tests below break one line of it at a time. Line numbers matter: see the asserts.
VALID = f"""\
name: demo
source: {EXPERIMENT_DIR / "source_2v1.yaml"}
target:
  task: 3v1
  hunters: [hunter1, hunter2, hunter3]
transfer:
  - {{target: 0, source: 1}}
  - {{target: 1, source: 0}}
learning: {{alpha: 0.1, tau: 0.5}}
episodes: 200
seeds: 2
window: 100
game:
  preset: calibrated
reasoner: owlrl
ontology: {ONTOLOGY_DIR}
"""


def write(tmp_path: Path, text: str, name: str = "demo.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def error_of(tmp_path: Path, text: str, kb=None) -> ConfigError:
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as caught:
        loaded = load_experiment(path)
        build_plan(loaded, kb)
    return caught.value


def test_the_valid_experiment_loads_with_its_values(tmp_path: Path, kb) -> None:
    loaded = load_experiment(write(tmp_path, VALID))
    config = loaded.config
    assert config.target.hunters == ["hunter1", "hunter2", "hunter3"]
    assert config.source.name == "source_2v1" and config.source.hunters == ["hunter1", "hunter2"]
    assert config.seed_values == (0, 1)
    assert config.game.rules.adjacency == 4 and config.game.preset == "calibrated"  # the calibrated preset
    assert config.learning.gamma == 0.99  # unset: the paper's default
    assert config.source_episodes == 200  # the source inherits the experiment's episodes
    plan = build_plan(loaded, kb)
    assert [(d.target_position, d.source_position) for d in plan.directions] == [(0, 1), (1, 0)]
    assert plan.directions[0].mapping.target_agent == "hunter1"
    assert plan.directions[0].mapping.source_agent == "hunter2"


def test_unknown_top_level_key_suggests_the_near_match(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace("episodes: 200", "episode: 200"))
    assert error.file == str(tmp_path / "demo.yaml") and error.line == 10
    assert error.element == "episode" and "did you mean 'episodes'" in error.message


def test_unknown_nested_key_names_the_key_path(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace("alpha: 0.1", "alfa: 0.1"))
    assert (error.element, error.line) == ("learning.alfa", 9)
    assert "did you mean 'alpha'" in error.message


def test_unknown_game_rule_beside_the_preset_suggests_the_rule(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace("  preset: calibrated", "  preset: calibrated\n  adjacenci: 4"))
    assert (error.element, error.line) == ("game.adjacenci", 15)
    assert "did you mean 'adjacency'" in error.message


def test_unknown_preset_lists_the_known_ones(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace("preset: calibrated", "preset: paper"))
    assert (error.element, error.line) == ("game.preset", 14)
    assert "calibrated" in error.message and "text" in error.message


def test_wrong_type_names_the_key_and_line(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace("episodes: 200", "episodes: many"))
    assert (error.element, error.line) == ("episodes", 10)
    assert "integer" in error.message


def test_a_list_given_as_a_string_is_a_type_error(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace("[hunter1, hunter2, hunter3]", "hunter1"))
    assert (error.element, error.line) == ("target.hunters", 5)
    assert "list" in error.message


def test_out_of_range_value_is_an_error(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace("tau: 0.5", "tau: 1.5"))
    assert (error.element, error.line) == ("learning.tau", 9)


def test_window_longer_than_the_episodes_is_an_error(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace("episodes: 200", "episodes: 50"))
    assert (error.element, error.line) == ("window", 12)
    assert "longer than the curve" in error.message


def test_direction_to_a_missing_target_position(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace("{target: 1, source: 0}", "{target: 3, source: 0}"))
    assert (error.element, error.line) == ("transfer.1.target", 8)
    assert "out of range" in error.message


def test_direction_from_a_missing_source_position(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace("{target: 1, source: 0}", "{target: 1, source: 2}"))
    assert (error.element, error.line) == ("transfer.1.source", 8)


def test_unknown_agent_is_checked_against_the_ontology(tmp_path: Path, kb) -> None:
    error = error_of(tmp_path, VALID.replace("hunter2, hunter3]", "hunter9, hunter3]"), kb)
    assert (error.element, error.line) == ("target.hunters.1", 5)
    assert "unknown agent type 'hunter9'" in error.message and "hunter3" in error.message


def test_unknown_task_is_checked_against_the_ontology(tmp_path: Path, kb) -> None:
    error = error_of(tmp_path, VALID.replace("task: 3v1", "task: 4v1"), kb)
    assert (error.element, error.line) == ("target.task", 4)
    assert "unknown task '4v1'" in error.message and "2v1" in error.message


def test_hunter_count_must_fit_the_task(tmp_path: Path, kb) -> None:
    error = error_of(tmp_path, VALID.replace("task: 3v1", "task: 2v1"), kb)
    assert error.element == "target.hunters" and "2 hunters" in error.message


def test_an_error_in_a_referenced_source_file_names_that_file(tmp_path: Path, kb) -> None:
    source = write(tmp_path, "task: 2v1\nhunters: [hunter1, hunterX]\n", "my_source.yaml")
    error = error_of(tmp_path, VALID.replace(str(EXPERIMENT_DIR / "source_2v1.yaml"), str(source)), kb)
    assert (error.file, error.element, error.line) == (str(source), "hunters.1", 2)


def test_a_missing_source_file_is_an_error(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace(str(EXPERIMENT_DIR / "source_2v1.yaml"), "nowhere.yaml"))
    assert error.element == "source" and "not found" in error.message


def test_a_mapping_with_gaps_is_refused_unless_allowed(tmp_path: Path, none_kb) -> None:
    # Without reasoning, hunter 2's diagonal classes (defined, not asserted) sit nowhere in the action
    # hierarchy: hunter2 <- hunter1 leaves its four diagonal moves without a source action.
    no_reasoning = VALID.replace("reasoner: owlrl", "reasoner: none")
    with pytest.raises(ConfigError) as caught:
        build_plan(load_experiment(write(tmp_path, no_reasoning)), none_kb)
    assert (caught.value.element, caught.value.line) == ("transfer.1", 8)  # hunter2 <- hunter1
    assert "gaps" in caught.value.message and "hunter2_upper_right" in caught.value.message
    allowed = build_plan(load_experiment(write(tmp_path, no_reasoning + "allow_gaps: true\n")), none_kb)
    assert [m.sources for m in allowed.directions[1].mapping.action_matches][0] == ()


def test_invalid_yaml_reports_the_line(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace("transfer:\n", "transfer: [\n"))
    assert error.line is not None and error.message.startswith("invalid YAML")


def test_overrides_are_validated_too(tmp_path: Path) -> None:
    loaded = load_experiment(write(tmp_path, VALID))
    assert with_overrides(loaded, seeds=5, episodes=300).config.seed_values == (0, 1, 2, 3, 4)
    with pytest.raises(ConfigError, match="longer than the curve"):
        with_overrides(loaded, episodes=10)
    preset = with_overrides(loaded, game_preset="text").config
    assert preset.game.rules.prey_policy == "flee" and preset.source_game.rules.prey_policy == "flee"
    assert preset.game.preset == preset.source_game.preset == "text"


def test_seed_lists_must_be_distinct(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace("seeds: 2", "seeds: [3, 3]"))
    assert (error.element, error.line) == ("seeds", 11)
    assert parse_experiment(VALID.replace("seeds: 2", "seeds: [7, 3]")).config.seed_values == (7, 3)


def test_a_source_file_given_as_an_experiment_says_so() -> None:
    with pytest.raises(ConfigError, match="source-task file") as caught:
        load_experiment(EXPERIMENT_DIR / "source_2v1.yaml")
    assert "source:" in (caught.value.hint or "")


def test_errors_in_an_inline_source_point_into_it(tmp_path: Path) -> None:
    inline = VALID.replace(
        f"source: {EXPERIMENT_DIR / 'source_2v1.yaml'}",
        "source:\n  task: 2v1\n  hunters: [hunter1, hunter2]\n  game: {preset: text, adjacensy: 4}",
    )
    error = error_of(tmp_path, inline)
    assert (error.file, error.element, error.line) == (
        str(tmp_path / "demo.yaml"),
        "source.game.adjacensy",
        5,
    )
    assert "did you mean 'adjacency'" in error.message
    good = load_experiment(write(tmp_path, inline.replace(", adjacensy: 4", ""))).config
    assert good.source_game.rules.prey_policy == "flee" and good.game.rules.prey_policy == "random"


def test_unknown_key_is_reported_before_the_missing_field_it_misspells():
    """A misspelled required key gives the near match, not "Field required" for the real key."""
    from pydantic import BaseModel, ConfigDict

    from kcf.config.rules import validate_model
    from kcf.errors import ConfigError

    class Target(BaseModel):
        model_config = ConfigDict(extra="forbid")
        task: str
        hunters: list[str]

    with pytest.raises(ConfigError) as info:
        validate_model(Target, {"tsk": "3v1", "hunters": ["hunter1"]}, file="x.yaml", prefix="target")
    assert str(info.value) == "x.yaml: target.tsk: unknown key; did you mean 'task'?"


def test_a_negative_source_position_is_refused_not_read_from_the_end(tmp_path: Path) -> None:
    # Python would read position -1 as the last hunter: a silent wrong transfer.
    error = error_of(tmp_path, VALID.replace("{target: 1, source: 0}", "{target: 1, source: -1}"))
    assert (error.element, error.line) == ("transfer.1.source", 8)
    assert "whole number >= 0, got -1" in error.message


def test_a_source_position_of_the_wrong_type_names_the_key_without_pydantic_internals(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace("{target: 1, source: 0}", "{target: 1, source: first}"))
    assert (error.element, error.line) == ("transfer.1.source", 8)
    assert "'first'" in error.message and "int" not in error.element


@pytest.mark.parametrize(
    ("seeds", "expected"),
    [("[1, -2]", "a seed must be a whole number >= 0, got -2 (item 1)"), ("twenty", "a number of seeds")],
)
def test_bad_seeds_say_what_is_wrong(tmp_path: Path, seeds: str, expected: str) -> None:
    error = error_of(tmp_path, VALID.replace("seeds: 2", f"seeds: {seeds}"))
    assert (error.element, error.line) == ("seeds", 11)  # not "seeds.int"
    assert expected in error.message


@pytest.mark.parametrize("line", ["episodes: true", "seeds: true", "window: true"])
def test_a_boolean_is_not_a_count(tmp_path: Path, line: str) -> None:
    key = line.split(":")[0]
    original = {"episodes": "episodes: 200", "seeds": "seeds: 2", "window": "window: 100"}[key]
    error = error_of(tmp_path, VALID.replace(original, line))
    assert error.element == key


def test_taus_of_one_target_hunter_must_sum_below_one_before_anything_runs(tmp_path: Path) -> None:
    # Two directions into target hunter 0 at the default τ 0.5: Σ τ = 1, eq. 8 is undefined.
    two = VALID.replace("  - {target: 1, source: 0}\n", "  - {target: 0, source: 0}\n")
    error = error_of(tmp_path, two)
    assert (error.element, error.line) == ("transfer.1", 8)
    assert "sum to 1" in error.message
    several = VALID.replace("{target: 0, source: 1}", "{target: 0, source: [0, 1], tau: 0.6}")
    assert error_of(tmp_path, several).element == "transfer.0"
    fine = VALID.replace("{target: 0, source: 1}", "{target: 0, source: [0, 1], tau: 0.3}")
    assert load_experiment(write(tmp_path, fine)).config.transfer[0].sources == (0, 1)


def test_a_source_that_is_not_a_mapping_is_a_clear_error(tmp_path: Path) -> None:
    write(tmp_path, "", "empty_source.yaml")
    empty = VALID.replace(str(EXPERIMENT_DIR / "source_2v1.yaml"), str(tmp_path / "empty_source.yaml"))
    error = error_of(tmp_path, empty)
    assert error.file == str(tmp_path / "empty_source.yaml") and "empty" in error.message
    number = error_of(tmp_path, VALID.replace(str(EXPERIMENT_DIR / "source_2v1.yaml"), "5"))
    assert number.element == "source" and "SourceConfig" not in number.message
    (tmp_path / "folder.yaml").mkdir()
    folder = VALID.replace(str(EXPERIMENT_DIR / "source_2v1.yaml"), str(tmp_path / "folder.yaml"))
    assert "directory" in error_of(tmp_path, folder).message


def test_an_empty_file_and_a_missing_ontology_folder_say_so(tmp_path: Path) -> None:
    assert "empty" in error_of(tmp_path, "").message
    error = error_of(tmp_path, VALID.replace(f"ontology: {ONTOLOGY_DIR}", "ontology: no/such/folder"))
    assert (error.element, error.line) == ("ontology", 16) and "no ontology folder" in error.message


def test_a_yaml_syntax_error_names_where_the_construct_started(tmp_path: Path) -> None:
    error = error_of(tmp_path, VALID.replace("seeds: 2", "seeds: [2"))
    assert error.line == 12 and "at line 11" in error.message


def test_a_sight_override_for_a_misspelled_agent_type_is_an_error_at_its_line(tmp_path: Path, kb) -> None:
    """``game.sight.huntr3`` would silently leave hunter 3 with the ontology's sight."""
    text = VALID.replace("  preset: calibrated\n", "  preset: calibrated\n  sight: {huntr3: {radius: 2}}\n")
    error = error_of(tmp_path, text, kb)
    assert error.element == "game.sight.huntr3" and error.line == 15
    assert "unknown agent type; did you mean 'hunter3'?" in error.message


SELECTING = "name: picks\nsource: {select: repository}\ntarget: {task: 2v1, hunters: [hunter1, hunter2]}\n"


def test_a_source_selected_from_the_repository_has_no_task_and_its_repo_is_relative_to_the_file(tmp_path):
    text = SELECTING.replace("{select: repository}", "{select: repository, repo: shared/knowledge}")
    loaded = load_experiment(write(tmp_path, text + "transfer: [{target: 1, tau: 0.2}]\n"))
    config = loaded.config
    assert config.selects and config.source.repo == str(tmp_path / "shared" / "knowledge")
    assert [(d.target, d.sources, d.tau) for d in config.transfer] == [(1, (), 0.2)]
    expected = {"name": "source", "select": "repository", "repo": config.source.repo}
    assert config.resolved_data()["source"] == expected
    url = SELECTING.replace("{select: repository}", "{select: repository, repo: 'http://127.0.0.1:8000'}")
    assert load_experiment(write(tmp_path, url)).config.source.repo == "http://127.0.0.1:8000"
    again = with_overrides(loaded, seeds=3, episodes=500)  # the command line's overrides keep the selection
    assert again.config.selects and again.config.transfer == config.transfer


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("select: repository", "select: repo"), "2: source.select: Input should be 'repository'"),
        (("select: repository", "selct: repository"), "2: source.selct: unknown key; did you mean 'select'?"),
        (("select: repository", "select: repository, task: 2v1"),
         "2: source.task: a source selected from the repository takes no task"),
        (("select: repository", "select: repository, episodes: 10"),
         "2: source.episodes: a source selected from the repository takes no episodes"),
        (("}\ntarget", "}\ntransfer: [{target: 0, source: 0}]\ntarget"),
         "3: transfer.0.source: a source selected from the repository has no positions"),
        (("}\ntarget", "}\ntransfer: [{target: 1}, {target: 1, tau: 0.1}]\ntarget"),
         "3: transfer.1: target 1 is given twice"),
        (("select: repository", "hunters: [hunter1]"), "2: source.task: Field required"),
        (("select: repository", "task: 2v1, hunters: [hunter1, hunter2], repo: x"),
         "2: source.repo: a repository is named only with `select: repository`"),
        (("select: repository}", "task: 2v1, hunters: [hunter1, hunter2]}\ntransfer: [{target: 0}]"),
         "3: transfer.0.source: Field required"),
    ],
)
def test_a_malformed_selected_source_names_its_key_and_line(tmp_path, change, message):
    with pytest.raises(ConfigError) as caught:
        load_experiment(write(tmp_path, SELECTING.replace(*change)))
    assert str(caught.value).startswith(f"{tmp_path / 'demo.yaml'}:{message}")
