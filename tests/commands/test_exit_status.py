"""Every exit status of ``kcf`` is an ExitStatus, every command is registered, ``python -m kcf`` works."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from kcf.cli import build_parser, main
from kcf.commands.sweep import sweep_command
from kcf.errors import ExitStatus

PACKAGE = Path(__file__).resolve().parents[2] / "kcf"
COMMANDS = {"agents", "resolve", "query", "simulate", "bench", "run", "report", "reproduce", "validate",
            "roundtrip", "knowledge", "serve", "cocreate", "diff", "docs", "explain", "sweep", "evaluate"}


def test_every_command_is_registered():
    parser = build_parser()
    (sub,) = [action for action in parser._actions if action.dest == "command"]
    assert set(sub.choices) == COMMANDS


def test_no_handler_returns_a_bare_number():
    # A status is always an ExitStatus member: a literal number in a return or sys.exit is a code outside it.
    bare = []
    for path in [PACKAGE / "cli.py", *sorted((PACKAGE / "commands").glob("*.py"))]:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            value = node.value if isinstance(node, ast.Return) else None
            if isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "exit" and node.args:
                value = node.args[0]
            if isinstance(value, ast.Constant) and isinstance(value.value, int):
                bare.append(f"{path.name}:{node.lineno}")
    assert not bare, bare


def test_usage_errors_and_help_map_to_members(capsys):
    assert main(["--help"]) == ExitStatus.OK
    assert main(["no-such-command"]) == ExitStatus.ERROR
    assert main([]) == ExitStatus.ERROR
    capsys.readouterr()


def test_interrupt_is_status_130(monkeypatch, capsys):
    from kcf.commands import experiment

    def interrupted(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(experiment, "_write_report", interrupted)  # what report_command calls when it runs
    assert main(["report", "somewhere"]) == ExitStatus.INTERRUPTED == 130
    assert "interrupted" in capsys.readouterr().err


@pytest.mark.slow  # a Python subprocess
def test_python_dash_m_kcf_is_the_command():
    command = [sys.executable, "-m", "kcf", "--version"]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    assert done.returncode == 0 and done.stdout.strip().startswith("kcf ")
    assert (PACKAGE / "py.typed").is_file()


def test_one_parser_serves_every_call_and_no_call_sees_anothers_lists():
    """main() builds the parser once a process; a handler that changes a list option's value (a default
    list is the parser's own object) changes nothing for the next call."""
    import kcf.cli

    seen = []

    def handler(args):
        seen.append(list(args.multi))
        args.multi.append("learning.alpha=0.1")  # a handler may change what it was given
        return ExitStatus.OK

    parser = kcf.cli.shared_parser()
    assert kcf.cli.shared_parser() is parser
    (sub,) = [action for action in parser._actions if action.dest == "command"]
    sub.choices["sweep"].set_defaults(handler=handler)
    try:
        assert main(["sweep", "x.yaml"]) == main(["sweep", "x.yaml"]) == ExitStatus.OK
    finally:
        sub.choices["sweep"].set_defaults(handler=sweep_command)
    assert seen == [[], []]  # the second call saw no value left by the first


def test_the_default_jobs_are_the_cores_usable_when_the_command_runs(monkeypatch):
    import argparse
    import os

    from kcf.commands.experiment import jobs_of

    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 2})  # set after the parser was built
    assert jobs_of(argparse.Namespace(jobs=None)) == 3 and jobs_of(argparse.Namespace(jobs=5)) == 5
