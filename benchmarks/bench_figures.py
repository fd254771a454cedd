"""Cost of the report's figures: CPU seconds to draw and save one condition's panel and the overview.

The curves are synthetic, shaped like a full run (4 conditions × 2 arms × 20 seeds × 10 000 episodes, levels
of the closest-levels preset), so no run directory is needed. The overview is also drawn with matplotlib's
``layout="constrained"`` and with ``tight_layout`` instead of the fixed margins kcf uses, to show what the
choice saves. A report of one condition writes its figure and the overview, which is a copy of it. CPU time
(``time.process_time``), best of ``--repeats``: wall time varies with the load.

Run: .venv/bin/python benchmarks/bench_figures.py [--repeats 2] [--json]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from kcf.results import plots
from kcf.results.plots import CurvePanel, save_overview, save_panel

LEVELS = {
    "Self-transfer": (252, 66, 53, 53),
    "Different action space": (224, 44, 169, 54),
    "Different state space": (4594, 542, 346, 180),
    "Heterogeneous": (4273, 429, 2842, 269),
}
"""Per condition: first and last mean steps without transfer, then with (README's closest-levels table)."""


def arm(generator: np.random.Generator, start: float, end: float, seeds: int, episodes: int) -> np.ndarray:
    decay = end + (start - end) * np.exp(-np.arange(episodes) / (episodes / 12))
    spread = generator.lognormal(0.0, 0.3, size=(seeds, 1))
    return np.maximum(1, generator.gamma(2.0, decay / 2.0, size=(seeds, episodes)) * spread).astype(np.int64)


def panels(seeds: int, episodes: int) -> list[CurvePanel]:
    generator = np.random.default_rng(1)
    return [
        CurvePanel(
            name,
            {
                "without_transfer": arm(generator, first_without, last_without, seeds, episodes),
                "with_transfer": arm(generator, first_with, last_with, seeds, episodes),
            },
        )
        for name, (first_without, last_without, first_with, last_with) in LEVELS.items()
    ]


def best_cpu(call: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.process_time()
        call()
        times.append(time.process_time() - start)
    return min(times)


def with_layout(layout: str, call: Callable[[], object]) -> Callable[[], object]:
    """``call`` with the figures laid out by matplotlib (``constrained``, ``tight``), not fixed margins."""

    def run() -> object:
        original_subplots, original_adjust = plots.plt.subplots, plots.Figure.subplots_adjust
        original_save = plots.Figure.savefig

        def subplots(*args, **kwargs):
            if layout == "constrained":
                kwargs["layout"] = "constrained"
            return original_subplots(*args, **kwargs)

        def savefig(self, *args, **kwargs):
            if layout == "tight":
                self.tight_layout()
            return original_save(self, *args, **kwargs)

        plots.plt.subplots, plots.Figure.savefig = subplots, savefig
        plots.Figure.subplots_adjust = lambda self, **kwargs: None
        try:
            return call()
        finally:
            plots.plt.subplots, plots.Figure.savefig = original_subplots, original_save
            plots.Figure.subplots_adjust = original_adjust

    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--episodes", type=int, default=10_000)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    drawn = panels(args.seeds, args.episodes)
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder)
        overview = lambda: save_overview(out / "overview.png", drawn)  # noqa: E731
        one = lambda: save_panel(out / "one.png", drawn[0])  # noqa: E731
        figures = {
            "one condition (fixed margins)": best_cpu(one, args.repeats),
            "one condition's report figures": best_cpu(
                lambda: save_overview(out / "overview-1.png", drawn[:1], drawn=one()), args.repeats
            ),
            "overview (fixed margins)": best_cpu(overview, args.repeats),
            "overview (layout=constrained)": best_cpu(with_layout("constrained", overview), args.repeats),
            "overview (tight_layout)": best_cpu(with_layout("tight", overview), args.repeats),
        }
    if args.json:
        print(json.dumps({"seeds": args.seeds, "episodes": args.episodes, "cpu_s": figures}))
        return
    print(f"{args.seeds} seeds x {args.episodes} episodes per arm, CPU seconds (best of {args.repeats})")
    for name, seconds in figures.items():
        print(f"  {name:32s} {seconds:6.2f}")


if __name__ == "__main__":
    main()
