"""Learned Q-tables as files: the "knowledge" that agents share (Sec. III-C, Fig. 4).

A file is a NumPy ``.npz`` archive with two entries: ``q_table`` (float32, ``(n_states, n_actions)``) and
``metadata`` (a JSON string) naming what the table belongs to: the agent type and its action IRIs in column
order, the task and its slot IRIs, the grid size and the shape. It may also hold the members of
:data:`OPTIONAL_MEMBERS` (``curve``: the learning curve of the run, read by :mod:`kcf.knowledge.curve`).
Loading checks every one of them against the agent and task it is loaded for, so a table can never be
silently reused with the wrong spaces. Writes are atomic (:func:`kcf.fileio.atomic_write`: a temporary file
in the same directory, then ``os.replace``); no pickle is involved. Only finite values are knowledge: a
table holding NaN or infinity is refused on saving and on loading.

Reading is bounded by what the reader expects, not by what the file claims (:func:`read_npz` and
:func:`read_npy`, also used for seed results and stored curves): only the expected members, each member's size
in the zip directory and its ``.npy`` header (dtype, shape) are checked before a byte of data is inflated or
allocated, so a 1 KB file claiming a 7 TiB array, or a zip bomb, is a :class:`~kcf.errors.KnowledgeError`
naming the file and the member.

>>> import tempfile, pathlib
>>> from kcf.model import ActionSpec, AgentType, StateSlot, TaskSpec
>>> stop = (ActionSpec("urn:a#stop", "stop", "stop", 0, 0, 0),)
>>> hunter = AgentType("urn:a#h", "h", "h", "hunter", stop, "chebyshev", 1)
>>> slots = tuple(StateSlot(f"urn:s#{k}", k, k, i, k, 0) for i, k in enumerate(["self", "hunter", "prey"]))
>>> task = TaskSpec("urn:t#2v1", "2v1", "2v1", 2, 1, slots)
>>> path = pathlib.Path(tempfile.mkdtemp()) / "h.npz"
>>> table = np.zeros((task.n_states(3), 1), dtype=np.float32)
>>> save_q_table(path, table, agent=hunter, task=task, grid_size=3, meta={"episodes": 10})
>>> load_q_table(path, agent=hunter, task=task, grid_size=3).shape
(900, 1)
>>> read_metadata(path)["meta"]
{'episodes': 10}
"""

from __future__ import annotations

import json
import math
import zipfile
import zlib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.lib import format as npy_format
from numpy.typing import NDArray

from kcf.errors import KcfError, KnowledgeError
from kcf.fileio import atomic_write
from kcf.model import AgentType, TaskSpec
from kcf.sim.memory import format_bytes

FORMAT = "kcf-q-table"
VERSION = 1
HEADER_BYTES = 65_536
"""Room for an ``.npy`` header beyond the data (numpy writes about 128 bytes and reads at most 10,000)."""
CURVE_MEMBER = "curve"
"""The member holding the learning curve of the run that learned the table (:mod:`kcf.knowledge.curve`)."""
OPTIONAL_MEMBERS = (CURVE_MEMBER,)
"""Members a Q-table file may hold beside ``q_table`` and ``metadata`` (a table's loading skips them)."""
READ_ERRORS = (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, zlib.error, NotImplementedError)


@dataclass(frozen=True)
class ArraySpec:
    """What one stored array must be, checked from its header before its data is read.

    Attributes:
        dtypes: allowed dtypes as kind and item size (``"f4"``, ``"i8"``), or a kind alone (``"U"``: text).
        shape: the exact shape; None: one dimension of any length.
        max_bytes: most data bytes (default: those of ``shape``; without a shape, the file's size on disk:
            kcf writes uncompressed archives, so a member never inflates beyond the file).
    """

    dtypes: tuple[str, ...]
    shape: tuple[int, ...] | None = None
    max_bytes: int | None = None

    def describe(self) -> str:
        """``float32(900, 5)``, ``int64(n,)``, ``str()``."""
        names = [np.dtype(code).name if code[1:] else "str" for code in self.dtypes]
        return f"{'|'.join(names)}{'(n,)' if self.shape is None else tuple(self.shape)}"


METADATA = ArraySpec(("U",), (), max_bytes=4 * 2**20)  # a JSON text of up to a million characters


def describe(agent: AgentType, task: TaskSpec, grid_size: int) -> dict[str, Any]:
    """What a Q-table of ``agent`` in ``task`` on an N x N grid is: the metadata a file must carry."""
    return {
        "agent": agent.name,
        "agent_iri": agent.iri,
        "actions": [action.iri for action in agent.actions],
        "task": task.name,
        "task_iri": task.iri,
        "slots": [slot.iri for slot in task.slots],
        "grid_size": grid_size,
        "shape": [task.n_states(grid_size), agent.n_actions],
    }


def save_q_table(
    path: str | Path,
    table: NDArray[np.float32],
    *,
    agent: AgentType,
    task: TaskSpec,
    grid_size: int,
    meta: dict[str, Any] | None = None,
    members: Mapping[str, NDArray[Any]] | None = None,
) -> None:
    """Write ``table`` with its metadata (and the :data:`OPTIONAL_MEMBERS` in ``members``) atomically.

    Raises:
        KnowledgeError: the table's shape does not match the agent's and task's spaces, it holds a value that
            is not a finite float32, ``meta`` is not JSON-serialisable, or the file cannot be written.
    """
    path = Path(path)
    description = describe(agent, task, grid_size)
    if list(np.shape(table)) != description["shape"]:
        raise KnowledgeError(
            f"table shape {tuple(np.shape(table))} does not fit {agent.name} in {task.name} on a "
            f"{grid_size}x{grid_size} grid {tuple(description['shape'])}",
            file=str(path),
        )
    with np.errstate(over="ignore"):  # a float64 beyond float32's range becomes inf: refused just below
        values = np.ascontiguousarray(table, dtype=np.float32)
    _check_finite(values, path)
    try:
        text = json.dumps(
            {"format": FORMAT, "version": VERSION, **description, "meta": meta or {}}, allow_nan=False
        )
    except (TypeError, ValueError) as err:
        raise KnowledgeError(f"metadata is not JSON-serialisable: {err}", file=str(path)) from None

    extra = dict(members or {})
    if set(extra) - set(OPTIONAL_MEMBERS):
        raise KnowledgeError(f"a Q-table file holds no member {sorted(extra)}", file=str(path))

    def write(stream: IO[bytes]) -> None:
        np.savez(stream, q_table=values, metadata=np.array(text), **extra)

    try:
        atomic_write(path, write, binary=True)
    except OSError as err:
        raise KnowledgeError(f"cannot write the Q-table: {err.strerror or err}", file=str(path)) from None


def _check_finite(table: NDArray[np.float32], path: Path) -> None:
    """A KnowledgeError when ``table`` holds NaN or infinity (eq. 3 and eq. 8 would silently go wrong)."""
    bad = np.size(table) - int(np.count_nonzero(np.isfinite(table)))
    if bad:
        raise KnowledgeError(f"the Q-table holds {bad} value(s) that are NaN or infinite", file=str(path))


def _open_metadata(path: Path) -> dict[str, Any]:
    """The metadata of a Q-table file, its member names checked (the table itself is not read)."""
    if not path.is_file():
        raise KnowledgeError("no such Q-table file", file=str(path))
    text = read_npz(
        path, {"metadata": METADATA}, what="kcf Q-table", allowed=("q_table",), optional=OPTIONAL_MEMBERS
    )["metadata"]
    try:
        metadata = json.loads(str(text))
    except (ValueError, RecursionError) as err:
        raise KnowledgeError(f"cannot read the Q-table's metadata: {err}", file=str(path)) from None
    if not isinstance(metadata, dict) or metadata.get("format") != FORMAT:
        raise KnowledgeError(f"metadata is not of format {FORMAT!r}", file=str(path))
    return metadata


def read_npz(
    path: Path,
    specs: Mapping[str, ArraySpec],
    *,
    what: str,
    allowed: Iterable[str] = (),
    error: type[KcfError] = KnowledgeError,
    optional: Iterable[str] = (),
) -> dict[str, NDArray[Any]]:
    """The arrays ``specs`` names from the ``.npz`` file ``path``, each checked against its spec first.

    The archive must hold exactly the members ``specs`` and ``allowed`` name (``allowed``: present, not read),
    and may hold those ``optional`` names (read when ``specs`` names them too; absent from the result if not
    in the file).
    A member's uncompressed size (from the zip directory) and its ``.npy`` header are checked before its data
    is inflated; pickled objects are never loaded.

    Raises:
        KcfError: ``error``, naming the file and the member: unreadable, another member, a dtype, shape or
            size other than the spec's.
    """
    try:
        with zipfile.ZipFile(path) as archive:
            infos = archive.infolist()
            names = [info.filename for info in infos]
            maybe = {f"{name}.npy" for name in optional}
            expected = sorted({f"{name}.npy" for name in [*specs, *allowed]} - maybe)
            required = sorted(name for name in names if name not in maybe)
            if required != expected or len(set(names)) < len(names):
                found = ", ".join(repr(name[:60]) for name in names[:8]) + (", ..." if len(names) > 8 else "")
                message = f"not a {what} (needs entries {', '.join(n[:-4] for n in expected)}; found {found})"
                raise error(message, file=str(path))
            return {
                info.filename[:-4]: _read_member(archive, info, specs[info.filename[:-4]], path, error)
                for info in infos
                if info.filename[:-4] in specs
            }
    except READ_ERRORS as err:
        raise error(f"cannot read the {what}: {err}", file=str(path)) from None


def _read_member(
    archive: zipfile.ZipFile, info: zipfile.ZipInfo, spec: ArraySpec, path: Path, error: type[KcfError]
) -> NDArray[Any]:
    name = info.filename[:-4]
    limit = spec.max_bytes if spec.max_bytes is not None else _spec_bytes(spec, path)
    if info.file_size > limit + HEADER_BYTES:
        raise error(
            f"the member inflates to {format_bytes(info.file_size)}; a {spec.describe()} array holds at most "
            f"{format_bytes(limit)} (a zip bomb, or not written by kcf)",
            file=str(path),
            element=name,
        )
    with archive.open(info) as stream:
        data_bytes = _check_header(stream, spec, limit, path, name, error)
        if stream.tell() + data_bytes != info.file_size:
            message = "the member's size does not match its header (truncated?)"
            raise error(message, file=str(path), element=name)
    with archive.open(info) as stream:
        return npy_format.read_array(stream, allow_pickle=False)


def read_npy(
    path: Path, spec: ArraySpec, *, what: str, error: type[KcfError] = KnowledgeError
) -> NDArray[Any]:
    """The array of the ``.npy`` file ``path``, its header checked against ``spec`` before the data is read.

    Raises:
        KcfError: ``error`` naming the file: unreadable, or a dtype, shape or size other than the spec's.
    """
    try:
        with open(path, "rb") as stream:
            limit = spec.max_bytes if spec.max_bytes is not None else _spec_bytes(spec, path)
            data_bytes = _check_header(stream, spec, limit, path, path.stem, error)
            if stream.tell() + data_bytes != path.stat().st_size:
                raise error(f"the {what}'s size does not match its header (truncated?)", file=str(path))
            stream.seek(0)
            return npy_format.read_array(stream, allow_pickle=False)
    except READ_ERRORS as err:
        raise error(f"cannot read the {what}: {err}", file=str(path)) from None


def _spec_bytes(spec: ArraySpec, path: Path) -> int:
    """Data bytes a spec allows: its shape's (largest item size), or the file's size on disk without one."""
    if spec.shape is None:
        return path.stat().st_size
    sizes = [int(code[1:]) for code in spec.dtypes if code[1:].isdigit()]
    return math.prod(spec.shape) * max(sizes or [1])


def _check_header(
    stream: IO[bytes], spec: ArraySpec, limit: int, path: Path, name: str, error: type[KcfError]
) -> int:
    """Read an ``.npy`` header from ``stream`` and check it against ``spec``; returns the data's bytes."""
    version = npy_format.read_magic(stream)
    if version not in ((1, 0), (2, 0)):
        raise error(f"unsupported .npy format version {version}", file=str(path), element=name)
    if version == (1, 0):
        shape, _, dtype = npy_format.read_array_header_1_0(stream)
    else:
        shape, _, dtype = npy_format.read_array_header_2_0(stream)
    code = f"{dtype.kind}{dtype.itemsize}"
    plain = not (dtype.hasobject or dtype.names or dtype.subdtype)
    fits = len(shape) == 1 if spec.shape is None else tuple(shape) == tuple(spec.shape)
    if not (plain and (code in spec.dtypes or dtype.kind in spec.dtypes) and fits):
        shown = f"{str(dtype)[:40]}{str(tuple(shape))[:80]}"
        raise error(f"stored array is {shown}, expected {spec.describe()}", file=str(path), element=name)
    data_bytes = math.prod(shape) * dtype.itemsize
    if data_bytes > limit:
        raise error(
            f"stored array claims {format_bytes(data_bytes)}; at most {format_bytes(limit)} expected",
            file=str(path),
            element=name,
        )
    return data_bytes


def read_metadata(path: str | Path) -> dict[str, Any]:
    """The metadata of a Q-table file (to list a knowledge repository without loading the tables)."""
    return _open_metadata(Path(path))


def load_q_table(
    path: str | Path, *, agent: AgentType, task: TaskSpec, grid_size: int
) -> NDArray[np.float32]:
    """Read a Q-table saved by :func:`save_q_table`, checking that it belongs to ``agent`` in ``task``.

    Raises:
        KnowledgeError: missing or corrupt file, or a mismatch, naming the file and what differs.
    """
    path = Path(path)
    metadata = _open_metadata(path)
    expected = describe(agent, task, grid_size)
    for key in ("agent", "actions", "task", "slots", "grid_size", "shape"):
        if metadata.get(key) != expected[key]:
            raise KnowledgeError(
                f"{key} mismatch: the file has {str(metadata.get(key))[:200]!r}, expected {expected[key]!r}",
                file=str(path),
                element=key,
            )
    spec = ArraySpec(("f4",), tuple(expected["shape"]))
    table = read_npz(
        path, {"q_table": spec}, what="kcf Q-table", allowed=("metadata",), optional=OPTIONAL_MEMBERS
    )["q_table"]
    _check_finite(table, path)
    return table
