"""``kcf sweep``: an experiment run at every combination of override values (:mod:`kcf.experiment.sweep`).

>>> parser = __import__("argparse").ArgumentParser()
>>> sub = parser.add_subparsers()
>>> register(sub)
>>> args = parser.parse_args(["sweep", "x.yaml", "episodes=300", "-m", "learning.tau=0.1,0.9"])
>>> args.multi, args.overrides
(['learning.tau=0.1,0.9'], ['episodes=300'])
"""

from __future__ import annotations

import argparse
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from kcf.commands.experiment import _add_execution, _check_options, _execute
from kcf.errors import ConfigError, ExitStatus


def _subcommand(subparsers: Any, name: str, summary: str, what: str) -> argparse.ArgumentParser:
    """A parser taking an experiment file, ``key=value`` overrides for every ``what`` and ``--out``."""
    parser = subparsers.add_parser(name, help=summary)
    parser.add_argument("file", type=Path, help="experiment file, e.g. experiments/self_transfer.yaml")
    parser.add_argument(
        "overrides", nargs="*", metavar="key=value", help=f"one value for every {what} (learning.alpha=0.2)"
    )
    parser.add_argument("--out", type=Path, help=f"output folder (default: runs/{name}-<experiment name>)")
    parser.add_argument("--dry-run", action="store_true", help=f"check and list every {what}, run nothing")
    return parser


def register(subparsers: Any) -> None:
    """Add ``sweep`` and ``evaluate`` to the ``kcf`` command."""
    summary = "run an experiment at every combination of override values (Hydra-style)"
    sweep = _subcommand(subparsers, "sweep", summary, "point")
    sweep.add_argument(
        "-m", "--multi", action="append", default=[], metavar="key=v1,v2",
        help="a swept key: several values (comma-separated) or range(a,b,step); repeat for a product",
    )  # fmt: skip
    _add_execution(sweep)
    sweep.set_defaults(handler=sweep_command)
    summary = "rank ontology designs by the transfer an experiment gets from each"
    evaluate = _subcommand(subparsers, "evaluate", summary, "variant")
    evaluate.add_argument(
        "--ontology", action="append", type=Path, default=[], metavar="FOLDER",
        help="an ontology folder (repeat; two or more variants in all, with --git)",
    )  # fmt: skip
    evaluate.add_argument(
        "--git", action="append", default=[], metavar="REV",
        help="the ontology folder (--path) at a git revision of the working directory's repository (repeat)",
    )  # fmt: skip
    evaluate.add_argument(
        "--path", type=Path, default=Path("ontologies"), help="the ontology folder in the repository (--git)"
    )
    evaluate.add_argument(
        "--data-mapping", action="store_true",
        help="one more variant: the first folder with its action mappings found from learned values (MASTER)",
    )  # fmt: skip
    evaluate.add_argument(
        "--data-episodes", type=int, metavar="N",
        help="episodes of the target's short run that --data-mapping compares (default: a tenth of episodes)",
    )  # fmt: skip
    _add_execution(evaluate)
    evaluate.set_defaults(handler=evaluate_command, multi=[])


def _run_points(
    points: list[Any], out: Path, args: argparse.Namespace, prepare: Any = lambda plans: plans
) -> list[Path] | None:
    """Run every point in one go with the runner of ``kcf run``: their jobs together over ``--jobs`` or
    ``--backend ray``, each source learned once (into ``OUT/knowledge``) for every point that uses it; None
    when interrupted (after saying how to continue)."""
    from kcf.config.schema import with_overrides
    from kcf.experiment.rundir import RunDirectory

    loaded = [
        with_overrides(
            point.loaded, seeds=args.seeds, episodes=args.episodes,
            source_episodes=args.source_episodes, window=args.window,
        )  # fmt: skip
        for point in points
    ]
    run_dirs = [RunDirectory(out / point.label) for point in points]
    print(f"{len(points)} points into {out}", file=sys.stderr)
    options = {**vars(args), "knowledge": args.knowledge or out / "knowledge", "sweep_out": out}
    return _execute(loaded, run_dirs, argparse.Namespace(**options), lambda: None, prepare)


def sweep_command(args: argparse.Namespace) -> ExitStatus | int:
    """``kcf sweep FILE [key=value ...] -m key=v1,v2 ...``: every point's run, then the sweep's table
    (``points.csv``, ``sweep.md``) and one sensitivity figure per swept key."""
    from kcf.experiment.sweep import sweep_points

    _check_options(args)
    points = sweep_points(args.file, args.overrides, args.multi)  # every point checked before any runs
    name = points[0].loaded.config.name
    out = args.out or Path("runs") / f"sweep-{name}"
    if args.dry_run:
        print(f"sweep of {name}: {len(points)} points into {out}")
        for point in points:
            print(f"  {point.label}")
        return ExitStatus.OK
    started = time.perf_counter()
    paths = _run_points(points, out, args)
    if paths is None:
        return ExitStatus.INTERRUPTED
    written = write_sweep(name, points, paths, out)
    print(f"sweep of {name}: {len(points)} points in {time.perf_counter() - started:.1f} s; table {written}")
    return ExitStatus.OK


def evaluate_command(args: argparse.Namespace) -> ExitStatus | int:
    """``kcf evaluate FILE --ontology A --ontology B ... [--data-mapping]``: the experiment on every folder
    (and with the data-found mapping), then ``evaluate.md`` and ``evaluate.html`` (ranking and the mapping
    entries that differ) and ``points.csv``; ``--git REV`` adds the ontology folder at a revision."""
    from kcf.experiment import evaluate as ev

    _check_options(args)
    if args.data_episodes is not None and args.data_episodes < 1:
        raise ConfigError("give a whole number of episodes >= 1", element="--data-episodes")
    with tempfile.TemporaryDirectory(prefix="kcf-evaluate-") as scratch:
        folders = [*args.ontology, *(_revision_folder(rev, args.path, Path(scratch)) for rev in args.git)]
        points = ev.variant_points(args.file, folders, args.overrides)
        if args.git and not args.dry_run:  # the revisions' folders kept beside the runs, for --resume
            out = args.out or Path("runs") / f"evaluate-{points[0].loaded.config.name}"
            folders = [*args.ontology, *(_revision_folder(rev, args.path, out) for rev in args.git)]
            points = ev.variant_points(args.file, folders, args.overrides)
        return _evaluate(points, args)


def _revision_folder(revision: str, path: Path, out: Path) -> Path:
    """The ontology folder at ``revision``, written anew into ``OUT/revisions/git-REV`` (its name the
    variant's: characters other than letters, digits, ``.``, ``_`` and ``-`` become ``_``)."""
    from kcf.validate.diff import git_folder

    target = out / "revisions" / ("git-" + re.sub(r"[^A-Za-z0-9._-]", "_", revision))
    shutil.rmtree(target, ignore_errors=True)  # kcf wrote it: a --resume writes the revision again
    return git_folder(revision, path, target)


def _evaluate(points: list[Any], args: argparse.Namespace) -> ExitStatus | int:
    """Run (or, with --dry-run, list) the variants and write the evaluation's report."""
    from kcf.experiment import evaluate as ev
    from kcf.experiment.sweep import points_csv
    from kcf.fileio import atomic_write_text

    name = points[0].loaded.config.name
    out = args.out or Path("runs") / f"evaluate-{name}"
    if args.dry_run:
        print(f"evaluation of {name}: {len(points) + args.data_mapping} variants into {out}")
        labels = [point.label for point in points] + [f"{len(points):02d}-data-mapping"] * args.data_mapping
        print("\n".join(f"  {label}" for label in labels))
        return ExitStatus.OK
    paths = _run_points(points, out, args)
    if paths is not None and args.data_mapping:
        point, more = _run_data_point(points, out, args)
        points, paths = [*points, point], None if more is None else [*paths, *more]
    if paths is None:
        return ExitStatus.INTERRUPTED
    rows = ev.ranking(points, paths)
    names = [point.label.split("-", 1)[1] for point in points]
    differences = ev.mapping_differences(names, paths)
    atomic_write_text(out / "points.csv", points_csv(rows))
    atomic_write_text(out / "evaluate.html", ev.evaluate_html(name, rows, differences))
    text = ev.evaluate_markdown(name, rows, differences)
    atomic_write_text(out / "evaluate.md", text)
    print(text)
    return ExitStatus.OK


def _run_data_point(points: list[Any], out: Path, args: argparse.Namespace) -> tuple[Any, list[Path] | None]:
    """The data-mapping variant: the first folder's experiment, its action mappings found from data
    (:func:`kcf.experiment.datamapping.data_plan`), run into ``OUT/NN-data-mapping``."""
    from kcf.experiment.datamapping import LABEL, data_plan
    from kcf.experiment.sweep import SweepPoint

    first = points[0]
    point = SweepPoint(f"{len(points):02d}-{LABEL}", {"ontology": f"{LABEL} ({first.label})"}, first.loaded)
    knowledge = args.knowledge or out / "knowledge"

    def prepare(plans: list[Any]) -> list[Any]:
        return [data_plan(plan, knowledge, args.data_episodes) for plan in plans]

    return point, _run_points([point], out, args, prepare)


def write_sweep(name: str, points: list[Any], paths: list[Path], out: Path) -> Path:
    """Write ``points.csv``, the figures and ``sweep.md`` into ``out``; returns the path of ``sweep.md``."""
    from kcf.experiment.sweep import point_row, points_csv, sweep_markdown
    from kcf.fileio import atomic_write_text
    from kcf.results.markup import figure_stem
    from kcf.results.sensitivity import save_sensitivity

    rows = [point_row(point, path) for point, path in zip(points, paths, strict=True)]
    keys = list(points[0].values)
    atomic_write_text(out / "points.csv", points_csv(rows))
    figures = []
    for key in keys:
        figure = f"sensitivity-{figure_stem(key)}.png"
        save_sensitivity(out / figure, key, rows, keys)
        figures.append(figure)
    atomic_write_text(out / "sweep.md", sweep_markdown(name, rows, keys, figures))
    return out / "sweep.md"
