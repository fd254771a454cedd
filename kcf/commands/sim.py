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
import resource
import time
from pathlib import Path
from typing import Any

from kcf.config import GAME_PRESETS, GameConfig, LearningConfig, validate_model
from kcf.errors import ExitStatus

# Episodes per scenario: (full, quick). A 2v1 run of the paper's length (10 000 episodes) takes about a
# second, so --quick keeps it whole; 3v1 episodes are long, --quick runs fewer of them.
BENCH_EPISODES = {
    "2v1": (10_000, 10_000),
    "2v1_transfer": (10_000, 10_000),
    "3v1": (600, 120),
    "3v1_transfer": (600, 120),
}
REFERENCE_EPISODES = (30, 8)
# Best of (full, quick) runs per scenario. One 0.3 s run of 2v1 on a shared machine reads 20-30 % low
# whenever another process thrashes the cache; --quick keeps three of the cheap 2v1 runs (~3 s more).
REPEATS = {"2v1": (3, 3), "2v1_transfer": (3, 3), "3v1": (3, 1), "3v1_transfer": (3, 1)}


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
        "--preset", default=None, choices=sorted(GAME_PRESETS), help="game preset (default: GameConfig())"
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
        choices=sorted(GAME_PRESETS),
        help="game preset to measure (default: GameConfig())",
    )
    bench.set_defaults(handler=bench_command)


def _game(preset: str | None, grid_size: int | None) -> GameConfig:
    """The preset (or the default rules) with ``--grid-size``; an out-of-range value is a ConfigError."""
    game = GameConfig.preset(preset) if preset else GameConfig()
    if grid_size is None:
        return game
    return validate_model(GameConfig, {**game.model_dump(), "grid_size": grid_size})


def simulate_command(args: argparse.Namespace) -> ExitStatus:
    from kcf.learner import simulate
    from kcf.oitm import load_knowledge_base
    from kcf.qtable import save_q_table

    game = _game(args.preset, args.grid_size)
    kb = load_knowledge_base()
    result = simulate(
        args.task, args.hunters, args.episodes, args.seed, game, LearningConfig(), kb, args.prey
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


def run_benchmark(quick: bool = False, game: GameConfig | None = None) -> dict[str, Any]:
    """Measure the learner's speed; returns the figures ``kcf bench --json`` prints.

    An agent-step is one hunter's turn (observe, update, select with transfer, move), learning included.
    Every compiled scenario runs :data:`REPEATS` times with the same seed (the same work) and reports the
    fastest, as ``timeit`` does; compile time (or the time to load the cached machine code) is measured on
    a 1-episode warm-up.
    """
    from kcf.learner import learn
    from kcf.oitm import load_knowledge_base
    from kcf.reference import reference_learn

    game = game or GameConfig()
    learning = LearningConfig()
    kb = load_knowledge_base()
    pick = 1 if quick else 0
    prey = kb.agent("prey")
    compile_s = _warm_up(kb, game, learning)
    figures: dict[str, Any] = {}
    source = None
    for name, episodes in BENCH_EPISODES.items():
        task, hunters = _scenario(kb, name, source)
        for _ in range(REPEATS.get(name, (3, 1))[pick]):
            result = learn(kb.task(task), hunters, prey, game, learning, episodes[pick], 0)
            if name not in figures or result.cpu_s < figures[name]["cpu_s"]:
                figures[name] = {
                    "agent_steps_per_s": _per_cpu_second(result),
                    "wall_agent_steps_per_s": result.agent_steps_per_s,
                    "agent_steps": result.agent_steps,
                    "episodes": int(result.steps.size),
                    "mean_steps": float(result.steps.mean()),
                    "cpu_s": result.cpu_s,
                }
            source = result.q_tables if name == "2v1" else source
            del result  # one set of tables at a time: 3v1 peak RSS stays below 1 GiB
        del hunters
    pair = _setups(kb, ("hunter1", "hunter2"))
    reference = reference_learn(kb.task("2v1"), pair, prey, game, learning, REFERENCE_EPISODES[pick], 0)
    figures["reference_agent_steps_per_s"] = _per_cpu_second(reference)
    figures["ratio"] = figures["2v1"]["agent_steps_per_s"] / figures["reference_agent_steps_per_s"]
    figures["compile_s"] = compile_s
    figures["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    figures["quick"] = quick
    figures["game"] = game.model_dump(mode="json")
    return figures


def _warm_up(kb: Any, game: GameConfig, learning: LearningConfig) -> float:
    """Compile (or load the cached machine code of) the kernel on 1-episode runs; returns the 2v1 time."""
    from kcf.learner import learn

    started = time.perf_counter()
    learn(kb.task("2v1"), _setups(kb, ("hunter1", "hunter2")), kb.agent("prey"), game, learning, 1, 0)
    compile_s = time.perf_counter() - started
    trio, tiny = _setups(kb, ("hunter1", "hunter2", "hunter3")), game.model_copy(update={"grid_size": 3})
    learn(kb.task("3v1"), trio, kb.agent("prey"), tiny, learning, 1, 0)
    return compile_s


def _setups(kb: Any, names: tuple[str, ...], sources: tuple[Any, ...] = ()) -> list[Any]:
    from kcf.learner import HunterSetup

    return [HunterSetup(kb.agent(name), (sources[i],) if sources else ()) for i, name in enumerate(names)]


def _scenario(kb: Any, name: str, source: list[Any] | None) -> tuple[str, list[Any]]:
    """Task and hunters of a benchmark scenario; transfer scenarios reuse the 2v1 scenario's tables."""
    from kcf.learner import TransferSource

    if name == "2v1":
        return "2v1", _setups(kb, ("hunter1", "hunter2"))
    if name == "3v1":
        return "3v1", _setups(kb, ("hunter1", "hunter2", "hunter3"))
    assert source is not None
    if name == "2v1_transfer":  # self-transfer, Table I row 1
        chis = [kb.resolve(h, h, "2v1", "2v1") for h in ("hunter1", "hunter2")]
        return "2v1", _setups(kb, ("hunter1", "hunter2"), tuple(map(TransferSource, source, chis)))
    # heterogeneous, Table I row 4: hunter 2 -> 1, hunter 1 -> 2, hunter 1 -> 3, from 2v1 into 3v1
    origins = (("hunter2", 1, "hunter1"), ("hunter1", 0, "hunter2"), ("hunter1", 0, "hunter3"))
    sources = tuple(TransferSource(source[i], kb.resolve(o, t, "2v1", "3v1")) for o, i, t in origins)
    return "3v1", _setups(kb, ("hunter1", "hunter2", "hunter3"), sources)


def _per_cpu_second(result: Any) -> float:
    """Agent-steps per second of the learning thread's CPU time (the machine may be shared)."""
    return result.agent_steps / result.cpu_s if result.cpu_s > 0 else result.agent_steps_per_s


def bench_command(args: argparse.Namespace) -> ExitStatus:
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
    reference = figures["reference_agent_steps_per_s"] / 1e6
    print(f"  reference     {reference:7.3f} M agent-steps/s (pure Python, 2v1)")
    print(f"  ratio         {figures['ratio']:7.1f} x")
    print(f"  compile       {figures['compile_s']:7.2f} s (or cache load)")
    print(f"  peak RSS      {figures['peak_rss_mib']:7.0f} MiB")
    return ExitStatus.OK
