"""``kcf simulate`` and ``kcf bench``, in-process through kcf.cli.main: saved tables load, bad options exit 2
without a traceback, the preset and its overrides, the bench figures."""

from __future__ import annotations

import pytest


@pytest.mark.slow  # a learning run
def test_kcf_simulate_command_saves_loadable_tables(tmp_path, capsys, kb):
    import json

    from kcf.cli import main
    from kcf.sim.qtable import load_q_table

    status = main(
        ["simulate", "--episodes", "30", "--preset", "calibrated", "--save", str(tmp_path), "--json"]
    )
    assert status == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["episodes"] == 30 and len(summary["saved"]) == 2
    table = load_q_table(
        tmp_path / "2v1_1_hunter2.npz", agent=kb.agent("hunter2"), task=kb.task("2v1"), grid_size=7
    )
    assert table.shape == (122500, 5) and table.any()



def test_kcf_simulate_unknown_agent_exits_2(capsys):
    from kcf.cli import main

    assert main(["simulate", "--hunters", "hunter1", "hunter7", "--episodes", "1"]) == 2
    assert "hunter7" in capsys.readouterr().err



@pytest.mark.slow  # the benchmark's scenarios and the pure-Python reference
def test_kcf_bench_json_reports_every_figure(monkeypatch, capsys):
    import json

    from kcf.cli import main
    from kcf.experiment import bench

    tiny = {"2v1": (20, 20), "2v1_transfer": (20, 20), "3v1": (2, 2), "3v1_transfer": (2, 2)}
    monkeypatch.setattr(bench, "BENCH_EPISODES", tiny)
    monkeypatch.setattr(bench, "REFERENCE_EPISODES", (2, 2))
    monkeypatch.setattr(bench, "LANE_EPISODES", {"2v1": (20, 20), "3v1": (2, 2)})
    monkeypatch.setattr(bench, "LANES", (1, 2))  # 8 lanes of 3v1 tables are 3 GiB
    assert main(["bench", "--quick", "--json", "--preset", "calibrated"]) == 0
    figures = json.loads(capsys.readouterr().out)
    for name in ("2v1", "3v1"):
        one, two = figures[f"{name}_k1"], figures[f"{name}_k2"]
        assert two["lanes"] == 2 and two["agent_steps"] > one["agent_steps"] > 0
        assert two["agent_steps_per_s"] > 0 and two["peak_rss_mib"] >= one["peak_rss_mib"] > 0
        assert two["speedup"] == two["agent_steps_per_s"] / figures[f"{name}_single"]["agent_steps_per_s"]
    for name in tiny:
        assert figures[name]["agent_steps_per_s"] > 0 and figures[name]["episodes"] == tiny[name][1]
    assert figures["ratio"] == figures["2v1"]["agent_steps_per_s"] / figures["reference_agent_steps_per_s"]
    assert figures["compile_s"] > 0 and 0 < figures["peak_rss_mib"] < 2048
    assert figures["game"]["adjacency"] == 4  # the calibrated preset
    # the plain-text table prints the same figures and says how the lane figures were measured
    monkeypatch.setattr(bench, "run_benchmark", lambda quick, game: figures)
    assert main(["bench", "--quick"]) == 0
    text = capsys.readouterr().out
    assert f"  ({figures['lanes_method']})" in text.splitlines()
    assert f"x{figures['3v1_k2']['speedup']:4.2f}" in text



@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--grid-size", "1"], "grid_size: Input should be greater than or equal to 2"),
        (["--grid-size", "100", "--preset", "text"], "grid_size: Input should be less than or equal to 64"),
        (["--preset", "fastest"], "invalid choice: 'fastest'"),
        (["--task", "3v1"], "task 3v1 has 3 hunters, got 2"),
    ],
)
def test_kcf_simulate_bad_options_exit_2_without_traceback(capsys, argv, message):
    from kcf.cli import main

    assert main(["simulate", "--episodes", "1", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err



def test_kcf_simulate_save_into_a_plain_file_exits_2(tmp_path, capsys):
    from kcf.cli import main

    (tmp_path / "notes.txt").write_text("x")
    assert main(["simulate", "--episodes", "1", "--save", str(tmp_path / "notes.txt")]) == 2
    assert "cannot write the Q-table" in capsys.readouterr().err



def test_kcf_simulate_grid_size_override_keeps_the_preset(capsys):
    import json

    from kcf.cli import main

    assert main(["simulate", "--episodes", "3", "--preset", "calibrated", "--grid-size", "5", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["game"]["grid_size"] == 5 and summary["game"]["adjacency"] == 4  # calibrated: 4



def test_kcf_simulate_text_output(capsys):
    from kcf.cli import main

    assert main(["simulate", "--episodes", "0"]) == 0
    assert "no episodes run" in capsys.readouterr().out
    assert main(["simulate", "--episodes", "3", "--preset", "calibrated", "--grid-size", "4"]) == 0
    out = capsys.readouterr().out
    assert "2v1 hunter1 hunter2: 3 episodes, seed 0" in out and "mean steps first 100: " in out
