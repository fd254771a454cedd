"""Shared fixtures: the shipped knowledge bases, loaded once per session and reasoner, and a private cache.

- ``kb``, ``none_kb``, ``hermit_kb``: the shipped ontologies closed under ``owlrl`` (the default), under no
  reasoner, and under HermiT (starts a JVM). Read only and shared by every test: a test that edits the
  ontologies edits a copy and loads it itself. ``kb`` has every mapping resolved when it is made, by the
  unbound all-pairs queries on Oxigraph (``resolve_all``: tens of milliseconds).
- ``shared_kb_loader``: makes every ``load_knowledge_base`` that the commands and the experiment stage look
  up hand out those session knowledge bases for the shipped folder (any other folder is loaded for real),
  so a test that runs ``main(["query", ...])`` does not reason over the ontologies again. Autouse for the
  command-line tests (``tests/commands/conftest.py``); ask for it by name elsewhere. The doctests of
  ``kcf/`` get the same loader under the name ``load_knowledge_base``.
- ``XDG_CACHE_HOME`` points into a folder of this session (set before anything imports kcf), so no test
  writes into the user's cache (the knowledge-base closures above all). One exception: its ``kcf/java`` is a
  link to the user's Java tool cache, which ``kcf validate`` fills anyway and which is safe to share (a
  build's folder is named by the hash of its sources and appears by one rename), so the tools are compiled
  once per machine, not once per session (javac: about 7 s of CPU).
- ``reused_jvms`` (autouse, the session): each Java tool keeps one JVM for all the validations of the session
  (:func:`kcf.validate.jvm.reused_jvms`); a JVM's start-up and class loading cost more CPU than most of
  the corpus cases' checks. Tests of the one-JVM-a-run path leave the block themselves (``one_jvm_per_run``).
- ``ray_instance``: one local Ray instance (two CPUs) for every test that runs on Ray, started by kcf's own
  ``RayBackend`` at the first such test and shut down after the last one (counted at collection), so Ray
  starts once a session (about 5 s of CPU in this process and its children, as much again in the processes
  Ray does not reap), and does not idle through the rest of the session. A backend made while it is up
  uses it (``RayBackend`` starts no instance when Ray is initialised). Under xdist, a test on Ray starts and
  stops its own (a worker cannot know which tests it will be sent).
"""

from __future__ import annotations

import gc
import importlib
import os
import shutil
import signal
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

#: Where code looks ``load_knowledge_base`` up: its module (the commands, the plan, the mapping check and
#: ``kcf simulate`` import it from there when they run), the package, and modules that import it at their top.
LOADER_LOOKUPS = (
    "kcf.semantic.oitm",
    "kcf.semantic",
    "kcf.commands.oitm",
    "kcf.experiment.simulate",
    "kcf.experiment.bench",
)

PRIVATE_CACHE = pytest.StashKey[Path]()
SHARED_RAY = pytest.StashKey["SharedRay"]()


def pytest_configure(config: pytest.Config) -> None:
    """Point XDG_CACHE_HOME at a fresh folder before collection imports kcf (the Java tool cache reads it
    at import; subprocesses started by the tests inherit it), let Python write bytecode, and register the
    session knowledge."""
    write_bytecode()
    if PRIVATE_CACHE not in config.stash:
        java_cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "kcf" / "java"
        config.stash[PRIVATE_CACHE] = Path(tempfile.mkdtemp(prefix="kcf-tests-cache-"))
        os.environ["XDG_CACHE_HOME"] = str(config.stash[PRIVATE_CACHE])
        share_java_cache(java_cache, config.stash[PRIVATE_CACHE] / "kcf" / "java")
        config.pluginmanager.register(SessionKnowledge(), "kcf-session-knowledge")
        config.stash[SHARED_RAY] = SharedRay()


def write_bytecode() -> None:
    """Python writes the ``.pyc`` files of kcf and of the tests (in their ``__pycache__``, git-ignored), in
    this process and in the subprocesses it starts, even where the environment sets PYTHONDONTWRITEBYTECODE
    (this machine's does): otherwise every collection and every ``kcf`` subprocess (servers, pushers, Ray
    workers, signal tests) compiles kcf and the tests again, about 6 s a collection and 0.3 s a process."""
    sys.dont_write_bytecode = False
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)


def share_java_cache(user_java_cache: Path, private_java_cache: Path) -> None:
    """Link the private cache's ``kcf/java`` to the user's (see the module docstring); if the user's cannot
    be made, the tools are compiled into the private cache."""
    try:
        user_java_cache.mkdir(parents=True, exist_ok=True)
        private_java_cache.parent.mkdir(parents=True, exist_ok=True)
        private_java_cache.symlink_to(user_java_cache, target_is_directory=True)
    except OSError:
        pass


@pytest.fixture(scope="session", autouse=True)
def reused_jvms() -> Iterator[Any]:
    """Every Java tool keeps one JVM for the whole session (see the module docstring)."""
    from kcf.validate.jvm import reused_jvms

    with reused_jvms() as pool:
        yield pool


@pytest.fixture
def one_jvm_per_run(reused_jvms: Any) -> Iterator[None]:
    """Within the test, every Java tool run starts a JVM of its own, as outside a ``reused_jvms`` block."""
    from kcf.validate.jvm import one_jvm_per_run

    with one_jvm_per_run():
        yield


class SharedRay:
    """The session's local Ray instance (``ray_instance``), up while a test that runs on Ray remains.

    ``kept_sigterm``: whether the SIGTERM handler ``kcf run`` installs (Ctrl-C's) was still in place after
    kcf started the instance (``ray.init`` replaces it with its own); None if Ray was up already."""

    def __init__(self) -> None:
        self.users = 0  # the tests left to run that ask for it (0: shut down after each)
        self.backend: Any = None
        self.kept_sigterm: bool | None = None

    def acquire(self) -> SharedRay:
        if self.backend is None:
            ray = pytest.importorskip("ray")
            from kcf.experiment.backends import RayBackend

            def as_kcf_run_does(signum: int, frame: Any) -> None:
                raise KeyboardInterrupt

            previous = signal.signal(signal.SIGTERM, as_kcf_run_does)
            try:
                fresh = not ray.is_initialized()
                self.backend = RayBackend(jobs=2)  # ray.init with kcf's options, as `kcf run --backend ray`
                self.kept_sigterm = signal.getsignal(signal.SIGTERM) is as_kcf_run_does if fresh else None
            finally:
                signal.signal(signal.SIGTERM, previous)
        return self

    def release(self) -> None:
        self.users -= 1
        if self.users <= 0:
            self.stop()

    def stop(self) -> None:
        if self.backend is not None:
            self.backend.close()  # an instance the backend started: ray.shutdown
            self.backend = None


def pytest_collection_finish(session: pytest.Session) -> None:
    """Count the tests that ask for ``ray_instance`` (after -k and -m), so the last one shuts Ray down.

    An xdist worker collects every test but runs those it is sent: there each test has Ray to itself (none
    idles in a worker until its session ends)."""
    shared = session.config.stash.get(SHARED_RAY, None)
    if shared is not None and not hasattr(session.config, "workerinput"):
        shared.users = sum("ray_instance" in getattr(item, "fixturenames", ()) for item in session.items)
    lighter_garbage_collection()


def lighter_garbage_collection() -> None:
    """Leave what collection made (the modules, the test items: about a million objects, alive until the
    end) out of Python's full garbage collections, and run those a tenth as often: each one walks every
    object the session holds, about 0.5 s late in a session, 32 of them in a serial run (16 s of CPU; 8 s
    after this). Garbage is still collected; only its oldest generation waits longer."""
    gc.collect()
    gc.freeze()
    young, middle, _ = gc.get_threshold()
    gc.set_threshold(young, middle, 100)


@pytest.fixture
def ray_instance(pytestconfig: pytest.Config) -> Iterator[SharedRay]:
    """The session's local Ray instance (see the module docstring); skips the test without Ray."""
    shared = pytestconfig.stash[SHARED_RAY].acquire()
    try:
        yield shared
    finally:
        shared.release()


def pytest_unconfigure(config: pytest.Config) -> None:
    if SHARED_RAY in config.stash:
        config.stash[SHARED_RAY].stop()
    if PRIVATE_CACHE in config.stash:
        shutil.rmtree(config.stash[PRIVATE_CACHE], ignore_errors=True)


@pytest.fixture(scope="session")
def user_cache(pytestconfig: pytest.Config) -> Path:
    """The session's private XDG_CACHE_HOME."""
    return pytestconfig.stash[PRIVATE_CACHE]


class ShippedKnowledge:
    """The knowledge bases of the shipped ontologies, each reasoner's loaded at first use, once a session."""

    def __init__(self) -> None:
        from kcf.semantic.oitm import load_knowledge_base

        self.load = load_knowledge_base  # the real loader, kept before any test patches the name
        self._bases: dict[str, Any] = {}

    def get(self, reasoner: str = "owlrl") -> Any:
        if reasoner not in self._bases:
            base = self.load(None, reasoner)
            if reasoner == "owlrl":  # the default: every test resolving a shipped pair finds it resolved
                base.resolve_all()
            self._bases[reasoner] = base
        return self._bases[reasoner]

    def loader(self, ontology_dir: Path | str | None = None, reasoner: str = "owlrl", **options: Any) -> Any:
        """Stands in for ``load_knowledge_base``: the session's base for the shipped folder (a ``cache_dir``
        makes no difference to what is loaded, so it is ignored there), a real load for any other."""
        from kcf.paths import ONTOLOGY_DIR

        shipped = ontology_dir is None or Path(ontology_dir).resolve() == ONTOLOGY_DIR.resolve()
        if shipped and not {key: value for key, value in options.items() if key != "cache_dir"}:
            return self.get(reasoner)
        return self.load(ontology_dir, reasoner, **options)


class SessionKnowledge:
    """A plugin rather than conftest fixtures, so the doctests in ``kcf/`` (outside ``tests/``) see it too."""

    @pytest.fixture(scope="session")
    @classmethod
    def shipped_knowledge(cls) -> ShippedKnowledge:
        return ShippedKnowledge()

    @pytest.fixture(autouse=True)
    @classmethod
    def _doctests_share_the_session_knowledge(cls, request: pytest.FixtureRequest) -> None:
        """A doctest's ``load_knowledge_base()`` of the shipped folder is the session's (the same result)."""
        if isinstance(request.node, pytest.DoctestItem):
            namespace = request.getfixturevalue("doctest_namespace")
            namespace["load_knowledge_base"] = request.getfixturevalue("shipped_knowledge").loader


@pytest.fixture(scope="session")
def kb(shipped_knowledge: ShippedKnowledge) -> Any:
    """The shipped ontologies closed under the default reasoner (owlrl), every mapping resolved."""
    return shipped_knowledge.get("owlrl")


@pytest.fixture(scope="session")
def none_kb(shipped_knowledge: ShippedKnowledge) -> Any:
    """The shipped ontologies as asserted, without reasoning."""
    return shipped_knowledge.get("none")


@pytest.fixture(scope="session")
def hermit_kb(shipped_knowledge: ShippedKnowledge) -> Any:
    """The shipped ontologies closed under HermiT (owlready2, a JVM)."""
    return shipped_knowledge.get("hermit")


@pytest.fixture
def shared_kb_loader(shipped_knowledge: ShippedKnowledge) -> Iterator[Callable[..., Any]]:
    """``load_knowledge_base`` answers from the session for the shipped folder, where the code looks it up.

    A module of LOADER_LOOKUPS not imported yet is not imported here (kcf.experiment.simulate brings numba):
    if the test imports it, it binds the stand-in, which is put back to the real loader afterwards."""
    loader = shipped_knowledge.loader
    with pytest.MonkeyPatch.context() as patch:
        for name in LOADER_LOOKUPS[:2]:  # where the others import it from
            patch.setattr(importlib.import_module(name), "load_knowledge_base", loader)
        for name in LOADER_LOOKUPS[2:]:
            if hasattr(sys.modules.get(name), "load_knowledge_base"):
                patch.setattr(sys.modules[name], "load_knowledge_base", loader)
        yield loader
    for name in LOADER_LOOKUPS[2:]:
        module = sys.modules.get(name)
        if module is not None and getattr(module, "load_knowledge_base", None) == loader:
            module.load_knowledge_base = shipped_knowledge.load


@pytest.fixture(scope="session")
def finished_runs(tmp_path_factory: pytest.TempPathFactory, kb: Any) -> Path:
    """Two tiny finished runs, ``different_state_space`` and ``self_transfer`` (2 seeds of 30 episodes, the
    source too, a 10-episode window), under one folder with their knowledge store; written in that order, so
    a report must reorder them. Read only: a test that damages a run copies it first."""
    from kcf.experiment.runner import run_experiments
    from kcf.paths import EXPERIMENT_DIR
    from tests.experiment.runs import plan_of

    root = tmp_path_factory.mktemp("finished-runs")
    plans = [
        plan_of(kb, EXPERIMENT_DIR / f"{name}.yaml", episodes=30, source_episodes=30)
        for name in ("different_state_space", "self_transfer")
    ]
    run_experiments(plans, [root / plan.name for plan in plans], jobs=1)
    return root
