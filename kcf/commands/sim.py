"""``kcf simulate`` and ``kcf bench``: the simulator on the command line.

- ``kcf simulate --task 2v1 --hunters hunter1 hunter2 --episodes 10000 [--preset calibrated] [--seed 0]
  [--save DIR] [--json]``: one learning run from names; prints the mean steps of the first and last 100
  episodes and the capped count; ``--save`` writes each hunter's Q-table (``DIR/<task>_<i>_<agent>.npz``).
- ``kcf bench [--json] [--quick] [--preset NAME]``: agent-steps per second of the compiled learner
  (2v1, 2v1 with transfer, 3v1, 3v1 with transfer from 2v1), of the pure-Python reference (2v1) and
  their ratio, compile time and peak RSS. ``benchmarks/bench_sim.py`` runs the same.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING

from kcf.config.presets import PRESET_NAMES
from kcf.errors import ExitStatus

if TYPE_CHECKING:  # the handlers import pydantic, numba and the ontologies when they run
    from kcf.config.rules import GameConfig


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``simulate`` and ``bench`` to the ``kcf`` command."""
    sim = subparsers.add_parser("simulate", help="learn the pursuit game from agent and task names")
    sim.add_argument("--task", default="2v1", help="task name (default 2v1)")
    sim.add_argument(
        "--hunters", nargs="+", default=["hunter1", "hunter2"], help="hunter agent types in order"
    )
    sim.add_argument("--prey", default="prey", help="prey agent type (default prey)")
    sim.add_argument("--episodes", type=int, default=1000, help="number of episodes (default 1000)")
    sim.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    sim.add_argument(
        "--preset", default=None, choices=PRESET_NAMES, help="game preset (default: GameConfig())"
    )
    sim.add_argument("--grid-size", type=int, default=None, help="override the grid size N")
    sim.add_argument("--save", type=Path, default=None, help="directory to write the learned Q-tables to")
    sim.add_argument("--json", action="store_true", help="print JSON")
    sim.set_defaults(handler=simulate_command)

    bench = subparsers.add_parser("bench", help="benchmark the compiled learner against the pure-Python one")
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.add_argument("--quick", action="store_true", help="small budgets: the whole run takes < 30 s")
    bench.add_argument(
        "--preset",
        default=None,
        choices=PRESET_NAMES,
        help="game preset to measure (default: GameConfig())",
    )
    bench.set_defaults(handler=bench_command)


def _game(preset: str | None, grid_size: int | None) -> GameConfig:
    """The preset (or the default rules) with ``--grid-size``; an out-of-range value is a ConfigError."""
    from kcf.config.rules import GameConfig, validate_model

    game = GameConfig.preset(preset) if preset else GameConfig()
    if grid_size is None:
        return game
    return validate_model(GameConfig, {**game.model_dump(), "grid_size": grid_size})


def simulate_command(args: argparse.Namespace) -> ExitStatus:
    from kcf.experiment import simulate
    from kcf.semantic.oitm import load_knowledge_base
    from kcf.sim.qtable import save_q_table

    game = _game(args.preset, args.grid_size)
    kb = load_knowledge_base()
    result = simulate(
        args.task, args.hunters, args.episodes, args.seed, game, None, kb, args.prey  # None: LearningConfig()
    )
    head, tail = result.steps[:100], result.steps[-100:]
    summary = {
        "task": args.task,
        "hunters": args.hunters,
        "episodes": args.episodes,
        "seed": args.seed,
        "game": game.model_dump(mode="json"),
        "mean_steps_first_100": float(head.mean()) if head.size else None,
        "mean_steps_last_100": float(tail.mean()) if tail.size else None,
        "capped": result.capped,
        "agent_steps": result.agent_steps,
        "agent_steps_per_s": result.agent_steps_per_s,
        "saved": [],
    }
    if args.save is not None:
        for index, (name, table) in enumerate(zip(args.hunters, result.q_tables, strict=True)):
            path = args.save / f"{args.task}_{index}_{name}.npz"
            meta = {"episodes": args.episodes, "seed": args.seed, "game": game.model_dump(mode="json")}
            save_q_table(
                path,
                table,
                agent=kb.agent(name),
                task=kb.task(args.task),
                grid_size=game.grid_size,
                meta=meta,
            )
            summary["saved"].append(str(path))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        first, last = summary["mean_steps_first_100"], summary["mean_steps_last_100"]
        print(f"{args.task} {' '.join(args.hunters)}: {args.episodes} episodes, seed {args.seed}")
        if result.steps.size:
            print(f"  mean steps first 100: {first:.1f}, last 100: {last:.1f}")
        else:
            print("  no episodes run")
        print(f"  capped episodes: {result.capped}; {result.agent_steps_per_s / 1e6:.2f} M agent-steps/s")
        for path in summary["saved"]:
            print(f"  saved {path}")
    return ExitStatus.OK


def bench_command(args: argparse.Namespace) -> ExitStatus:
    from kcf.experiment.bench import BENCH_EPISODES, LANE_EPISODES, LANES, run_benchmark

    figures = run_benchmark(quick=args.quick, game=_game(args.preset, None))
    if args.json:
        print(json.dumps(figures))
        return ExitStatus.OK
    print("agent-step = one hunter turn (observe, Q update, Boltzmann selection with eq. 8, move);")
    print("per second of the learning thread's CPU time, one core")
    for name in BENCH_EPISODES:
        row = figures[name]
        rate, wall = row["agent_steps_per_s"] / 1e6, row["wall_agent_steps_per_s"] / 1e6
        print(f"  {name:<13} {rate:7.2f} M agent-steps/s (wall {wall:.2f})  {row['agent_steps']:,} steps")
    print("K interleaved runs (learn_lanes; all lanes per CPU second; x = over the single run beside them):")
    print(f"  ({figures['lanes_method']})")
    for name, episodes in LANE_EPISODES.items():
        single = figures[f"{name}_single"]
        print(
            f"  {name} single   {single['agent_steps_per_s'] / 1e6:7.2f} M agent-steps/s         "
            f"peak RSS {single['peak_rss_mib']:6.0f} MiB  ({episodes[int(args.quick)]:,} episodes a run)"
        )
        for lanes in LANES:
            row = figures[f"{name}_k{lanes}"]
            print(f"  {name} K={lanes:<6} {row['agent_steps_per_s'] / 1e6:7.2f} M agent-steps/s  "
                  f"x{row['speedup']:4.2f}  peak RSS {row['peak_rss_mib']:6.0f} MiB")  # fmt: skip
    reference = figures["reference_agent_steps_per_s"] / 1e6
    print(f"  reference     {reference:7.3f} M agent-steps/s (pure Python, 2v1)")
    print(f"  ratio         {figures['ratio']:7.1f} x")
    print(f"  compile       {figures['compile_s']:7.2f} s (or cache load)")
    print(f"  peak RSS      {figures['peak_rss_mib']:7.0f} MiB")
    return ExitStatus.OK
