"""The run directory of one experiment (condition): snapshot, per-seed results, curves and metrics.

Layout (see docs/experiments.md)::

    RUN_DIR/run.json          marker: kcf version, the run's identity hash (resume checks it)
    RUN_DIR/config.yaml       the resolved experiment config (source included)
    RUN_DIR/plan.json         teams, seeds and derived run seeds, every direction's mapping tables
    RUN_DIR/mappings.json     the mapping tables alone
    RUN_DIR/selected_source.json   with ``source: {select: repository}``: per target hunter type, the item
                              chosen from the repository, the reason and the ranking
    RUN_DIR/versions.json     Python and package versions
    RUN_DIR/seeds/<arm>-<seed>.npz   one learning run's curve, written atomically when it finishes
    RUN_DIR/curves.csv        long format: condition, arm, seed, episode, steps (episodes from 1)
    RUN_DIR/metrics.json      per condition: JS, RJS, DCS, RDCS, Taylor & Stone metrics, capped episodes
    RUN_DIR/manifest.json     every file kcf wrote here, recorded before writing it (``--force`` deletes them)
    RUN_DIR/run.lock          held by the process writing the run, its id inside

Every file is written to a temporary file beside it and moved into place with ``os.replace``. The manifest
and the lock are :mod:`kcf.experiment.ownership`'s: a directory kcf did not make is never written to, and
two commands never write one run directory at once.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import platform
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kcf import __version__
from kcf.config.yamlfile import dump_yaml
from kcf.errors import ConfigError
from kcf.experiment.fingerprint import code_fingerprint
from kcf.experiment.ownership import Manifest, RunLock, check_owned, holding
from kcf.experiment.plan import ARMS, Arm, ExperimentPlan, plan_summary
from kcf.experiment.store import content_key
from kcf.fileio import atomic_write, atomic_write_text
from kcf.results.metrics import MetricOptions, condition_metrics, pooled_ratios, threshold_for

PACKAGES = (
    "numpy",
    "numba",
    "pydantic",
    "pyyaml",
    "rdflib",
    "owlrl",
    "owlready2",
    "matplotlib",
    "rich",
    "ray",
)


def package_versions() -> dict[str, str]:
    """Python, kcf and the installed versions of the packages results depend on."""
    versions = {"python": platform.python_version(), "kcf": __version__, "platform": platform.platform()}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return versions


@dataclass(frozen=True)
class SeedResult:
    """One finished target learning run."""

    arm: Arm
    seed: int
    run_seed: int
    steps: NDArray[np.int64]
    capped: int
    elapsed_s: float
    agent_steps: int


def run_identity(plan: ExperimentPlan) -> str:
    """Hash of what the results depend on, except the seed list (a resumed run may add seeds)."""
    config = {key: value for key, value in plan.config.resolved_data().items() if key != "seeds"}
    summary = plan_summary(plan)
    summary.pop("seeds")
    return content_key({"config": config, "plan": summary, "kcf": __version__, "code": code_fingerprint()})


class RunDirectory:
    """One condition's run directory (see the module docstring)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.manifest = Manifest(self.path)
        self._lock = RunLock(self.path)

    @contextlib.contextmanager
    def lock(self) -> Iterator[RunDirectory]:
        """Hold the run directory for writing (re-entrant); creates it, but never writes in a foreign folder.

        Raises:
            ConfigError: the path is a file or a folder that is not a kcf run directory, or another process
                holds the run (the message names its process id).
        """
        if self._lock.held:
            yield self
            return
        check_owned(self.path, self.manifest)
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            message = f"cannot write the run directory: {err.strerror or err}"
            raise ConfigError(message, file=str(self.path)) from None
        with holding(self._lock):
            self.manifest.forget()
            check_owned(self.path, self.manifest)  # again, now that no other writer can change it
            self.record(self._lock.path)
            yield self

    def check(self) -> None:
        """Refuse early what :meth:`lock` would refuse (a foreign folder, another writer), writing nothing."""
        check_owned(self.path, self.manifest)
        self._lock.probe()

    def record(self, path: Path) -> None:
        """Add a file of this run directory to its manifest; call it before writing the file."""
        self.manifest.record(path)

    @property
    def seeds_dir(self) -> Path:
        return self.path / "seeds"

    def seed_path(self, arm: Arm, seed: int) -> Path:
        return self.seeds_dir / f"{arm}-{seed}.npz"

    def has_seed(self, arm: Arm, seed: int) -> bool:
        return self.seed_path(arm, seed).is_file()

    def prepare(self, plan: ExperimentPlan, *, resume: bool = False, force: bool = False) -> None:
        """Create the directory and its snapshot; an existing run is refused unless ``resume`` or ``force``.

        ``resume`` continues a run of the same experiment (same identity; the seed list may grow);
        ``force`` deletes the previous results first (the files in the manifest, no others). A directory
        that is not a run is never touched. Holds the lock meanwhile (:meth:`lock`).
        """
        identity = run_identity(plan)
        with self.lock():
            if (self.path / "run.json").is_file() or self.manifest.holds_results():
                self._reuse(identity, resume=resume, force=force)
            try:
                self.seeds_dir.mkdir(parents=True, exist_ok=True)
                self._write_snapshot(plan, identity)
            except OSError as err:
                raise ConfigError(
                    f"cannot write the run directory: {err.strerror or err}", file=str(self.path)
                ) from None

    def _reuse(self, identity: str, *, resume: bool, force: bool) -> None:
        """The directory holds a run: delete it (``force``), check it is this experiment's (``resume``) or
        refuse."""
        if force:
            self.clear()
        elif not resume:
            raise ConfigError(
                "the run directory already holds a run",
                file=str(self.path),
                hint="use --resume to continue it, --force to start over, or --out for another directory",
            )
        elif self._marker().get("identity") != identity:
            raise ConfigError(
                "cannot resume: the run directory holds a run of a different experiment "
                "(its config, mappings or the simulator code changed)",
                file=str(self.path),
                hint="use --force to start over, or --out for another directory",
            )

    def _marker(self) -> dict[str, Any]:
        """``run.json``; unreadable or not a kcf marker -> ConfigError (``--force`` starts over)."""
        try:
            marker = json.loads((self.path / "run.json").read_text(encoding="utf-8"))
        except (OSError, ValueError) as err:
            marker = err
        if not isinstance(marker, dict):
            raise ConfigError(
                "run.json is unreadable or not a kcf run marker",
                file=str(self.path / "run.json"),
                hint="use --force to start over, or --out for another directory",
            )
        return marker

    def clear(self) -> None:
        """Delete this run's results: the files in its manifest, and nothing else."""
        with self.lock():
            self.manifest.delete_recorded()

    def _write_snapshot(self, plan: ExperimentPlan, identity: str) -> None:
        summary = plan_summary(plan)
        config = dump_yaml(plan.config.resolved_data())
        self._write_text(
            "config.yaml", "# kcf run snapshot: every value resolved; `kcf run` reads it\n" + config
        )
        self._write_json("plan.json", summary)
        self._write_json("mappings.json", [d["mapping"] for d in summary["directions"]])
        self._write_json("versions.json", package_versions())
        if plan.selected is not None:
            self._write_json("selected_source.json", plan.selected.as_json())
        self._write_json("run.json", {"kcf": __version__, "identity": identity, "name": plan.name})

    def _write_text(self, name: str, text: str) -> None:
        """Record ``name`` in the manifest, then write it atomically."""
        self.record(self.path / name)
        atomic_write_text(self.path / name, text)

    def _write_json(self, name: str, data: Any) -> None:
        self._write_text(name, json.dumps(data, indent=2, allow_nan=False) + "\n")

    def write_seed(self, result: SeedResult) -> None:
        """Store one finished run atomically (``seeds/<arm>-<seed>.npz``)."""

        def save(file: Any) -> None:
            np.savez(
                file,
                steps=np.asarray(result.steps, dtype=np.int64),
                capped=result.capped,
                run_seed=np.uint64(result.run_seed),
                elapsed_s=result.elapsed_s,
                agent_steps=result.agent_steps,
            )

        self.record(self.seed_path(result.arm, result.seed))
        try:
            atomic_write(self.seed_path(result.arm, result.seed), save, binary=True)
        except OSError as err:
            path = str(self.seed_path(result.arm, result.seed))
            raise ConfigError(f"cannot write a seed result: {err.strerror or err}", file=path) from None

    def read_seed(self, arm: Arm, seed: int, episodes: int | None = None) -> SeedResult:
        """One seed result, its members, dtypes and sizes checked before any data is read
        (:func:`kcf.sim.qtable.read_npz`): a crafted header or a zip bomb is a ConfigError, no MemoryError.

        ``episodes`` (the run's, from its config) is the curve's exact length: a curve of another length is
        refused from its header. Without it the curve is bounded by the file's size only.
        """
        from kcf.sim.qtable import ArraySpec, read_npz

        path = self.seed_path(arm, seed)
        if not path.is_file():
            message = f"the {arm} result of seed {seed} is missing"
            raise ConfigError(message, file=str(self.path), hint="finish the run with --resume")
        scalar = {"capped": ("i8",), "run_seed": ("u8", "i8"), "elapsed_s": ("f8",), "agent_steps": ("i8",)}
        specs = {name: ArraySpec(dtypes, ()) for name, dtypes in scalar.items()}
        specs["steps"] = ArraySpec(("i8",), None if episodes is None else (episodes,))
        try:
            data = read_npz(path, specs, what="seed result", error=ConfigError)
        except ConfigError as err:
            raise ConfigError(
                f"cannot read a seed result: {err.message}",
                file=str(path),
                element=err.element,
                hint="delete this file and run again with --resume: that seed is recomputed identically",
            ) from None
        return SeedResult(
            arm,
            seed,
            int(data["run_seed"]),
            data["steps"].astype(np.int64),
            int(data["capped"]),
            float(data["elapsed_s"]),
            int(data["agent_steps"]),
        )

    def missing(self, seeds: Sequence[int]) -> list[tuple[Arm, int]]:
        return [(arm, seed) for seed in seeds for arm in ARMS if not self.has_seed(arm, seed)]

    def finalize(self, plan: ExperimentPlan) -> dict[str, Any]:
        """Write ``curves.csv`` and ``metrics.json`` from the seed results; returns the metrics."""
        missing = self.missing(plan.seeds)
        if missing:
            raise ConfigError(
                f"{len(missing)} seed results are missing, e.g. {missing[0]}",
                file=str(self.path),
                hint="run again with --resume",
            )
        episodes = plan.config.episodes
        results = {arm: [self.read_seed(arm, seed, episodes) for seed in plan.seeds] for arm in ARMS}
        metrics = {plan.name: summarize(plan, results)}
        try:  # each file is whole or absent (atomic); without metrics.json the run is unfinished
            self._write_text("curves.csv", curves_csv(plan.name, results))
            self._write_json("metrics.json", metrics)
        except (OSError, ConfigError) as err:
            reason = err.strerror if isinstance(err, OSError) else err.message
            raise ConfigError(
                f"cannot finish the run: {reason or err}",
                file=str(self.path),
                hint="every seed result is kept; free some space, then run the same command with --resume",
            ) from None
        return metrics


@contextlib.contextmanager
def locked(run_dirs: Sequence[RunDirectory]) -> Iterator[None]:
    """Hold every run directory's lock (:meth:`RunDirectory.lock`) for the ``with`` block."""
    with contextlib.ExitStack() as stack:
        for run_dir in run_dirs:
            stack.enter_context(run_dir.lock())
        yield


def curves_csv(condition: str, results: dict[Arm, list[SeedResult]]) -> str:
    """The long-format table ``condition, arm, seed, episode, steps`` (episodes from 1)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["condition", "arm", "seed", "episode", "steps"])
    for arm in ARMS:
        for result in results[arm]:
            for episode, steps in enumerate(result.steps.tolist(), start=1):
                writer.writerow((condition, arm, result.seed, episode, steps))
    return buffer.getvalue()


def summarize(plan: ExperimentPlan, results: dict[Arm, list[SeedResult]]) -> dict[str, Any]:
    """Metrics of one condition (JSON-ready): estimates, pooled ratios, capped episodes, options."""
    config = plan.config
    options = MetricOptions(
        config.window,
        config.metrics.confidence,
        config.metrics.threshold_steps,
        config.metrics.threshold_factor,
    )
    with_curves = [r.steps for r in results["with_transfer"]]
    without_curves = [r.steps for r in results["without_transfer"]]
    estimates = condition_metrics(with_curves, without_curves, options)
    return {
        **{name: estimate.to_json() for name, estimate in estimates.items()},
        "pooled": pooled_ratios(with_curves, without_curves, config.window),
        "capped": {arm: [r.capped for r in results[arm]] for arm in ARMS},
        "step_cap": config.game.rules.step_cap,
        "threshold_steps": threshold_for(without_curves, options),
        "window": config.window,
        "confidence": config.metrics.confidence,
        "episodes": config.episodes,
        "seeds": list(plan.seeds),
        "paper_row": config.paper_row,
        "game_preset": config.game_preset,
        "elapsed_s": {arm: sum(r.elapsed_s for r in results[arm]) for arm in ARMS},
    }
