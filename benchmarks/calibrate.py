"""Search for game rules that reproduce the curve levels of Table II (all four conditions, both arms).

``python benchmarks/calibrate.py --candidate calibrated --episodes 10000 --seeds 3``

For a candidate :class:`kcf.config.rules.GameConfig` and every seed it learns the 2-vs-1 source (hunter1 +
hunter2) with :func:`kcf.sim.learner.learn`, then each condition's target (Table I) once without and once with
transfer (eq. 8, the source Q-tables through ``kb.resolve`` mappings), and prints the mean steps of the first
and last 100 episodes per arm beside the levels implied by Table II, the ratio measured / paper and the worst
ratio (``max(m/p, p/m)`` over the rows compared). With fewer than 10 000 target episodes only the first-100
levels are compared (the last-100 level of a shorter run is printed, not scored).

A candidate is a name from :data:`CANDIDATES` (or from ``GAME_PRESETS``), optionally with ``--set key=json``
overrides (``--set adjacency=8 --set prey_flee_probability=0.5``). ``--out FILE`` appends one JSON line per
candidate (all per-seed figures); ``--table FILE...`` prints recorded runs as a markdown table (the search
recorded in ``benchmarks/calibration_runs.jsonl`` is discussed in docs/calibration.md). Run it alone under
``nice``: it is CPU-bound and the 3-vs-1 tables take 392 MB per run.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from kcf.config.rules import GAME_PRESETS, GameConfig, LearningConfig
from kcf.sim.learner import HunterSetup, TransferSource, learn

WINDOW = 100
PAPER_EPISODES = 10_000

# Table II: JS, RJS, DCS, RDCS. Levels: without = JS / (1 - RJS), with = RJS * without (likewise DCS, RDCS).
TABLE_II = {
    "self": (297.16, 0.20, 42.84, 0.64),
    "action": (108.35, 0.42, -3.64, 1.06),
    "state": (4433.01, 0.06, 1095.25, 0.19),
    "hetero": (3059.12, 0.28, 602.67, 0.51),
}


@dataclass(frozen=True)
class Condition:
    """One row of Table I: the target task, its hunters and, per hunter, the source hunter it reuses."""

    name: str
    task: str
    hunters: tuple[str, ...]
    sources: tuple[str, ...]


# Source task: 2v1 with hunter1, hunter2 (Table I, every row). Directions as in Table I.
CONDITIONS = (
    Condition("self", "2v1", ("hunter1", "hunter2"), ("hunter1", "hunter2")),
    Condition("action", "2v1", ("hunter2", "hunter3"), ("hunter1", "hunter2")),
    Condition("state", "3v1", ("hunter1", "hunter1", "hunter2"), ("hunter1", "hunter1", "hunter2")),
    Condition("hetero", "3v1", ("hunter1", "hunter2", "hunter3"), ("hunter2", "hunter1", "hunter1")),
)
SOURCE_HUNTERS = ("hunter1", "hunter2")

# Candidate rule sets tried by the search (docs/calibration.md tabulates what they gave).
FULL = {"metric": "chebyshev", "radius": 6}  # the whole 7 x 7 grid from any cell
HUNTERS_SEE_ALL = {"sight": {"hunter1": FULL, "hunter2": FULL, "hunter3": FULL}}
CALIBRATED = dict(GAME_PRESETS["calibrated"])
CANDIDATES: dict[str, dict[str, Any]] = {
    "text": dict(GAME_PRESETS["text"]),
    "calibrated": CALIBRATED,
    "calibrated-see-all": {**CALIBRATED, **HUNTERS_SEE_ALL},
    "calibrated-each-move": {**CALIBRATED, "capture_check": "after_each_move"},
    "calibrated-each-move-see-all": {**CALIBRATED, "capture_check": "after_each_move", **HUNTERS_SEE_ALL},
    "calibrated-sight2": {**CALIBRATED, "sight_all": {"metric": "chebyshev", "radius": 2}},
    "flee8-p05": {**CALIBRATED, "adjacency": 8, "prey_policy": "flee", "prey_flee_probability": 0.5},
    "flee8-p05-see-all": {**CALIBRATED, "adjacency": 8, "prey_policy": "flee", "prey_flee_probability": 0.5,
                          **HUNTERS_SEE_ALL},
    "flee8-p03-see-all": {**CALIBRATED, "adjacency": 8, "prey_policy": "flee", "prey_flee_probability": 0.3,
                          **HUNTERS_SEE_ALL},
    "text-see-all": {**GAME_PRESETS["text"], "sight_all": None, "sight": {**HUNTERS_SEE_ALL["sight"],
                     "prey": {"metric": "chebyshev", "radius": 1}}},
    "flee4-blocked-sight1": {**CALIBRATED, "prey_policy": "flee", "prey_flee_blocked": "stay",
                             "sight_all": {"metric": "chebyshev", "radius": 1}},
}


def paper_levels(condition: str) -> dict[tuple[str, str], float]:
    """The (arm, window) -> mean steps implied by Table II for one condition.

    >>> round(paper_levels("self")[("without", "first")], 1), round(paper_levels("self")[("with", "last")], 1)
    (371.4, 76.2)
    """
    js, rjs, dcs, rdcs = TABLE_II[condition]
    without_first, without_last = js / (1 - rjs), dcs / (1 - rdcs)
    return {
        ("without", "first"): without_first,
        ("with", "first"): rjs * without_first,
        ("without", "last"): without_last,
        ("with", "last"): rdcs * without_last,
    }


def levels(steps: np.ndarray) -> tuple[float, float]:
    """Mean steps of the first and of the last :data:`WINDOW` episodes."""
    return float(steps[:WINDOW].mean()), float(steps[-WINDOW:].mean())


def run_seed(kb: Any, game: GameConfig, episodes: int, source_episodes: int, seed: int) -> dict[str, Any]:
    """One seed: the source, then every condition without and with transfer. Per condition and arm, levels."""
    learning = LearningConfig()
    prey = kb.agent("prey")
    source = learn(
        kb.task("2v1"), [HunterSetup(kb.agent(name)) for name in SOURCE_HUNTERS], prey, game, learning,
        source_episodes, 10_000 + seed,
    )
    tables = dict(zip(SOURCE_HUNTERS, source.q_tables, strict=True))
    result: dict[str, Any] = {"source": {"levels": levels(source.steps), "capped": source.capped}}
    for condition in CONDITIONS:
        task = kb.task(condition.task)
        for arm in ("without", "with"):
            setups = []
            for hunter, origin in zip(condition.hunters, condition.sources, strict=True):
                sources: tuple[TransferSource, ...] = ()
                if arm == "with":
                    mapping = kb.resolve(origin, hunter, "2v1", condition.task)
                    sources = (TransferSource(tables[origin], mapping),)
                setups.append(HunterSetup(kb.agent(hunter), sources))
            run = learn(task, setups, prey, game, learning, episodes, seed)
            result[f"{condition.name}/{arm}"] = {"levels": levels(run.steps), "capped": run.capped,
                                                 "cpu_s": round(run.cpu_s, 1)}
    return result


def spread(rows: list[dict[str, Any]]) -> float:
    """Root mean square of log2(measured / paper) over the scored rows (0 = every row exact; 1 = 2x off)."""
    logs = [np.log2(row["ratio"]) for row in rows if row["scored"]]
    return float(np.sqrt(np.mean(np.square(logs)))) if logs else 0.0


def summarise(per_seed: list[dict[str, Any]], episodes: int) -> tuple[list[dict[str, Any]], float]:
    """Rows (condition, arm, window, measured mean, per-seed values, paper, ratio) and the worst ratio."""
    rows, worst = [], 1.0
    windows = ("first", "last") if episodes >= PAPER_EPISODES else ("first",)
    for condition in CONDITIONS:
        paper = paper_levels(condition.name)
        for arm in ("without", "with"):
            key = f"{condition.name}/{arm}"
            for position, window in enumerate(("first", "last")):
                values = [seed[key]["levels"][position] for seed in per_seed]
                mean = float(np.mean(values))
                ratio = mean / paper[(arm, window)]
                scored = window in windows
                if scored:
                    worst = max(worst, ratio, 1 / ratio)
                rows.append({"condition": condition.name, "arm": arm, "window": window, "mean": mean,
                             "seeds": values, "paper": paper[(arm, window)], "ratio": ratio,
                             "scored": scored, "capped": sum(seed[key]["capped"] for seed in per_seed)})
    return rows, worst


def print_rows(name: str, rows: list[dict[str, Any]], worst: float, episodes: int, seeds: int) -> None:
    """A plain text table: one line per condition and arm, first-100 and last-100 side by side."""
    print(f"\n== {name}: {episodes} episodes, {seeds} seed(s); worst ratio {worst:.2f}, "
          f"rms log2 ratio {spread(rows):.2f}"
          f"{'' if episodes >= PAPER_EPISODES else ' (first-100 only)'}")
    print(f"{'condition':<8} {'arm':<8} {'first (seeds)':>28} {'paper':>6} {'ratio':>6}   "
          f"{'last (seeds)':>28} {'paper':>6} {'ratio':>6} capped")
    for first, last in zip(rows[0::2], rows[1::2], strict=True):
        cells = []
        for row in (first, last):
            per_seed = "/".join(f"{value:.0f}" for value in row["seeds"])
            cells.append(f"{row['mean']:>7.0f} ({per_seed:>18}) {row['paper']:>6.0f} {row['ratio']:>6.2f}")
        print(f"{first['condition']:<8} {first['arm']:<8} {cells[0]}   {cells[1]} {last['capped']}")


def markdown_table(paths: list[Path]) -> str:
    """One markdown row per recorded candidate: per condition, without / with, first-100 and last-100."""
    names = [condition.name for condition in CONDITIONS]
    lines = ["| candidate | episodes, seeds | " + " | ".join(names) + " | worst | rms log2 |",
             "|---" * (len(names) + 4) + "|"]
    for path in paths:
        for line in path.read_text(encoding="utf-8").splitlines():
            record = json.loads(line)
            cells = {}
            for row in record["rows"]:
                cells.setdefault(row["condition"], {})[(row["arm"], row["window"])] = row["mean"]
            scored = [row for row in record["rows"] if row["scored"]]
            texts = []
            for name in names:
                level = cells[name]
                first = f"{level[('without', 'first')]:.0f}→{level[('with', 'first')]:.0f}"
                last = f"{level[('without', 'last')]:.0f}→{level[('with', 'last')]:.0f}"
                texts.append(first + (f" / {last}" if record["episodes"] >= PAPER_EPISODES else ""))
            seeds = ",".join(str(seed) for seed in record["seeds"])
            lines.append(f"| {record['candidate']} | {record['episodes']}, {seeds} | " + " | ".join(texts)
                         + f" | {record['worst']:.2f} | {spread(scored):.2f} |")
    return "\n".join(lines)


def candidate_config(name: str, overrides: list[str]) -> tuple[str, dict[str, Any], GameConfig]:
    """The candidate's options (named set plus ``key=json`` overrides), its label and the GameConfig."""
    if name not in CANDIDATES and name not in GAME_PRESETS:
        known = ", ".join(sorted({*CANDIDATES, *GAME_PRESETS}))
        raise SystemExit(f"unknown candidate {name!r}; known: {known}")
    options = dict(CANDIDATES.get(name, GAME_PRESETS.get(name, {})))
    for item in overrides:
        key, _, value = item.partition("=")
        options[key] = json.loads(value)
    label = name + "".join(f" {item}" for item in overrides)
    return label, options, GameConfig(**options)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--candidate", default="calibrated", help="a name from CANDIDATES or GAME_PRESETS")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=JSON", help="option override")
    parser.add_argument("--episodes", type=int, default=PAPER_EPISODES, help="target episodes per arm")
    parser.add_argument("--source-episodes", type=int, default=PAPER_EPISODES)
    parser.add_argument("--seeds", type=int, default=2, help="seeds 0..n-1")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--out", type=Path, help="append one JSON line with every figure")
    parser.add_argument("--table", type=Path, nargs="+", help="print a markdown table of recorded runs, exit")
    args = parser.parse_args(argv)
    if args.table:
        print(markdown_table(args.table))
        return 0
    from kcf.semantic.oitm import load_knowledge_base

    label, options, game = candidate_config(args.candidate, args.set)
    kb = load_knowledge_base()
    kb.resolve_all()
    started = time.perf_counter()
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    per_seed = [run_seed(kb, game, args.episodes, args.source_episodes, seed) for seed in seeds]
    rows, worst = summarise(per_seed, args.episodes)
    elapsed = time.perf_counter() - started
    if args.out:
        record = {"candidate": label, "options": options, "episodes": args.episodes, "seeds": list(seeds),
                  "source_episodes": args.source_episodes, "worst": worst, "rms_log2": spread(rows),
                  "rows": rows, "per_seed": per_seed, "elapsed_s": round(elapsed, 1)}
        with args.out.open("a", encoding="utf-8") as handle:
            handle.write(json.dumps(record) + "\n")
    print_rows(label, rows, worst, args.episodes, args.seeds)
    sources = [tuple(round(value) for value in seed["source"]["levels"]) for seed in per_seed]
    print(f"source first/last per seed: {sources}; {elapsed:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
