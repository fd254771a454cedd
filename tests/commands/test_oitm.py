"""``kcf agents``, ``kcf resolve`` and ``kcf query``, run in-process through kcf.cli.main."""

from __future__ import annotations

import csv
import io
import json
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest
from rdflib import URIRef

from kcf.cli import main
from kcf.paths import ONTOLOGY_DIR

AGENTS = "https://w3id.org/kcf/agents#"
ACTIONS = "https://w3id.org/kcf/actions#"


@pytest.fixture(autouse=True, scope="module")
def user_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """The commands cache the closed ontologies in the user cache folder: a fresh one for this module."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg-cache")))
        yield


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    status = main(list(argv))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_agents_json_lists_actions_with_displacements_and_classes(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, "agents", "--json")
    assert status == 0
    agents = {agent["name"]: agent for agent in json.loads(out)}
    assert sorted(agents) == ["hunter1", "hunter2", "hunter3", "prey"]
    assert (agents["hunter1"]["role"], agents["prey"]["role"]) == ("hunter", "prey")
    assert (agents["hunter1"]["sight_metric"], agents["hunter1"]["sight_radius"]) == ("manhattan", 3)
    long_right = agents["hunter3"]["actions"][1]
    assert (long_right["index"], long_right["name"], long_right["dx"], long_right["dy"]) == (
        1,
        "hunter3_long_right",
        2,
        0,
    )
    assert long_right["classes"][0] == "MoveRight"
    assert agents["hunter2"]["actions"][0]["classes"][:3] == ["MoveFrontRight", "MoveFront", "MoveRight"]


def test_agents_table(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, "agents")
    assert status == 0
    assert "hunter3 (hunter; sight chebyshev <= 4)" in out and "hunter3_long_left" in out and "-2" in out


def test_resolve_prints_the_table_with_meeting_classes(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(
        capsys,
        "resolve",
        "--source",
        "hunter1",
        "--target",
        "hunter3",
        "--source-task",
        "2v1",
        "--target-task",
        "3v1",
    )
    assert status == 0
    lines = out.splitlines()
    long_right = next(line for line in lines if "hunter3_long_right" in line)
    assert "hunter1_right" in long_right and "MoveRight" in long_right and "3" in long_right
    third = next(line for line in lines if "s3v1_third_hunter" in line)
    assert "s2v1_second_hunter" in third and "CooperativeAgentCoordinates" in third
    assert "[[0, 1, 3], [0, 2, 3]]" in out and "warning" not in out


def test_resolve_json_has_the_compiled_arrays(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, "resolve", "--source", "hunter1", "--target", "hunter2", "--json")
    assert status == 0
    mapping = json.loads(out)
    assert (mapping["source_task"], mapping["target_task"], mapping["reasoner"]) == ("2v1", "2v1", "owlrl")
    assert mapping["action_sources"] == [[0, 2], [1, 2], [1, 3], [0, 3], [4, -1]]
    assert mapping["action_matches"][0]["sources"] == ["hunter1_front", "hunter1_right"]
    assert mapping["state_combos"] == [[0, 1, 2]] and mapping["warnings"] == []


def test_resolve_without_reasoning_warns(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(
        capsys, "resolve", "--source", "hunter1", "--target", "hunter2", "--reasoner", "none"
    )
    assert status == 0
    assert out.count("warning: hunter2 action hunter2_") == 4 and "no transfer" in out


def test_resolve_unknown_agent_lists_known_names(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run(capsys, "resolve", "--source", "hunter1", "--target", "hunter9")
    assert status == 2 and out == ""
    assert "unknown agent type 'hunter9'" in err and "hunter1, hunter2, hunter3, prey" in err
    assert "Traceback" not in err


def test_resolve_unknown_task(capsys: pytest.CaptureFixture[str]) -> None:
    status, _, err = run(
        capsys, "resolve", "--source", "hunter1", "--target", "hunter1", "--target-task", "9v9"
    )
    assert status == 2 and "unknown task '9v9'" in err and "2v1, 3v1" in err


@pytest.mark.slow  # reasons over an edited copy of the ontologies
def test_resolve_on_an_edited_copy(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    directory = tmp_path / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, directory)
    agents = directory / "agents.ttl"
    agents.write_text(agents.read_text().replace('kcf:agentName "hunter3"', 'kcf:agentName "scout"'))
    status, out, _ = run(
        capsys,
        "resolve",
        "--ontologies",
        str(directory),
        "--source",
        "hunter1",
        "--target",
        "scout",
        "--json",
    )
    assert status == 0 and json.loads(out)["target_agent"] == "scout"


def test_query_binds_names_curies_and_prints_csv(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(
        capsys,
        "query",
        "queries/action_mapping.rq",
        "--bind",
        "source=hunter2",
        "--bind",
        "targetAgent=agt:hunter3",
        "--csv",
    )
    assert status == 0
    table = list(csv.DictReader(io.StringIO(out)))
    pairs = {(row["targetAction"], row["sourceAction"]) for row in table}
    assert pairs == {
        ("act:hunter3_long_front", "act:hunter2_upper_right"),
        ("act:hunter3_long_front", "act:hunter2_upper_left"),
        ("act:hunter3_long_right", "act:hunter2_upper_right"),
        ("act:hunter3_long_right", "act:hunter2_lower_right"),
        ("act:hunter3_lower_right", "act:hunter2_lower_right"),
        ("act:hunter3_lower_left", "act:hunter2_lower_left"),
        ("act:hunter3_long_left", "act:hunter2_lower_left"),
        ("act:hunter3_long_left", "act:hunter2_upper_left"),
        ("act:hunter3_stop", "act:hunter2_stop"),
    }
    assert {row["meetClass"] for row in table if row["targetAction"] == "act:hunter3_lower_left"} == {
        "act:MoveBackLeft"
    }


def test_query_by_name_with_full_iri_and_json(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(
        capsys, "query", "agent_actions", "--bind", "agent=<https://w3id.org/kcf/agents#prey>", "--json"
    )
    assert status == 0
    solutions = json.loads(out)
    assert [row["actionIndex"] for row in solutions] == [0, 1, 2, 3, 4]
    assert solutions[2]["action"] == "https://w3id.org/kcf/actions#prey_right" and solutions[2]["dx"] == 1


def test_query_table_output(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, _ = run(capsys, "query", "task_slots", "--bind", "task=3v1")
    assert status == 0 and "4 solution(s)" in out and "st:s3v1_third_hunter" in out


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (
            ["query", "queries/action_mapping.rq", "--bind", "nothing=hunter1"],
            "the query has no variable ?nothing and none starts with it",
        ),
        (["query", "queries/action_mapping.rq", "--bind", "hunter1"], "NAME=VALUE"),
        (["query", "no_such_query"], "known: action_mapping"),
    ],
)
def test_query_usage_errors(capsys: pytest.CaptureFixture[str], argv: list[str], needle: str) -> None:
    status, _, err = run(capsys, *argv)
    assert status == 2 and needle in err and "Traceback" not in err


def test_query_syntax_error_names_file_and_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "mine.rq"
    path.write_text("SELECT ?agent\nWHERE {\n  ?agent kcf:agentName ?name .\n  FILTER (?name = \n}\n")
    status, _, err = run(capsys, "query", str(path))
    assert status == 2 and f"{path}:4:" in err  # the FILTER that starts on line 4 is never closed


def test_ontology_syntax_error_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    directory = tmp_path / "ontologies"
    shutil.copytree(ONTOLOGY_DIR, directory)
    (directory / "states.ttl").write_text("@prefix kcf: <https://w3id.org/kcf/core#> .\nkcf:a kcf:b \n")
    status, _, err = run(capsys, "agents", "--ontologies", str(directory))
    assert status == 2 and "states.ttl:" in err and "syntax error" in err


def test_query_quoted_value_binds_a_literal(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "named.rq"
    path.write_text("# agent types by name\nSELECT ?agent WHERE { ?agent kcf:agentName ?agentName }\n")
    status, out, _ = run(capsys, "query", str(path), "--bind", 'agentName="hunter2"', "--json")
    assert status == 0
    assert json.loads(out) == [{"agent": "https://w3id.org/kcf/agents#hunter2"}]
    # unquoted, hunter2 is the agent type's IRI, which is no agentName: nothing matches
    status, out, _ = run(capsys, "query", str(path), "--bind", "agentName=hunter2", "--json")
    assert status == 0 and json.loads(out) == []


def test_query_ask_prints_true_or_false(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    owns = tmp_path / "owns.rq"
    owns.write_text("# does the agent own the action?\nASK { ?agent kcf:hasAction ?action }\n")
    long_right = "--bind", "action=act:hunter3_long_right"
    assert run(capsys, "query", str(owns), "--bind", "agent=hunter3", *long_right)[:2] == (0, "true\n")
    assert run(capsys, "query", str(owns), "--bind", "agent=hunter1", *long_right)[:2] == (0, "false\n")
    status, out, _ = run(capsys, "query", str(owns), "--bind", "agent=hunter1", *long_right, "--json")
    assert status == 0 and json.loads(out) == {"ask": False}


def test_query_construct_prints_the_graph(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from rdflib import Graph, Literal, URIRef

    names = tmp_path / "names.rq"
    names.write_text("CONSTRUCT { ?agent rdfs:label ?name } WHERE { ?agent kcf:agentName ?name }\n")
    status, out, err = run(capsys, "query", str(names))
    assert status == 0 and err == ""
    graph = Graph().parse(data=out, format="turtle")
    label = URIRef("http://www.w3.org/2000/01/rdf-schema#label")
    assert set(graph) == {
        (URIRef(f"https://w3id.org/kcf/agents#{name}"), label, Literal(name))
        for name in ("hunter1", "hunter2", "hunter3", "prey")
    }
    status, out, _ = run(capsys, "query", str(names), "--csv")
    assert status == 0 and "agt:prey,rdfs:label,prey" in out.splitlines()


def test_query_binding_one_variable_twice_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run(
        capsys,
        "query",
        "action_mapping",
        "--bind",
        "source=hunter2",
        "--bind",
        "target=hunter3",
        "--bind",
        "targetAgent=hunter1",
    )
    assert status == 2 and out == ""
    assert "?targetAgent is already bound to agt:hunter3" in err and "Traceback" not in err


def test_rows_refuses_a_query_that_is_not_select(tmp_path: Path) -> None:
    from rdflib import Graph

    from kcf.errors import QueryError
    from kcf.semantic.sparql import rows

    ask = tmp_path / "ask.rq"
    ask.write_text("ASK { ?s ?p ?o }\n")
    with pytest.raises(QueryError, match="expected a SELECT query, not ASK"):
        rows(Graph(), ask)


def test_output_to_a_closed_pipe_ends_quietly(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """`kcf agents | head -1`: the reader leaves early; no traceback, exit 0."""

    class ClosedPipe(io.StringIO):
        def write(self, text: str) -> int:
            raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr("sys.stdout", ClosedPipe())
    assert main(["agents", "--json"]) == 0


def test_binding_an_optional_variable_restricts_the_solutions(capsys: pytest.CaptureFixture[str]) -> None:
    """agent_types.rq reads ?agentName and ?sightRadius in OPTIONALs: a binding must still select, not just
    print the bound value on every agent's row."""
    status, out, _ = run(capsys, "query", "agent_types", "--bind", 'agentName="hunter1"', "--csv")
    assert status == 0
    assert [row["agent"] for row in csv.DictReader(io.StringIO(out))] == ["agt:hunter1"]
    # sight radius 4: hunter 3 and the prey, who sees like hunter 3; 4 matches "4"^^xsd:nonNegativeInteger
    status, out, _ = run(capsys, "query", "agent_types", "--bind", "sightRadius=4", "--csv")
    assert status == 0
    assert [row["agent"] for row in csv.DictReader(io.StringIO(out))] == ["agt:hunter3", "agt:prey"]
    # eq. 11: the prey's action 1 is "back", (0, -1)
    status, out, _ = run(
        capsys, "query", "agent_actions", "--bind", "agent=prey", "--bind", "actionIndex=1", "--json"
    )
    assert status == 0
    assert [(row["action"], row["dx"], row["dy"]) for row in json.loads(out)] == [
        ("https://w3id.org/kcf/actions#prey_back", 0, -1)
    ]


def test_binding_an_optional_variable_the_query_does_not_select(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "hunters.rq"
    path.write_text(
        "SELECT ?agent WHERE { ?agent a kcf:HunterType OPTIONAL { ?agent kcf:sightRadius ?radius } }\n"
    )
    status, out, err = run(capsys, "query", str(path), "--bind", "radius=3")
    assert status == 2 and out == ""
    assert "?radius is bound only inside OPTIONAL" in err and "Traceback" not in err


def test_a_misspelt_agent_gets_a_note_when_nothing_matches(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run(capsys, "query", "agent_actions", "--bind", "agent=huntr1", "--csv")
    assert status == 0 and out == "agent,action,label,actionIndex,dx,dy\n"
    assert "'huntr1' is no agent type (hunter1, hunter2, hunter3, prey) or task (2v1, 3v1)" in err
    assert "did you mean hunter1" in err


def test_an_iri_that_occurs_nowhere_is_a_warning_with_near_iris(capsys: pytest.CaptureFixture[str]) -> None:
    status, out, err = run(capsys, "query", "agent_actions", "--bind", "agent=agt:huntr1", "--csv")
    assert status == 0 and out == "agent,action,label,actionIndex,dx,dy\n"
    assert "--bind agent=agt:huntr1: this IRI occurs nowhere in the ontologies" in err
    assert "did you mean agt:hunter1" in err
    status, _, err = run(capsys, "query", "agent_actions", "--bind", "agent=agt:hunter1", "--csv")
    assert status == 0 and "occurs nowhere" not in err


def test_an_invalid_iri_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    status, _, err = run(capsys, "query", "agent_actions", "--bind", "agent=<not an iri>")
    assert status == 2 and "<not an iri> is not an absolute IRI" in err


def test_the_agents_of_the_mapping_query_go_in_as_initial_bindings(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """?sourceAgent and ?targetAgent are bound by every solution (sub-queries, both UNION branches): they are
    substituted before evaluation (fast); ?sourceAction, set by a BIND in one branch, filters the answer."""
    from kcf.semantic.bindings import plan_bindings
    from kcf.semantic.sparql import load_query

    query = load_query("action_mapping")
    agents = {"sourceAgent": URIRef(AGENTS + "hunter2"), "targetAgent": URIRef(AGENTS + "hunter3")}
    plan = plan_bindings(query, {**agents, "sourceAction": URIRef(ACTIONS + "hunter2_lower_right")})
    assert plan.initial == agents and list(plan.filters) == ["sourceAction"]
    status, out, _ = run(
        capsys,
        "query",
        "action_mapping",
        "--bind",
        "source=hunter2",
        "--bind",
        "target=hunter3",
        "--bind",
        "sourceAction=act:hunter2_lower_right",
        "--csv",
    )
    assert status == 0
    # hunter 2's lower right feeds hunter 3's long right (at MoveRight) and lower right (MoveBackRight)
    assert {(row["targetAction"], row["meetClass"]) for row in csv.DictReader(io.StringIO(out))} == {
        ("act:hunter3_long_right", "act:MoveRight"),
        ("act:hunter3_lower_right", "act:MoveBackRight"),
    }


def test_query_table_shows_brackets_as_data(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "brackets.rq"
    path.write_text('SELECT ?label WHERE { BIND ("[bold]front[/bold] [1 cell]" AS ?label) }\n')
    status, out, _ = run(capsys, "query", str(path))
    assert status == 0 and "[bold]front[/bold] [1 cell]" in out


def test_a_query_path_in_another_folder_is_never_swapped_for_a_shipped_query(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A typo in a path to one's own agent_types.rq must not silently run the shipped agent_types.rq."""
    status, out, err = run(capsys, "query", str(tmp_path / "mine" / "agent_types.rq"))
    assert status == 2 and out == "" and "no such query file" in err
    # `kcf query queries/NAME.rq` (the documented form) works from any folder
    monkeypatch.chdir(tmp_path)
    status, out, _ = run(capsys, "query", "queries/agent_types.rq", "--bind", "agent=prey", "--csv")
    assert status == 0 and out.splitlines()[1].startswith("agt:prey,prey,")
