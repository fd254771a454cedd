"""``kcf run``, ``kcf report`` and ``kcf reproduce``: transfer experiments from YAML, reports, the paper.

>>> parser = __import__("argparse").ArgumentParser()
>>> sub = parser.add_subparsers()
>>> register(sub)
>>> parser.parse_args(["run", "x.yaml", "--seeds", "3"]).seeds
3
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shlex
import signal
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from kcf.commands import add_cache_option, knowledge_cache
from kcf.commands.oitm import print_notes
from kcf.config.presets import PRESET_NAMES
from kcf.errors import ConfigError, ExitStatus
from kcf.paths import EXPERIMENT_DIR
from kcf.vocabulary import PAPER_ROWS

if TYPE_CHECKING:
    from kcf.experiment.rundir import RunDirectory

QUICK = {"seeds": 2, "episodes": 300, "source_episodes": 1000, "window": 50}


class RichProgress:
    """A rich progress bar: runs and episodes done, elapsed and remaining time (stderr)."""

    def __init__(self, enabled: bool = True) -> None:
        self.enabled = enabled
        self._progress: Any = None
        self._task: Any = None
        self._runs = 0
        self._total_runs = 0
        self._total_seeds = 0

    def __enter__(self) -> RichProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        if self._progress is not None:
            self._progress.stop()

    def start(self, total_runs: int, total_episodes: int, total_seeds: int, seeds_done: int) -> None:
        if not self.enabled or total_runs == 0:
            return
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._total_runs, self._total_seeds = total_runs, total_seeds
        self._progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(bar_width=24),
            MofNCompleteColumn(),
            TextColumn("episodes, [bold]{task.fields[seeds]}[/], [dim]{task.fields[runs]}"),
            TimeElapsedColumn(),
            TextColumn("elapsed,"),
            TimeRemainingColumn(),
            TextColumn("left"),
            console=Console(stderr=True),
        )
        self._progress.start()
        self._task = self._progress.add_task(
            "learning", total=total_episodes, runs=self._runs_text(), seeds=self._seeds_text(seeds_done)
        )

    def _runs_text(self) -> str:
        return f"runs {self._runs}/{self._total_runs}"

    def _seeds_text(self, seeds_done: int) -> str:
        return f"seeds {seeds_done}/{self._total_seeds}"

    def advance(self, label: str, episodes: int, seeds_done: int) -> None:
        if self._progress is None:
            return
        self._runs += 1
        seeds = self._seeds_text(seeds_done)
        self._progress.update(self._task, advance=episodes, runs=self._runs_text(), seeds=seeds)


def _positive(text: str) -> int:
    """An argparse type: a whole number >= 1 (its name is not what argparse shows the user)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def jobs_of(args: argparse.Namespace) -> int:
    """``--jobs``, or the cores this process may use now (its CPU affinity), at least 1."""
    if args.jobs:
        return int(args.jobs)
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not on Linux
        return os.cpu_count() or 1


def _add_execution(parser: argparse.ArgumentParser) -> None:
    """Options shared by ``run`` and ``reproduce``."""
    parser.add_argument("--seeds", type=_positive, help="number of seeds (overrides the file)")
    parser.add_argument("--episodes", type=_positive, help="target episodes per run (overrides the file)")
    parser.add_argument("--window", type=_positive, help="metric window w (overrides the file)")
    parser.add_argument(
        "--source-episodes", type=_positive, help="source-task episodes (default: the file's)"
    )
    parser.add_argument("--jobs", type=_positive, help="parallel runs (default: usable cores)")
    parser.add_argument(
        "--lanes", type=_positive, help="most runs a worker interleaves (default: 2, or 1 for small tables)"
    )
    parser.add_argument("--backend", choices=("local", "ray"), default="local", help="where runs execute")
    parser.add_argument("--address", help="Ray cluster address (default: a local instance on 127.0.0.1)")
    parser.add_argument(
        "--knowledge", type=Path, help="knowledge store (default: knowledge/ beside the runs)"
    )
    parser.add_argument(
        "--repo", metavar="PATH_OR_URL", help="knowledge repository: pull sources, publish every table"
    )
    parser.add_argument("--resume", action="store_true", help="continue an interrupted run in --out")
    parser.add_argument("--force", action="store_true", help="delete a previous run in --out and start over")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    add_cache_option(parser)


def register(subparsers: Any) -> None:
    """Add ``run``, ``report`` and ``reproduce`` to the ``kcf`` command."""
    run = subparsers.add_parser("run", help="run a transfer experiment from a YAML file")
    run.add_argument("file", type=Path, help="experiment file, e.g. experiments/heterogeneous.yaml")
    run.add_argument("--out", type=Path, help="run directory (default: runs/<experiment name>)")
    run.add_argument(
        "--dry-run", action="store_true", help="print the resolved plan and mapping tables, run nothing"
    )
    run.add_argument("--no-report", action="store_true", help="write curves and metrics but no report")
    _add_execution(run)
    run.set_defaults(handler=run_command)

    report = subparsers.add_parser("report", help="write report.md/.html and figures for run directories")
    report.add_argument("runs", nargs="+", type=Path, help="run directories (or a directory holding several)")
    report.add_argument(
        "--out", type=Path, help="where to write (default: the run dir or their common parent)"
    )
    report.set_defaults(handler=report_command)

    reproduce = subparsers.add_parser(
        "reproduce", help="run the paper's four conditions and compare with Table II"
    )
    reproduce.add_argument("--quick", action="store_true", help="a small budget (2 seeds, 300 episodes)")
    reproduce.add_argument(
        "--preset",
        choices=PRESET_NAMES,
        default="closest-levels",
        help="game rules: a preset of kcf.config.presets.GAME_PRESETS (default: closest-levels)",
    )
    reproduce.add_argument("--out", type=Path, help="root folder (default: runs/reproduce-<preset>[-quick])")
    _add_execution(reproduce)
    reproduce.set_defaults(handler=reproduce_command)


def _execute(
    loaded: list[Any], run_dirs: list[RunDirectory], args: argparse.Namespace, report: Callable[[], None],
    prepare: Callable[[list[Any]], list[Any]] = lambda plans: plans,
) -> list[Path] | None:  # fmt: skip
    """Run the experiments (their plans changed by ``prepare``), then ``report()``, holding the run
    directories' locks throughout; None when interrupted (Ctrl-C), after saying how to continue."""
    from kcf.experiment.budget import check_plans
    from kcf.experiment.plan import load_plans
    from kcf.experiment.rundir import locked
    from kcf.experiment.runner import run_experiments
    from kcf.experiment.selection import select_sources

    for run_dir in run_dirs:
        run_dir.check()  # before the ontologies are loaded: a refusal comes at once
    cache_dir = knowledge_cache(args)
    plans = prepare(load_plans(loaded, on_load=print_notes, cache_dir=cache_dir))
    check_plans(plans, backend=args.backend, jobs=jobs_of(args))  # before the lock creates the run directory
    run_paths = [run_dir.path for run_dir in run_dirs]
    repository = _open_repository(args.repo, plans, cache_dir) if getattr(args, "repo", None) else None
    try:
        plans = select_sources(plans, repository)  # nothing to select from: before the run directory exists
        with (
            RichProgress(enabled=not args.quiet and sys.stderr.isatty()) as progress,
            _terminate_as_interrupt(),
            locked(run_dirs),
        ):
            placement = {"knowledge_root": args.knowledge, "backend": args.backend, "jobs": jobs_of(args)}
            done = run_experiments(
                plans, run_dirs, **placement, address=args.address, resume=args.resume, force=args.force,
                progress=progress, repository=repository, lanes=args.lanes,
            )
            report()
            return done
    except KeyboardInterrupt:
        kept = sum(len(list((path / "seeds").glob("*.npz"))) for path in run_paths)
        where = run_paths[0] if len(run_paths) == 1 else run_paths[0].parent
        print(f"kcf {args.command}: interrupted; {kept} seed results are kept in {where}", file=sys.stderr)
        print(f"  hint: continue with `{resume_command(args, where)}`", file=sys.stderr)
        return None
    finally:
        if repository is not None:
            repository.close()


def _open_repository(location: str, plans: list[Any], cache_dir: Path | None) -> Any:
    """The knowledge repository of ``kcf run --repo``, on the ontologies of the first experiment."""
    from kcf.knowledge import Repository
    from kcf.knowledge.web import is_url
    from kcf.semantic.oitm import load_knowledge_base

    config = plans[0].config
    kb = load_knowledge_base(config.ontology, config.reasoner, cache_dir=cache_dir)
    if is_url(location):
        return Repository.open(location, kb=kb, token=os.environ.get("KCF_TOKEN") or None)
    return Repository.open(Path(location), kb=kb)


@contextlib.contextmanager
def _terminate_as_interrupt() -> Iterator[None]:
    """Handle SIGTERM (``kill``, a batch scheduler's stop) like Ctrl-C: the worker pool is shut down.

    Python's default for SIGTERM ends the main process at once and leaves the pool's workers hanging.
    """

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def resume_command(args: argparse.Namespace, out: Path) -> str:
    """The command line that continues an interrupted ``kcf run`` / ``kcf reproduce`` into ``out`` (a
    ``kcf sweep`` into its sweep folder, ``args.sweep_out``).

    >>> ns = argparse.Namespace(command="run", file=Path("e.yaml"), seeds=3, episodes=None, window=None,
    ...                         source_episodes=None, knowledge=None, quick=False)
    >>> resume_command(ns, Path("runs/e"))
    'kcf run e.yaml --out runs/e --seeds 3 --resume'
    """
    if args.command == "run":
        words = ["kcf", "run", str(args.file), "--out", str(out)]
    elif args.command == "sweep":
        words = ["kcf", "sweep", str(args.file), *args.overrides]
        words += [word for axis in args.multi for word in ("-m", axis)] + ["--out", str(args.sweep_out)]
    else:
        words = ["kcf", "reproduce", *(["--quick"] if args.quick else []), "--preset", args.preset]
        words += ["--out", str(out)]
    for option in ("seeds", "episodes", "source_episodes", "window", "knowledge", "repo"):
        if getattr(args, option, None) is not None:
            words += [f"--{option.replace('_', '-')}", str(getattr(args, option))]
    return shlex.join([*words, "--resume"])


def _overridden(path: Path, args: argparse.Namespace, **extra: Any) -> Any:
    from kcf.config.schema import load_experiment, with_overrides

    return with_overrides(
        load_experiment(path),
        seeds=args.seeds,
        episodes=args.episodes,
        source_episodes=args.source_episodes,
        window=args.window,
        **extra,
    )


def _check_options(args: argparse.Namespace) -> None:
    """Options that contradict each other (checked before anything is loaded)."""
    if args.resume and args.force:
        raise ConfigError("--resume and --force exclude each other", element="--resume")
    if args.address and args.backend != "ray":
        raise ConfigError(
            "--address is the address of a Ray cluster", element="--address", hint="add --backend ray"
        )


def run_command(args: argparse.Namespace) -> ExitStatus | int:
    """``kcf run FILE``: validate, plan, then learn (or with --dry-run, print the plan)."""
    from kcf.experiment.plan import format_plan, load_plans

    _check_options(args)
    loaded = _overridden(args.file, args)
    if args.dry_run:
        from kcf.experiment.budget import choose_lanes

        plan = load_plans([loaded], on_load=print_notes, cache_dir=knowledge_cache(args))[0]
        (choice,) = choose_lanes([plan], backend=args.backend, jobs=jobs_of(args), most=args.lanes)
        print(format_plan(plan))
        print(f"  lanes   {choice.lanes} runs interleaved per worker ({choice.reason})")
        return ExitStatus.OK
    from kcf.experiment.rundir import RunDirectory

    run_dir = RunDirectory(args.out or Path("runs") / loaded.config.name)
    started = time.perf_counter()

    def report() -> None:
        if not args.no_report:
            _write_report([run_dir.path], run_dir)

    done = _execute([loaded], [run_dir], args, report)
    if done is None:
        return ExitStatus.INTERRUPTED
    (path,) = done
    print(f"{loaded.config.name}: done in {time.perf_counter() - started:.1f} s; results in {path}")
    _print_metrics(path)
    return ExitStatus.OK


def _print_metrics(path: Path) -> None:
    import json

    metrics = json.loads((path / "metrics.json").read_text(encoding="utf-8"))
    for name, values in metrics.items():
        parts = [f"{key} {values[key]['mean']:.2f}" for key in ("JS", "RJS", "DCS", "RDCS")]
        print(f"  {name}: " + ", ".join(parts))


def _write_report(runs: list[Path], out: Path | RunDirectory | None, drawn: dict | None = None) -> list[Path]:
    """Load the run directories, then write their report (the runner never writes one). ``out`` is a folder,
    or a :class:`~kcf.experiment.rundir.RunDirectory`; a report that goes into a run directory is written
    under its lock and recorded in its manifest (so ``--force`` deletes it later). ``drawn``: the condition
    figures earlier reports of this command drew (copied, not drawn again)."""
    from kcf.experiment import RunDirectory, load_runs
    from kcf.results import write_report
    from kcf.results.report import default_report_dir

    loaded = load_runs(runs)
    target = out if isinstance(out, RunDirectory) else RunDirectory(out or default_report_dir(loaded))
    if not target.manifest.exists():
        return write_report(loaded, target.path, drawn=drawn)
    with target.lock():
        return write_report(loaded, target.path, on_write=target.record, drawn=drawn)


def report_command(args: argparse.Namespace) -> ExitStatus:
    """``kcf report RUN_DIR...``."""
    written = _write_report(args.runs, args.out)
    print(f"wrote {written[0]} and {written[1]} ({len(written) - 2} figures)")
    return ExitStatus.OK


def reproduce_command(args: argparse.Namespace) -> ExitStatus | int:
    """``kcf reproduce``: the four conditions of Table I sharing their source runs, then the report."""
    _check_options(args)
    if args.quick:
        args.seeds = args.seeds or QUICK["seeds"]
        args.episodes = args.episodes or QUICK["episodes"]
        args.source_episodes = args.source_episodes or QUICK["source_episodes"]
    if args.quick:
        args.window = args.window or QUICK["window"]
    extra = {"game_preset": args.preset}
    loaded = [_overridden(EXPERIMENT_DIR / f"{name}.yaml", args, **extra) for name in PAPER_ROWS]
    from kcf.experiment.rundir import RunDirectory

    root = args.out or Path("runs") / f"reproduce-{args.preset}{'-quick' if args.quick else ''}"
    run_dirs = [RunDirectory(root / item.config.name) for item in loaded]
    started = time.perf_counter()
    drawn: dict = {}  # each condition's figure, drawn for its own report, copied into the comparison

    def reports() -> None:
        for run_dir in run_dirs:
            _write_report([run_dir.path], run_dir, drawn)

    paths = _execute(loaded, run_dirs, args, reports)
    if paths is None:
        return ExitStatus.INTERRUPTED
    written = _write_report(paths, root, drawn)
    print(
        f"reproduce ({args.preset}{', quick' if args.quick else ''}): {time.perf_counter() - started:.1f} s; "
        f"report {written[0]}"
    )
    for path in paths:
        _print_metrics(path)
    return ExitStatus.OK
