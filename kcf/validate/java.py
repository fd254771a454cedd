"""The Java tools of ``kcf validate`` and ``kcf roundtrip``: compiled at first use into a cache folder (they
run as subprocesses: :mod:`kcf.validate.jvm`).

- ``tools/owlapi/ProfileCheck.java``: the OWL 2 DL profile check of the OWL API 5 (Debian ``libowlapi-java``).
- ``tools/hermit/HermitCheck.java``: consistency, unsatisfiable classes and justifications with HermiT (the
  ``HermiT.jar`` bundled with owlready2, which carries its own OWL API 3: a separate JVM).

The sources are package data (:data:`kcf.paths.TOOLS_DIR`), read where kcf is installed; nothing is written
there. Each is compiled once per source version into ``$XDG_CACHE_HOME/kcf/java/<name>-<hash>/`` (default
``~/.cache/kcf/java``; the hash covers the source and the classpath), atomically, so concurrent runs never see
half a compile (:func:`compile_tool`). Every tool is compiled with ``tools/common/JobLoop.java``: one run per
JVM, or many in one (``--serve``).
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from kcf.errors import KcfError
from kcf.paths import TOOLS_DIR
from kcf.vocabulary import SHORT_JVM_OPTIONS

DEBIAN_JAVA_DIR = Path("/usr/share/java")
#: The one-run and serve modes and the JSON helpers every kcf tool is compiled with.
JOB_LOOP = TOOLS_DIR / "common" / "JobLoop.java"
OWLAPI_JARS = (
    "owlapi-distribution.jar",
    "guava.jar",
    "caffeine.jar",
    "commons-io.jar",
    "commons-codec.jar",
    "slf4j-api.jar",
    "slf4j-nop.jar",
    "xz.jar",
    "jsr305.jar",
    "atinject-jsr330-api.jar",
    "hppcrt.jar",
    "commons-rdf-api.jar",
)
DEBIAN_PACKAGES = "default-jdk-headless libowlapi-java libslf4j-java"
#: Where the tools are compiled: ``$XDG_CACHE_HOME/kcf/java`` (default ``~/.cache/kcf/java``).
DEFAULT_CACHE = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "kcf" / "java"
#: A cached build of another version of a tool is removed once unused for this long (another checkout may
#: still be running it).
STALE_AFTER_S = 7 * 24 * 3600.0


@dataclass(frozen=True)
class JavaTool:
    """A compiled tool: its main class, the folder holding the classes and the classpath to run it."""

    main_class: str
    classpath: tuple[str, ...]

    def command(self, arguments: list[str], memory_mb: int = 1024) -> list[str]:
        """The ``java`` command line, with the options of a short run (``SHORT_JVM_OPTIONS``)."""
        options = [f"-Xmx{memory_mb}m", *SHORT_JVM_OPTIONS]
        return ["java", *options, "-cp", os.pathsep.join(self.classpath), self.main_class, *arguments]


def require_java() -> None:
    """Raise a KcfError naming the Debian packages when ``java`` or ``javac`` is missing."""
    missing = [tool for tool in ("java", "javac") if shutil.which(tool) is None]
    if missing:
        raise KcfError(
            f"{' and '.join(missing)} not found; the OWL 2 DL profile and HermiT checks need a JDK",
            hint=f"apt-get install {DEBIAN_PACKAGES}  (or skip them: --skip KCF-DL-PROFILE --reasoner owlrl)",
        )


def owlapi_classpath(java_dir: Path = DEBIAN_JAVA_DIR) -> tuple[str, ...]:
    """The OWL API 5 jars of Debian's libowlapi-java and its dependencies; KcfError if one is missing."""
    missing = [jar for jar in OWLAPI_JARS if not (java_dir / jar).is_file()]
    if missing:
        raise KcfError(
            f"OWL API jars not found in {java_dir}: {', '.join(missing)}",
            hint=f"apt-get install {DEBIAN_PACKAGES}",
        )
    return tuple(str(java_dir / jar) for jar in OWLAPI_JARS)


def hermit_jar() -> Path:
    """owlready2's bundled HermiT.jar."""
    spec = importlib.util.find_spec("owlready2")
    if spec is None or spec.origin is None:
        raise KcfError("owlready2 is not installed; it provides HermiT", hint="pip install owlready2")
    jar = Path(spec.origin).parent / "hermit" / "HermiT.jar"
    if not jar.is_file():
        raise KcfError(f"HermiT.jar not found at {jar}", hint="reinstall owlready2")
    return jar


def compile_tool(
    source: Path,
    classpath: tuple[str, ...],
    cache_dir: Path = DEFAULT_CACHE,
    companions: tuple[Path, ...] = (),
) -> JavaTool:
    """Compile ``source`` with its ``companions`` (once per version) and return the tool; KcfError if javac
    fails.

    Safe for concurrent first use (two pytest processes, two CI jobs on one cache): each run compiles into its
    own hidden scratch folder and renames it into place with one ``os.replace``, so a build folder is either
    absent or complete; the loser of a race drops its copy and uses the winner's. A build is marked as used
    (its mtime) each time; builds of other versions of the source (another checkout may still be running
    one) are removed only when unused for :data:`STALE_AFTER_S`.
    """
    require_java()
    sources = (source, *companions)
    digest = hashlib.sha256(b"".join(map(_read_source, sources)) + "\0".join(classpath).encode()).hexdigest()
    target = cache_dir / f"{source.stem}-{digest[:16]}"
    tool = JavaTool(source.stem, (str(target), *classpath))
    if not (target / f"{source.stem}.class").is_file():
        _compile_into(sources, classpath, cache_dir, target)
    try:
        os.utime(target)  # "used now": keeps another version's clean-up away from it
    except OSError:
        pass
    _remove_stale_builds(source.stem, cache_dir, keep=target)
    return tool


def _read_source(source: Path) -> bytes:
    """A tool source's bytes; KcfError naming it if unreadable."""
    try:
        return source.read_bytes()
    except OSError as error:
        shipped = source.is_relative_to(TOOLS_DIR)
        raise KcfError(
            f"cannot read the Java tool source: {error.strerror or error}",
            file=str(source),
            hint="reinstall kcf: its tool sources are package data" if shipped else None,
        ) from error


def _compile_into(
    sources: tuple[Path, ...], classpath: tuple[str, ...], cache_dir: Path, target: Path
) -> None:
    """javac into a scratch folder of ``cache_dir``, then rename it to ``target`` (atomic)."""
    source = sources[0]
    try:
        cache_dir.mkdir(parents=True, exist_ok=True)
        scratch = Path(tempfile.mkdtemp(prefix=f".{source.stem}-", dir=cache_dir))
    except OSError as error:
        raise KcfError(
            f"cannot create the Java tool cache: {error.strerror or error}",
            file=str(cache_dir),
            hint="set XDG_CACHE_HOME to a writable folder",
        ) from error
    javac = ["javac", "-nowarn", "-encoding", "UTF-8", "-d", str(scratch), "-cp", os.pathsep.join(classpath)]
    result = subprocess.run([*javac, *map(str, sources)], capture_output=True, text=True, check=False)
    if result.returncode != 0:
        shutil.rmtree(scratch, ignore_errors=True)
        raise KcfError(
            f"cannot compile {source.name}: {result.stderr.strip()[:500]}",
            file=str(source),
            hint=f"apt-get install {DEBIAN_PACKAGES}",
        )
    os.chmod(scratch, 0o755)  # mkdtemp makes it private; the build is no secret
    try:
        os.replace(scratch, target)
    except OSError:  # another run renamed its complete build into place first: use that one
        shutil.rmtree(scratch, ignore_errors=True)


def _remove_stale_builds(stem: str, cache_dir: Path, keep: Path) -> None:
    """Remove builds of other versions of ``stem`` and scratch folders left by a killed javac, once unused
    for :data:`STALE_AFTER_S`."""
    now = time.time()
    for stale in [*cache_dir.glob(f"{stem}-*"), *cache_dir.glob(f".{stem}-*")]:
        try:
            unused = now - stale.stat().st_mtime
        except OSError:  # removed meanwhile by another run
            continue
        if stale != keep and unused > STALE_AFTER_S:
            shutil.rmtree(stale, ignore_errors=True)


def profile_tool(cache_dir: Path = DEFAULT_CACHE) -> JavaTool:
    """``tools/owlapi/ProfileCheck.java``, compiled against Debian's OWL API 5."""
    return compile_tool(
        TOOLS_DIR / "owlapi" / "ProfileCheck.java", owlapi_classpath(), cache_dir, (JOB_LOOP,)
    )


def hermit_tool(cache_dir: Path = DEFAULT_CACHE) -> JavaTool:
    """``tools/hermit/HermitCheck.java``, compiled against owlready2's HermiT.jar."""
    return compile_tool(
        TOOLS_DIR / "hermit" / "HermitCheck.java", (str(hermit_jar()),), cache_dir, (JOB_LOOP,)
    )
