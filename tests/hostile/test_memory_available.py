"""Memory checks against what is available now, not what is installed (issue 13, sections 3 and 6).

The figures are passed in or the reader is replaced: no test allocates more than a few kilobytes.
"""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from kcf.cli import main
from kcf.config import GameConfig, LearningConfig
from kcf.errors import ConfigError, ExitStatus
from kcf.sim import learner, memory
from kcf.sim.learner import HunterSetup, learn
from kcf.sim.memory import Memory, available_memory
from tests.sim.sim_specs import agent, task

GIB = 2**30


def fake_memory(monkeypatch, available: int) -> None:
    """Report ``available`` bytes, and make any numpy array over 64 MiB fail the test instead of allocating
    (so that these tests stay harmless where the check is missing)."""
    figure = Memory(available, "MemAvailable in /proc/meminfo")
    monkeypatch.setattr(memory, "available_memory", lambda: figure)
    for name in ("full", "zeros"):
        monkeypatch.setattr(learner.np, name, _small_only(getattr(np, name)))


def _small_only(allocate):
    def guarded(shape, *args, **kwargs):
        if int(np.prod(shape)) * 8 > 64 * 2**20:
            raise AssertionError(f"an array of shape {shape} was allocated")
        return allocate(shape, *args, **kwargs)

    return guarded


def test_meminfo_gives_memavailable_not_memtotal(tmp_path):
    meminfo = tmp_path / "meminfo"
    meminfo.write_text("MemTotal:       24641536 kB\nMemFree:  1000 kB\nMemAvailable:   20971520 kB\n")
    assert memory._meminfo(meminfo) == Memory(20 * GIB, "MemAvailable in /proc/meminfo")
    meminfo.write_text("MemTotal: 24641536 kB\n")  # a kernel older than 3.14
    assert memory._meminfo(meminfo) is None


def test_a_cgroup_limit_counts_its_usage_but_not_its_page_cache(tmp_path):
    (tmp_path / "memory.max").write_text(f"{8 * GIB}\n")
    (tmp_path / "memory.current").write_text(f"{5 * GIB}\n")
    (tmp_path / "memory.stat").write_text(f"anon 123\ninactive_file {2 * GIB}\n")
    room = memory._cgroup_room(tmp_path)
    assert room is not None and room.available == 5 * GIB and "8.0 GiB" in room.source


def test_an_unlimited_cgroup_is_no_limit(tmp_path):
    (tmp_path / "memory.max").write_text("max\n")
    (tmp_path / "memory.current").write_text("100\n")
    v1 = tmp_path / "memory"
    v1.mkdir()
    (v1 / "memory.limit_in_bytes").write_text("9223372036854771712\n")
    (v1 / "memory.usage_in_bytes").write_text("1637670912\n")
    assert memory._cgroup_room(tmp_path) is None


def test_the_smaller_of_the_figures_is_what_is_available(monkeypatch):
    monkeypatch.setattr(memory, "_meminfo", lambda path: Memory(20 * GIB, "MemAvailable in /proc/meminfo"))
    monkeypatch.setattr(memory, "_cgroup_room", lambda root: Memory(3 * GIB, "the container's memory limit"))
    assert available_memory() == Memory(3 * GIB, "the container's memory limit")


def test_the_margin_is_a_tenth_and_at_least_512_mib():
    assert Memory(20 * GIB, "x").usable == 18 * GIB
    assert Memory(GIB, "x").usable == GIB // 2
    assert Memory(100, "x").usable == 0


def test_4v1_on_7x7_is_refused_against_the_available_memory_before_numpy_allocates(monkeypatch):
    # 49 * 50**4 states * 5 actions * 4 hunters * 4 bytes = 22.8 GiB: less than the 23.5 GiB installed on the
    # machine of the issue, more than the 21 GiB available there
    fake_memory(monkeypatch, 21 * GIB)
    hunters = [HunterSetup(agent("hunter1"))] * 4
    with pytest.raises(ConfigError) as caught:
        learn(task(4), hunters, agent("prey"), GameConfig(grid_size=7), LearningConfig(), 10, seed=0)
    message = str(caught.value)
    assert "4v1 on a 7x7 grid" in message and "22.8 GiB" in message
    assert "21.0 GiB is available (MemAvailable in /proc/meminfo)" in message and "18.9 GiB" in message
    assert caught.value.element == "grid_size"


def test_a_small_run_is_refused_when_nothing_is_available(monkeypatch):
    fake_memory(monkeypatch, 100 * 2**10)
    hunters = [HunterSetup(agent("hunter1")), HunterSetup(agent("hunter2"))]
    with pytest.raises(ConfigError, match=r"need .*; 100\.0 KiB is available"):
        learn(task(2), hunters, agent("prey"), GameConfig(grid_size=3), LearningConfig(), 5, seed=0)


def test_the_curve_of_many_episodes_counts_too(monkeypatch):
    fake_memory(monkeypatch, 2 * GIB)
    hunters = [HunterSetup(agent("hunter1")), HunterSetup(agent("hunter2"))]
    with pytest.raises(ConfigError, match=r"a curve of 1,000,000,000 episodes need 7\.5 GiB") as caught:
        learn(task(2), hunters, agent("prey"), GameConfig(grid_size=3), LearningConfig(), 10**9, seed=0)
    assert caught.value.element == "episodes"


def test_a_small_run_still_learns_when_memory_suffices(monkeypatch):
    fake_memory(monkeypatch, 4 * GIB)
    hunters = [HunterSetup(agent("hunter1")), HunterSetup(agent("hunter2"))]
    result = learn(task(2), hunters, agent("prey"), GameConfig(grid_size=3), LearningConfig(), 3, seed=0)
    assert result.steps.shape == (3,) and result.q_tables[0].dtype == np.float32


def test_a_memory_error_anywhere_is_one_line_and_exit_2(monkeypatch, capsys):
    def exhausted(args: argparse.Namespace) -> int:
        raise MemoryError("Unable to allocate 7.28 TiB for an array with shape (1000000000000,)")

    parser = argparse.ArgumentParser(prog="kcf")
    parser.add_argument("--version", action="store_true")
    parser.add_subparsers(dest="command").add_parser("report").set_defaults(handler=exhausted)
    monkeypatch.setattr("kcf.cli.shared_parser", lambda: parser)
    assert main(["report"]) == ExitStatus.ERROR
    err = capsys.readouterr().err
    assert err.startswith("kcf report: error: out of memory (Unable to allocate 7.28 TiB")
    assert "Traceback" not in err and len(err.splitlines()) == 2
