"""The Java tool cache of ``kcf validate`` (kcf.validate.java.compile_tool): concurrent first use by several
processes, and builds of another version of a tool that another checkout may still be running.

A tiny Java source stands in for the real tools (the mechanism is the same; javac on it takes about a second).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from kcf.validate import java, jvm
from tests import subprocess_environment

pytestmark = pytest.mark.skipif(
    not all(java.shutil.which(tool) for tool in ("java", "javac")), reason="needs a JDK"
)

@pytest.fixture(autouse=True)
def quick_jvms(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every JVM of these tests (javac above all, here and in the builder processes) with the client JIT
    and one GC thread: half javac's CPU on a tiny source (about 0.8 s instead of 1.6 s), the same classes."""
    flags = [os.environ.get("JAVA_TOOL_OPTIONS"), "-XX:TieredStopAtLevel=1 -XX:+UseSerialGC"]
    monkeypatch.setenv("JAVA_TOOL_OPTIONS", " ".join(filter(None, flags)))


HELLO = 'public class Hello { public static void main(String[] a) { System.out.println("hello %s"); } }\n'

COMPILE_WHEN_TOLD = """
import sys, time
from pathlib import Path
from kcf.validate.java import compile_tool
source, cache, go = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
while not go.exists():
    time.sleep(0.005)
tool = compile_tool(source, (), cache)
print(tool.classpath[0])
"""


def write_source(folder: Path, version: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    source = folder / "Hello.java"
    source.write_text(HELLO % version, encoding="utf-8")
    return source


def run_tool(tool: java.JavaTool) -> str:
    return subprocess.run(tool.command([]), capture_output=True, text=True, check=True).stdout.strip()


@pytest.mark.slow  # javac
def test_concurrent_first_use_compiles_one_complete_build(tmp_path: Path) -> None:
    source, cache, go = write_source(tmp_path / "src", "v1"), tmp_path / "cache", tmp_path / "go"
    processes = [
        subprocess.Popen(
            [sys.executable, "-c", COMPILE_WHEN_TOLD, str(source), str(cache), str(go)],
            env=subprocess_environment(),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)  # a race needs two (each javac costs about 1.5 s of CPU)
    ]
    time.sleep(0.5)  # let both start and wait at the line
    go.touch()
    results = [process.communicate(timeout=120) for process in processes]
    assert [process.returncode for process in processes] == [0, 0], results
    folders = {out.strip() for out, _ in results}
    assert len(folders) == 1  # both use the same build
    (build,) = folders
    assert sorted(os.listdir(cache)) == [Path(build).name]  # no scratch folder left behind
    assert sorted(os.listdir(build)) == ["Hello.class"]
    assert run_tool(java.compile_tool(source, (), cache)) == "hello v1"


@pytest.mark.slow  # javac
def test_a_build_of_another_version_survives_while_in_use(tmp_path: Path) -> None:
    cache = tmp_path / "cache"
    old = java.compile_tool(write_source(tmp_path / "old", "old"), (), cache)
    new = java.compile_tool(write_source(tmp_path / "new", "new"), (), cache)
    # another checkout may still run the old version: both builds stay and both run
    assert (run_tool(old), run_tool(new)) == ("hello old", "hello new")
    # unused for longer than STALE_AFTER_S, the old build goes at the next compile of the tool
    long_ago = time.time() - java.STALE_AFTER_S - 60
    os.utime(old.classpath[0], (long_ago, long_ago))
    java.compile_tool(write_source(tmp_path / "new", "new"), (), cache)
    assert sorted(os.listdir(cache)) == [Path(new.classpath[0]).name]


@pytest.mark.slow  # javac
def test_a_compile_error_names_the_source_and_leaves_no_scratch(tmp_path: Path) -> None:
    source = tmp_path / "Hello.java"
    source.write_text("public class Hello { oops }\n", encoding="utf-8")
    cache = tmp_path / "cache"
    with pytest.raises(java.KcfError, match="cannot compile Hello.java") as raised:
        java.compile_tool(source, (), cache)
    assert raised.value.file == str(source)
    assert os.listdir(cache) == []


def test_an_unwritable_cache_is_a_clear_error(tmp_path: Path) -> None:
    blocker = tmp_path / "cache"
    blocker.write_text("a file where the cache folder should be\n", encoding="utf-8")
    with pytest.raises(java.KcfError, match="cannot create the Java tool cache") as raised:
        java.compile_tool(write_source(tmp_path / "src", "v1"), (), blocker / "java")
    assert raised.value.hint == "set XDG_CACHE_HOME to a writable folder"


@pytest.mark.slow  # a Python subprocess
def test_the_cache_follows_xdg_cache_home(tmp_path: Path) -> None:
    code = "from kcf.validate.java import DEFAULT_CACHE; print(DEFAULT_CACHE)"
    environment = subprocess_environment(XDG_CACHE_HOME=str(tmp_path))
    out = subprocess.run(
        [sys.executable, "-c", code], env=environment, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == str(tmp_path / "kcf" / "java")


def test_a_tool_printing_broken_json_is_a_clear_error() -> None:
    process = subprocess.Popen(
        [sys.executable, "-c", "print('{\"kind\": \"violation\", oops')"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    with pytest.raises(java.KcfError, match="OWL API profile check printed a line that is not JSON"):
        jvm.collect(jvm.OneShot(process), "OWL API profile check")
