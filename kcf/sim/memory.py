"""How much memory this process may still use, to refuse a run that cannot fit before it allocates.

:func:`available_memory` reads what is actually available, not what is installed: ``MemAvailable`` of
``/proc/meminfo`` (free memory plus the page cache the kernel can reclaim), lowered to what a container's
cgroup limit still allows; on systems without them, the free physical pages (``sysconf``). A check keeps a
margin (:data:`MARGIN_FRACTION` of it, at least :data:`MARGIN_MIN_BYTES`) for the interpreter, the compiled
kernel and everything else running. :func:`shortfall` names every figure, so the message tells the user how
far off the run is.

>>> memory = Memory(available=8 * 2**30, source="MemAvailable in /proc/meminfo")
>>> format_bytes(memory.usable)
'7.2 GiB'
>>> shortfall(16 * 2**30, "the Q-tables", memory)
'the Q-tables need 16.0 GiB; 8.0 GiB is available (MemAvailable in /proc/meminfo), 7.2 GiB after a 10% margin'
>>> shortfall(2**30, "the Q-tables", memory) is None
True
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

MARGIN_FRACTION = 0.10
"""Share of the available memory a check leaves alone (other processes, fragmentation, numpy temporaries)."""
MARGIN_MIN_BYTES = 512 * 2**20
"""The smallest margin: a worker's interpreter, numpy and the compiled kernel take about 250 MiB."""
UNLIMITED = 2**60
"""A cgroup limit at or above this is "no limit" (cgroup v1 writes 2**63 rounded to a page)."""


@dataclass(frozen=True)
class Memory:
    """Memory available to this process, in bytes, and where the figure was read."""

    available: int
    source: str

    @property
    def usable(self) -> int:
        """What a run may take: the available memory minus the margin."""
        margin = max(MARGIN_MIN_BYTES, int(self.available * MARGIN_FRACTION))
        return max(0, self.available - margin)


def format_bytes(n_bytes: float) -> str:
    """``n_bytes`` in the largest binary unit that keeps it >= 1 (``'22.8 GiB'``, ``'512 B'``)."""
    for unit, size in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if abs(n_bytes) >= size:
            return f"{n_bytes / size:.1f} {unit}"
    return f"{int(n_bytes)} B"


def shortfall(n_bytes: int, what: str, memory: Memory | None) -> str | None:
    """The message saying that ``what`` (needing ``n_bytes``) does not fit, or None when it fits or the
    available memory is unknown."""
    if memory is None or n_bytes <= memory.usable:
        return None
    return (
        f"{what} need {format_bytes(n_bytes)}; {format_bytes(memory.available)} is available "
        f"({memory.source}), {format_bytes(memory.usable)} after a {MARGIN_FRACTION:.0%} margin"
    )


def available_memory() -> Memory | None:
    """The memory this process may still use (see the module docstring); None when it cannot be read."""
    found = [m for m in (_meminfo(Path("/proc/meminfo")), _cgroup_room(Path("/sys/fs/cgroup"))) if m]
    if not found:
        found = [m for m in [_free_pages()] if m]
    return min(found, key=lambda m: m.available) if found else None


def _meminfo(path: Path) -> Memory | None:
    """``MemAvailable`` of ``/proc/meminfo`` (Linux 3.14 and later)."""
    try:
        for line in path.read_text(encoding="ascii").splitlines():
            name, _, value = line.partition(":")
            if name == "MemAvailable":
                return Memory(int(value.split()[0]) * 1024, "MemAvailable in /proc/meminfo")
    except (OSError, ValueError, IndexError):
        return None
    return None


def _read_int(path: Path) -> int | None:
    try:
        text = path.read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError):
        return None
    return int(text) if text.isdigit() else None


def _inactive_file(stat: Path) -> int:
    """Reclaimable page cache of a cgroup (``inactive_file`` of ``memory.stat``), 0 when unknown."""
    try:
        for line in stat.read_text(encoding="ascii").splitlines():
            name, _, value = line.partition(" ")
            if name in ("inactive_file", "total_inactive_file") and value.strip().isdigit():
                return int(value)
    except (OSError, UnicodeDecodeError):
        return 0
    return 0


def _cgroup_room(root: Path) -> Memory | None:
    """What the container's memory cgroup still allows: its limit minus its usage (page cache not counted);
    cgroup v2 (``memory.max``) or v1 (``memory/memory.limit_in_bytes``), None without a limit."""
    for directory, limit_name, usage_name in (
        (root, "memory.max", "memory.current"),
        (root / "memory", "memory.limit_in_bytes", "memory.usage_in_bytes"),
    ):
        limit, usage = _read_int(directory / limit_name), _read_int(directory / usage_name)
        if limit is None or usage is None or limit >= UNLIMITED:
            continue
        used = max(0, usage - _inactive_file(directory / "memory.stat"))
        return Memory(max(0, limit - used), f"the container's memory limit {format_bytes(limit)}")
    return None


def _free_pages() -> Memory | None:
    """Free physical pages (``sysconf``): where neither /proc/meminfo nor a cgroup can be read."""
    try:
        return Memory(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES"), "free physical memory")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return None
