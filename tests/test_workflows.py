"""The shipped GitHub workflows (.github/workflows/*.yml), checked here since they are not run on GitHub.

Each workflow is parsed as YAML and every ``run:`` step is split into its commands, as the runner's bash
would split it: a ``kcf`` command line must be accepted by kcf's own argument parser (the subcommand, every
option and its choices), ``pip install -e .[EXTRA]`` must name extras pyproject.toml declares, ``apt-get
install`` only the Debian packages scripts/setup.sh installs, a script must exist in the repository, a file a
step reads (``--body-file``, an uploaded artifact) must be written by an earlier step, and a ``paths:``
filter must match files of the repository. Any other command must be one of the runner image's tools named in
:data:`RUNNER_TOOLS`. When ``actionlint`` is on the PATH, it checks the workflows' syntax and expressions too.
"""

from __future__ import annotations

import contextlib
import io
import re
import shlex
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from kcf.cli import build_parser
from kcf.paths import PROJECT_ROOT

if sys.version_info >= (3, 11):
    import tomllib
else:  # pytest brings tomli on Python 3.10
    import tomli as tomllib

WORKFLOW_DIR = PROJECT_ROOT / ".github" / "workflows"
WORKFLOWS = sorted([*WORKFLOW_DIR.glob("*.yml"), *WORKFLOW_DIR.glob("*.yaml")])

#: Commands the runner image (ubuntu-latest) has and this repository does not ship: shell builtins, coreutils,
#: the GitHub CLI. ``sudo``, ``apt-get`` and ``pip`` are checked further (see :func:`command_problems`).
RUNNER_TOOLS = {"set", "cat", "test", "echo", "gh", "true", "false"}
OPERATORS = {"&&", "||", "|", ";", "&"}
REDIRECTIONS = {">", ">>", "<", "2>", "&>"}
RUNNER_PREFIXES = ("GITHUB_", "RUNNER_")
ASSIGNMENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*=")
#: Options whose value is a file or folder the command writes.
WRITES = {"--out", "--output"}
#: Options whose value is a file the command reads.
READS = {"--body-file"}


def steps_of(workflow: dict[str, Any]) -> Iterator[tuple[str, dict[str, Any]]]:
    """(job name, step) of every step of every job."""
    for job_name, job in (workflow.get("jobs") or {}).items():
        for step in job.get("steps") or []:
            yield job_name, step


def commands_of(script: str) -> Iterator[list[str]]:
    """The simple commands of a ``run:`` script, words unquoted, ``$NAME`` left as written; a redirection
    stays in the command as two words (``>``, the file)."""
    for line in script.replace("\\\n", " ").splitlines():
        lexer = shlex.shlex(line, posix=True, punctuation_chars="&|;<>")
        lexer.whitespace_split = True
        lexer.commenters = "#"
        command: list[str] = []
        for word in lexer:
            if word in OPERATORS:
                if command:
                    yield command
                command = []
            else:
                command.append(word)
        if command:
            yield command


def kcf_problem(argv: list[str]) -> str | None:
    """Why kcf's parser refuses ``argv`` (its usage error), or None."""
    errors = io.StringIO()
    try:
        with contextlib.redirect_stderr(errors), contextlib.redirect_stdout(io.StringIO()):
            args = build_parser().parse_args(argv)
    except SystemExit:
        return errors.getvalue().strip().splitlines()[-1]
    return None if getattr(args, "handler", None) else "no kcf subcommand"


def pip_problem(words: list[str], extras: set[str]) -> str | None:
    """``pip install -e .`` / ``-e ".[a,b]"``: the project itself, with extras pyproject.toml declares."""
    if words[:1] != ["install"]:
        return f"pip {' '.join(words)}: only pip install is expected"
    for spec in (word for word in words[1:] if not word.startswith("-")):
        match = re.fullmatch(r"\.(?:\[([\w,-]+)\])?", spec)
        if match is None:
            return f"pip install {spec}: not this project (install what it needs through pyproject.toml)"
        unknown = set((match.group(1) or "").split(",")) - extras - {""}
        if unknown:
            return f"pip install {spec}: pyproject.toml has no extra {', '.join(sorted(unknown))}"
    return None


def apt_problem(words: list[str], setup_script: str) -> str | None:
    """``apt-get update`` / ``apt-get install PKG...``: only the packages scripts/setup.sh installs."""
    if words[:1] == ["update"]:
        return None
    if words[:1] != ["install"]:
        return f"apt-get {' '.join(words)}: only update and install are expected"
    listed = set(re.findall(r"[\w.+-]+", setup_script))
    missing = [word for word in words[1:] if not word.startswith("-") and word not in listed]
    return f"apt-get install {', '.join(missing)}: not in scripts/setup.sh" if missing else None


def command_problems(command: list[str], root: Path) -> list[str]:
    """What in one command line does not exist in the repository at ``root`` (empty: nothing)."""
    words = [
        word
        for i, word in enumerate(command)
        if word not in REDIRECTIONS and (i == 0 or command[i - 1] not in REDIRECTIONS)
    ]
    while words and (words[0] == "sudo" or ASSIGNMENT.match(words[0])):  # `status=$?`, `sudo apt-get`
        words = words[1:]
    if not words:
        return []
    name, rest = words[0], words[1:]
    pyproject = tomllib.loads((root / "pyproject.toml").read_text(encoding="utf-8"))
    problem: str | None = None
    if name == "kcf":
        problem = kcf_problem(rest)
    elif name == "pip":
        problem = pip_problem(rest, set(pyproject["project"].get("optional-dependencies", {})))
    elif name == "apt-get":
        problem = apt_problem(rest, (root / "scripts" / "setup.sh").read_text(encoding="utf-8"))
    elif name in ("python", "python3", "bash", "sh"):
        script = next((word for word in rest if not word.startswith("-")), None)
        if script is not None and not (root / script).is_file():
            problem = f"{name} {script}: no such file in the repository"
    elif "/" in name:
        problem = None if (root / name).is_file() else f"{name}: no such script in the repository"
    elif name not in RUNNER_TOOLS:
        problem = f"{name}: neither this repository's nor a runner tool named in RUNNER_TOOLS"
    return [f"`{' '.join(command)}`: {problem}"] if problem else []


def written_and_read(command: list[str]) -> tuple[set[str], set[str]]:
    """The files a command writes (``--out``, ``--output``, ``> FILE``) and reads (``--body-file``)."""
    written, read = set(), set()
    for before, word in zip(command, command[1:], strict=False):
        if before in WRITES or before in (">", ">>"):
            written.add(word)
        if before in READS:
            read.add(word)
    return written, read


def undefined_variables(script: str, *envs: dict[str, Any] | None) -> list[str]:
    """The ``$NAME`` of ``script`` that neither an ``env:`` of the step, job or workflow, nor the script
    itself (``NAME=...``), nor the runner (``GITHUB_*``, ``RUNNER_*``, ``HOME``, ``PATH``) defines."""
    defined = {name for env in envs for name in (env or {})} | {"HOME", "PATH"}
    defined |= set(re.findall(r"(?m)(?:^|[;&|]\s*)([A-Za-z_]\w*)=", script))
    used = re.findall(r"\$\{?([A-Za-z_]\w*)", script)
    return sorted({name for name in used if name not in defined and not name.startswith(RUNNER_PREFIXES)})


def workflow_problems(workflow: dict[str, Any], root: Path) -> list[str]:
    """Every problem :func:`command_problems` finds in the workflow's steps, every variable a step uses and
    nothing defines, every file a step reads or uploads that no earlier step writes, and every ``paths:``
    filter matching no file of ``root``."""
    problems: list[str] = []
    written: set[str] = set()
    for job_name, step in steps_of(workflow):
        where = f"job {job_name}, step {step.get('name') or step.get('uses')}"
        script = str(step.get("run", ""))
        envs = (step.get("env"), workflow["jobs"][job_name].get("env"), workflow.get("env"))
        problems += [f"{where}: ${name} is not defined" for name in undefined_variables(script, *envs)]
        for command in commands_of(script):
            problems += [f"{where}: {problem}" for problem in command_problems(command, root)]
            wrote, read = written_and_read(command)
            problems += [f"{where}: reads {path}, which no earlier step writes" for path in read - written]
            written |= wrote
        uploaded = (
            (step.get("with") or {}).get("path") if "upload-artifact" in str(step.get("uses")) else None
        )
        if uploaded is not None and uploaded not in written:
            problems.append(f"{where}: uploads {uploaded}, which no earlier step writes")
    triggers = workflow.get("on", workflow.get(True)) or {}  # YAML 1.1 reads the key `on` as True
    for event, settings in triggers.items() if isinstance(triggers, dict) else []:
        for pattern in (settings or {}).get("paths", []):
            if not any(root.glob(pattern)):
                problems.append(f"on.{event}.paths: {pattern} matches no file of the repository")
    return problems


def load(path: Path) -> dict[str, Any]:
    return yaml.safe_load(path.read_text(encoding="utf-8"))


def test_the_workflows_are_there() -> None:
    assert [path.name for path in WORKFLOWS] == ["ontologies.yml", "ontology-diff.yml"]


@pytest.mark.parametrize("path", WORKFLOWS, ids=lambda path: path.name)
def test_every_run_step_calls_what_the_repository_has(path: Path) -> None:
    workflow = load(path)
    assert list(steps_of(workflow)), "a workflow without steps"
    assert workflow_problems(workflow, PROJECT_ROOT) == []


@pytest.mark.parametrize("path", WORKFLOWS, ids=lambda path: path.name)
def test_the_python_version_is_one_kcf_supports(path: Path) -> None:
    from packaging.specifiers import SpecifierSet

    pyproject = tomllib.loads((PROJECT_ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    supported = SpecifierSet(pyproject["project"]["requires-python"])
    versions = [
        str(step["with"]["python-version"])
        for _, step in steps_of(load(path))
        if "setup-python" in str(step.get("uses"))
    ]
    assert versions and all(version in supported for version in versions)


def test_the_check_finds_what_does_not_exist() -> None:
    """The checker itself: each fault a workflow edit could bring is reported, naming the step."""
    workflow = yaml.safe_load(
        """
on:
  pull_request:
    paths: ["ontologies/**", "no-such-folder/**"]
jobs:
  ci:
    steps:
      - name: a
        run: |
          kcf validate --formt github
          kcf validate --format html
          kcf frobnicate
          pip install -e ".[docs,nosuchextra]"
          sudo apt-get install -y libowlapi-java nosuchpackage
          bash scripts/no-such-script.sh
          make all
          echo "$UNDEFINED"
      - name: b
        run: gh pr comment 1 --body-file missing.md || kcf diff OLD NEW > written.md
      - uses: actions/upload-artifact@v4
        with: {path: site}
"""
    )
    problems = workflow_problems(workflow, PROJECT_ROOT)
    expected = [
        "$UNDEFINED is not defined",
        "--formt",
        "invalid choice: 'html'",
        "invalid choice: 'frobnicate'",
        "no extra nosuchextra",
        "nosuchpackage: not in scripts/setup.sh",
        "scripts/no-such-script.sh: no such file",
        "make: neither",
        "reads missing.md",
        "uploads site",
        "no-such-folder/** matches no file",
    ]
    assert len(problems) == len(expected), problems
    for problem, text in zip(problems, expected, strict=True):
        assert text in problem, (problem, text)
    assert problems[1].startswith("job ci, step a: `kcf validate --formt github`")


@pytest.mark.slow  # a subprocess
@pytest.mark.skipif(shutil.which("actionlint") is None, reason="actionlint is not installed")
def test_actionlint_finds_nothing() -> None:
    result = subprocess.run(
        ["actionlint", "-no-color", *map(str, WORKFLOWS)], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_the_diff_workflow_posts_the_markdown_diff_on_pull_requests_touching_ontologies() -> None:
    """Issue 9 §4: on a pull request that touches ontologies/, `kcf diff --git BASE..HEAD --format markdown`
    is written to a file that the next step posts as the pull request's comment."""
    workflow = load(WORKFLOW_DIR / "ontology-diff.yml")
    triggers = workflow.get("on", workflow.get(True))
    assert list(triggers) == ["pull_request"] and triggers["pull_request"]["paths"] == ["ontologies/**"]
    commands = [
        (step, command) for _, step in steps_of(workflow) for command in commands_of(str(step.get("run", "")))
    ]
    (diff_step, diff), *_ = [(step, command) for step, command in commands if command[:2] == ["kcf", "diff"]]
    assert diff[diff.index("--format") + 1] == "markdown" and diff[diff.index("--git") + 1] == "$BASE..HEAD"
    assert "base.sha" in diff_step["env"]["BASE"]
    body = diff[diff.index(">") + 1]
    posts = [command for _, command in commands if command[:3] == ["gh", "pr", "comment"]]
    assert posts and all(command[command.index("--body-file") + 1] == body for command in posts)
    assert workflow["permissions"]["pull-requests"] == "write"
