"""Search for game rules and learner details that reproduce the curve levels of Table II: a ``kcf sweep``.

``python benchmarks/calibrate.py -m learning.alpha=0.05,0.1,0.2 game.step_cap=5000 --episodes 100 --seeds 2``

A search is a sweep (:mod:`kcf.experiment.sweep`) of the four shipped Table I experiments
(``self_transfer``, ``different_action_space``, ``different_state_space``, ``heterogeneous``) with the same
Hydra-style overrides as ``kcf sweep``: ``key=value`` for every point, ``-m key=v1,v2`` (or
``range(a,b,step)``) for a swept key, over the experiment schema's keys (``game.*``, ``learning.*``; an
unknown key names its near match). The points of all four files run together with the runner of ``kcf run``
(each source learned once per point and seed, shared by the four conditions) into ``--work``. A *point* of
the search is one combination of
the swept values: its four run directories give, per condition and arm, the mean steps of the first and last
100 episodes (``early_*`` and ``asymptotic_*`` of ``metrics.json``), printed beside the levels implied by
Table II, with the ratio ours / paper and the worst ratio (``max(m/p, p/m)`` over the rows scored). With
fewer than 10 000 target episodes only the first-100 levels are scored (the last-100 level of a shorter run is
printed, not scored).

``--out FILE`` appends one JSON line per point (all per-seed figures); ``--table FILE...`` prints recorded
points as a markdown table (the search recorded in ``benchmarks/calibration_runs.jsonl`` is discussed in
docs/calibration.md; its first lines came from the earlier tool that called the learner directly, with the
same record format). Run it alone under ``nice``: it is CPU-bound and a 3-vs-1 run's tables take 392 MB.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

PAPER_EPISODES = 10_000
WINDOW = 100
CONDITIONS = {  # short name (the records' ``condition``) -> the shipped experiment (its Table II row)
    "self": "self_transfer",
    "action": "different_action_space",
    "state": "different_state_space",
    "hetero": "heterogeneous",
}
ARMS = {"without": "without_transfer", "with": "with_transfer"}
LEVEL_KEYS = {  # (arm, window) -> the metrics.json estimate holding its per-seed level
    ("without", "first"): "early_without",
    ("with", "first"): "early_with",
    ("without", "last"): "asymptotic_without",
    ("with", "last"): "asymptotic_with",
}
BUDGET_KEYS = ("seeds", "episodes", "source.episodes", "window")


def paper_levels(condition: str) -> dict[tuple[str, str], float]:
    """The (arm, window) -> mean steps implied by Table II for one condition (``self``, ``action``, ...).

    >>> paper_levels("self")[("without", "first")], paper_levels("self")[("with", "last")]
    (371.45, 76.16)
    """
    from kcf.results.tables import implied_levels
    from kcf.vocabulary import PAPER_TABLE_II

    implied = implied_levels(PAPER_TABLE_II[CONDITIONS[condition]])
    return {place: implied[key] for place, key in LEVEL_KEYS.items()}


def seed_levels(metrics: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """Per seed, ``{"<condition>/<arm>": {"levels": [first, last], "capped": n}}`` from the four conditions'
    ``metrics.json`` entries (``metrics[condition]``)."""
    first = next(iter(metrics.values()))
    per_seed: list[dict[str, Any]] = [{} for _ in first["seeds"]]
    for condition, entry in metrics.items():
        for arm, stored in ARMS.items():
            firsts = entry[LEVEL_KEYS[(arm, "first")]]["per_seed"]
            lasts = entry[LEVEL_KEYS[(arm, "last")]]["per_seed"]
            capped = entry["capped"][stored]
            for index, seed in enumerate(per_seed):
                seed[f"{condition}/{arm}"] = {
                    "levels": [firsts[index], lasts[index]],
                    "capped": capped[index],
                }
    return per_seed


def spread(rows: list[dict[str, Any]]) -> float:
    """Root mean square of log2(measured / paper) over the scored rows (0 = every row exact; 1 = 2x off)."""
    logs = [np.log2(row["ratio"]) for row in rows if row["scored"]]
    return float(np.sqrt(np.mean(np.square(logs)))) if logs else 0.0


def within(rows: list[dict[str, Any]], factor: float = 1.5) -> int:
    """How many of ``rows`` have a ratio within ``factor`` either way."""
    return sum(1 for row in rows if max(row["ratio"], 1 / row["ratio"]) <= factor)


def summarise(per_seed: list[dict[str, Any]], episodes: int) -> tuple[list[dict[str, Any]], float]:
    """Rows (condition, arm, window, measured mean, per-seed values, paper, ratio) and the worst ratio."""
    rows, worst = [], 1.0
    windows = ("first", "last") if episodes >= PAPER_EPISODES else ("first",)
    for condition in CONDITIONS:
        paper = paper_levels(condition)
        for arm in ARMS:
            key = f"{condition}/{arm}"
            for position, window in enumerate(("first", "last")):
                values = [seed[key]["levels"][position] for seed in per_seed]
                mean = float(np.mean(values))
                ratio = mean / paper[(arm, window)]
                scored = window in windows
                if scored:
                    worst = max(worst, ratio, 1 / ratio)
                rows.append(
                    {
                        "condition": condition,
                        "arm": arm,
                        "window": window,
                        "mean": mean,
                        "seeds": values,
                        "paper": paper[(arm, window)],
                        "ratio": ratio,
                        "scored": scored,
                        "capped": sum(seed[key]["capped"] for seed in per_seed),
                    }
                )
    return rows, worst


def record_line(path: Path, record: dict[str, Any]) -> None:
    """Append ``record`` to ``path`` as one JSON line (one write call: a line is whole or absent)."""
    line = json.dumps(record, separators=(", ", ": ")) + "\n"
    if "\n" in line[:-1]:
        raise ValueError("a record must fit on one line")
    with path.open("a", encoding="utf-8") as handle:
        handle.write(line)


def print_rows(name: str, rows: list[dict[str, Any]], worst: float, episodes: int, seeds: int) -> None:
    """A plain text table: one line per condition and arm, first-100 and last-100 side by side."""
    print(
        f"\n== {name}: {episodes} episodes, {seeds} seed(s); worst ratio {worst:.2f}, "
        f"rms log2 ratio {spread(rows):.2f}"
        f"{'' if episodes >= PAPER_EPISODES else ' (first-100 only)'}"
    )
    print(
        f"{'condition':<8} {'arm':<8} {'first (seeds)':>28} {'paper':>6} {'ratio':>6}   "
        f"{'last (seeds)':>28} {'paper':>6} {'ratio':>6} capped"
    )
    for first, last in zip(rows[0::2], rows[1::2], strict=True):
        cells = []
        for row in (first, last):
            values = row["seeds"]
            per_seed = "/".join(f"{value:.0f}" for value in values)
            if len(values) > 4:  # too many to list: their range
                per_seed = f"{min(values):.0f}-{max(values):.0f}"
            cells.append(f"{row['mean']:>7.0f} ({per_seed:>18}) {row['paper']:>6.0f} {row['ratio']:>6.2f}")
        print(f"{first['condition']:<8} {first['arm']:<8} {cells[0]}   {cells[1]} {last['capped']}")


def markdown_table(paths: list[Path], stages: set[str] | None = None) -> str:
    """One markdown row per recorded point: per condition, without → with, first-100 (and last-100 for
    full-length runs); ``stages``: only the records of these stages."""
    names = list(CONDITIONS)
    lines = [
        "| candidate | stage | episodes, seeds | " + " | ".join(names) + " | worst | rms log2 | in 1.5× |",
        "|---" * (len(names) + 6) + "|",
    ]
    for path in paths:
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            try:
                record = json.loads(line)
                if stages and record.get("stage") not in stages:
                    continue
                lines.append(_markdown_row(record, names))
            except (ValueError, KeyError, TypeError) as err:
                problem = f"{type(err).__name__}: {err}"
                raise SystemExit(f"{path}:{number}: not a calibration record ({problem})") from None
    return "\n".join(lines)


def _markdown_row(record: dict[str, Any], names: list[str]) -> str:
    cells: dict[str, dict[tuple[str, str], float]] = {}
    for row in record["rows"]:
        cells.setdefault(row["condition"], {})[(row["arm"], row["window"])] = row["mean"]
    full = record["episodes"] >= PAPER_EPISODES
    texts = []
    for name in names:
        level = cells[name]
        first = f"{level[('without', 'first')]:.0f}→{level[('with', 'first')]:.0f}"
        last = f"{level[('without', 'last')]:.0f}→{level[('with', 'last')]:.0f}"
        texts.append(first + (f" / {last}" if full else ""))
    scored = [row for row in record["rows"] if row["scored"]]
    seeds = ",".join(str(seed) for seed in record["seeds"])
    if len(record["seeds"]) > 4 and record["seeds"] == list(
        range(record["seeds"][0], record["seeds"][-1] + 1)
    ):
        seeds = f"{record['seeds'][0]}–{record['seeds'][-1]}"  # a long run of seeds: its range
    label = " ".join(record["candidate"].split()).replace("|", "\\|")  # one table cell
    return (
        f"| {label} | {record.get('stage', '')} | {record['episodes']}, {seeds} | "
        + " | ".join(texts)
        + f" | {record['worst']:.2f} | {spread(scored):.2f} | {within(scored)}/{len(scored)} |"
    )


def search_points(singles: list[str], multis: list[str]) -> list[tuple[str, dict[str, Any]]]:
    """The search's points: per combination of the ``-m`` values, a label and, per condition, the sweep
    point of its experiment (every point of all four files checked by the schema before any runs)."""
    from kcf.experiment.sweep import sweep_points
    from kcf.paths import EXPERIMENT_DIR

    per_file = {
        name: sweep_points(EXPERIMENT_DIR / f"{file}.yaml", singles, multis)
        for name, file in CONDITIONS.items()
    }
    shown = [text for text in singles if text.partition("=")[0] not in BUDGET_KEYS]
    groups = []
    for points in zip(*per_file.values(), strict=True):
        first = points[0]
        values = [f"{key}={json.dumps(value, default=str)}" for key, value in first.values.items()]
        label = " ".join([first.loaded.config.game_preset or "defaults", *shown, *values])
        groups.append((label, dict(zip(CONDITIONS, points, strict=True))))
    return groups


def run_search(groups: list[tuple[str, dict[str, Any]]], work: Path, jobs: int) -> list[dict[str, Any]]:
    """Run every point's four experiments together (``kcf run``'s runner; sources learned once per point and
    seed into ``work/knowledge``); per point, its conditions' ``metrics.json`` entries."""
    from kcf.experiment.plan import load_plans
    from kcf.experiment.runner import run_experiments

    loaded, dirs = [], []
    for number, (_, points) in enumerate(groups):
        for condition, point in points.items():
            loaded.append(point.loaded)
            dirs.append(work / f"{number:03d}" / CONDITIONS[condition])
    run_experiments(load_plans(loaded), dirs, knowledge_root=work / "knowledge", jobs=jobs, resume=True)
    return [load_metrics(work / f"{number:03d}") for number in range(len(groups))]


def load_metrics(folder: Path) -> dict[str, Any]:
    """Per condition, the ``metrics.json`` entry of ``folder/<experiment name>`` (a point of a search, or a
    ``kcf reproduce`` folder); a SystemExit naming the file when one is missing or unreadable."""
    found = {}
    for condition, name in CONDITIONS.items():
        path = folder / name / "metrics.json"
        try:
            (found[condition],) = json.loads(path.read_text(encoding="utf-8")).values()
        except (OSError, ValueError) as err:
            raise SystemExit(f"{path}: no metrics.json of a finished run ({type(err).__name__})") from None
    return found


def point_record(
    label: str, points: dict[str, Any], metrics: dict[str, Any], stage: str, overrides: list[str]
) -> dict[str, Any]:
    """The JSON record of one point: its options, budget, 16 rows, worst ratio and per-seed levels."""
    config = points["self"].loaded.config
    per_seed = seed_levels(metrics)
    episodes = metrics["self"]["episodes"]
    rows, worst = summarise(per_seed, episodes)
    return {
        "stage": stage, "candidate": label, "overrides": overrides,
        "options": config.game.rules.model_dump(mode="json"), "preset": config.game_preset,
        "learning": config.learning.model_dump(mode="json"), "episodes": episodes,
        "seeds": metrics["self"]["seeds"], "source_episodes": config.source.episodes or config.episodes,
        "worst": worst, "rms_log2": spread(rows), "rows": rows, "per_seed": per_seed,
        "elapsed_s": round(sum(sum(entry["elapsed_s"].values()) for entry in metrics.values()), 1),
        "tool": "kcf sweep",
    }  # fmt: skip


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("overrides", nargs="*", metavar="key=value", help="one value for every point")
    parser.add_argument(
        "-m",
        "--multi",
        action="append",
        default=[],
        metavar="key=v1,v2",
        help="a swept key (as kcf sweep -m); repeat for a product",
    )
    parser.add_argument("--episodes", type=int, default=PAPER_EPISODES, help="target episodes per arm")
    parser.add_argument("--source-episodes", type=int, default=PAPER_EPISODES)
    parser.add_argument("--seeds", type=int, default=2, help="seeds FIRST..FIRST+n-1")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=1, help="worker processes")
    parser.add_argument("--stage", default="screen", help="recorded with each point (screen, full, confirm)")
    parser.add_argument("--work", type=Path, help="run directories (default: a temporary folder)")
    parser.add_argument("--out", type=Path, help="append one JSON line per point")
    parser.add_argument(
        "--table", type=Path, nargs="+", help="print a markdown table of recorded points, exit"
    )
    parser.add_argument("--only", action="append", help="with --table: only these stages")
    parser.add_argument("--score", type=Path, help="score a finished `kcf reproduce` folder instead, exit")
    return parser.parse_args(argv)


def score(folder: Path, out: Path | None) -> int:
    """The 16 levels of a finished ``kcf reproduce`` folder (``--score``), recorded as stage ``reproduce``."""
    metrics = load_metrics(folder)
    per_seed = seed_levels(metrics)
    episodes, seeds = metrics["self"]["episodes"], metrics["self"]["seeds"]
    rows, worst = summarise(per_seed, episodes)
    label = f"{metrics['self'].get('game_preset') or 'defaults'} (kcf reproduce)"
    if out:
        record = {"stage": "reproduce", "candidate": label, "episodes": episodes, "seeds": seeds,
                  "worst": worst, "rms_log2": spread(rows), "rows": rows, "per_seed": per_seed,
                  "tool": "kcf reproduce", "run": str(folder)}  # fmt: skip
        record_line(out, record)
    print_rows(label, rows, worst, episodes, len(seeds))
    scored = [row for row in rows if row["scored"]]
    print(f"{within(scored)} of {len(scored)} levels within 1.5x")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.table:
        print(markdown_table(args.table, set(args.only or ())))
        return 0
    if args.score:
        return score(args.score, args.out)
    from kcf.errors import ConfigError

    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    budget = [
        f"seeds={json.dumps(seeds)}",
        f"episodes={args.episodes}",
        f"source.episodes={args.source_episodes}",
        f"window={min(WINDOW, args.episodes)}",
    ]
    try:
        groups = search_points([*budget, *args.overrides], args.multi)
    except ConfigError as err:
        raise SystemExit(f"calibrate: {err}") from None
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="kcf-calibrate-") as scratch:
        try:  # --work: an interrupted search continues; a folder of another search is refused
            found = run_search(groups, args.work or Path(scratch), args.jobs)
        except ConfigError as err:
            raise SystemExit(f"calibrate: {err}") from None
    print(f"{len(groups)} points, {len(seeds)} seed(s): {time.perf_counter() - started:.0f} s")
    for (label, points), metrics in zip(groups, found, strict=True):
        overrides = [
            *args.overrides,
            *(f"{k}={json.dumps(v, default=str)}" for k, v in points["self"].values.items()),
        ]
        record = point_record(label, points, metrics, args.stage, overrides)
        if args.out:
            record_line(args.out, record)
        print_rows(label, record["rows"], record["worst"], record["episodes"], len(seeds))
    return 0


if __name__ == "__main__":
    sys.exit(main())
