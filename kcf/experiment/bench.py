"""The simulator benchmark behind ``kcf bench`` and ``benchmarks/bench_sim.py``: agent-steps per CPU second.

An agent-step is one hunter's turn (observe, Q update, Boltzmann selection with eq. 8, move), learning
included. The scenarios need agent types and mappings from the ontologies and the compiled learner, so this
module lives in the experiment stage, above both.
"""

from __future__ import annotations

import resource
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kcf.config import GameConfig, LearningConfig
from kcf.semantic import KnowledgeBase, load_knowledge_base
from kcf.sim import HunterSetup, LearningResult, TransferSource, learn
from kcf.sim.learner import LearningRun, learn_lanes
from kcf.sim.reference import reference_learn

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
LANES = (1, 2, 4, 8)
"""Numbers of interleaved runs measured (:func:`kcf.sim.learner.learn_lanes`)."""
LANE_EPISODES = {"2v1": (10_000, 1_000), "3v1": (600, 100)}
"""Episodes per lane (full, quick); the single-run kernel runs as many beside them, as the baseline. The
tables are filled (every page touched, numpy's huge pages) before the clock starts, so no figure counts
page faults; 100 3v1 episodes (0.5 s a lane) leave the first, cheapest episodes behind and the shared
machine's noise smaller than 30 did (0.1 s)."""
LANES_METHOD = (
    "tables filled before the clock starts (no page faults timed); per CPU second of the loop; "
    "the single run timed before and after the lanes, the faster kept"
)
"""How the lane figures are measured, as ``kcf bench --json`` states it (``lanes_method``)."""


def run_benchmark(quick: bool = False, game: GameConfig | None = None) -> dict[str, Any]:
    """Measure the learner's speed; returns the figures ``kcf bench --json`` prints.

    An agent-step is one hunter's turn (observe, update, select with transfer, move), learning included.
    Every compiled scenario runs :data:`REPEATS` times with the same seed (the same work) and reports the
    fastest, as ``timeit`` does; compile time (or the time to load the cached machine code) is measured on
    a 1-episode warm-up.
    """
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
    for name, episodes in LANE_EPISODES.items():
        figures.update(_lanes_benchmark(kb, name, game, learning, episodes[pick]))
    figures["lanes_method"] = LANES_METHOD
    figures["lanes_episodes"] = {name: episodes[pick] for name, episodes in LANE_EPISODES.items()}
    pair = _setups(kb, ("hunter1", "hunter2"))
    reference = reference_learn(kb.task("2v1"), pair, prey, game, learning, REFERENCE_EPISODES[pick], 0)
    figures["reference_agent_steps_per_s"] = _per_cpu_second(reference)
    figures["ratio"] = figures["2v1"]["agent_steps_per_s"] / figures["reference_agent_steps_per_s"]
    figures["compile_s"] = compile_s
    figures["peak_rss_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    figures["quick"] = quick
    figures["game"] = game.model_dump(mode="json")
    return figures


def _warm_up(kb: KnowledgeBase, game: GameConfig, learning: LearningConfig) -> float:
    """Compile (or load the cached machine code of) the kernel on 1-episode runs; returns the 2v1 time."""
    started = time.perf_counter()
    learn(kb.task("2v1"), _setups(kb, ("hunter1", "hunter2")), kb.agent("prey"), game, learning, 1, 0)
    compile_s = time.perf_counter() - started
    trio, tiny = _setups(kb, ("hunter1", "hunter2", "hunter3")), game.model_copy(update={"grid_size": 3})
    learn(kb.task("3v1"), trio, kb.agent("prey"), tiny, learning, 1, 0)
    learn_lanes([LearningRun(kb.task("3v1"), trio, kb.agent("prey"), tiny, learning, 1, 0)])
    return compile_s


def _setups(
    kb: KnowledgeBase, names: tuple[str, ...], sources: tuple[TransferSource, ...] = ()
) -> list[HunterSetup]:
    return [HunterSetup(kb.agent(name), (sources[i],) if sources else ()) for i, name in enumerate(names)]


def _scenario(
    kb: KnowledgeBase, name: str, source: list[NDArray[np.float32]] | None
) -> tuple[str, list[HunterSetup]]:
    """Task and hunters of a benchmark scenario; transfer scenarios reuse the 2v1 scenario's tables."""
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


def _lanes_benchmark(
    kb: KnowledgeBase, name: str, game: GameConfig, learning: LearningConfig, episodes: int
) -> dict[str, Any]:
    """``NAME_single`` (the single-run kernel, seed 0) and ``NAME_kK`` for K in :data:`LANES` (seeds 0 to
    K - 1), each lane ``episodes`` long; ``speedup`` is the rate over the single run's. The single run is
    measured before and after the lanes (A B ... A) and the faster kept, so that a slower moment of a
    shared machine does not pass for a gain of the lanes."""
    task, hunters = _scenario(kb, name, None)

    def single() -> dict[str, Any]:
        return _lanes_figures([learn(kb.task(task), hunters, kb.agent("prey"), game, learning, episodes, 0)])

    first, figures = single(), {}
    for lanes in LANES:
        runs = [LearningRun(kb.task(task), hunters, kb.agent("prey"), game, learning, episodes, seed)
                for seed in range(lanes)]  # fmt: skip
        figures[f"{name}_k{lanes}"] = _lanes_figures(learn_lanes(runs))
    faster = max(first, single(), key=lambda row: row["agent_steps_per_s"])
    baseline = {**faster, "peak_rss_mib": first["peak_rss_mib"]}  # the RSS of one run's tables, not K's
    for lanes in LANES:
        row = figures[f"{name}_k{lanes}"]
        row["speedup"] = row["agent_steps_per_s"] / baseline["agent_steps_per_s"]
    return {f"{name}_single": baseline, **figures}


def _lanes_figures(results: list[LearningResult]) -> dict[str, Any]:
    """All lanes' agent-steps per CPU second of the group, and the process's peak RSS so far (the groups
    run from the smallest tables to the largest, so it is this group's)."""
    agent_steps, cpu = sum(r.agent_steps for r in results), sum(r.cpu_s for r in results)
    return {
        "agent_steps_per_s": agent_steps / cpu if cpu > 0 else float("inf"),
        "wall_agent_steps_per_s": agent_steps / max(1e-9, sum(r.elapsed_s for r in results)),
        "agent_steps": agent_steps,
        "lanes": len(results),
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def _per_cpu_second(result: LearningResult) -> float:
    """Agent-steps per second of the learning thread's CPU time (the machine may be shared)."""
    return result.agent_steps / result.cpu_s if result.cpu_s > 0 else result.agent_steps_per_s
