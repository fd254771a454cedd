"""Small files that claim huge arrays: seed results, Q-tables and stored curves (issue 13, section 3).

Every file here is built small: a crafted ``.npy`` header, or a zip whose directory claims a huge member. A
read must refuse them from the header and the zip directory, before allocating or inflating anything.
"""

from __future__ import annotations

import io
import json
import struct
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest

from kcf.cli import main
from kcf.errors import ConfigError, ExitStatus, KnowledgeError
from kcf.experiment.rundir import RunDirectory
from kcf.experiment.store import KnowledgeStore
from kcf.results.report import REPORTED_KEYS
from kcf.sim.qtable import describe, load_q_table, read_metadata
from tests.sim.sim_specs import agent, task

N = 3  # 2v1 on 3x3: 900 states, hunter1 has 5 actions
TEBI = 2**40


def npy(descr: str, shape: tuple[int, ...], data: bytes = b"") -> bytes:
    """An ``.npy`` file: a valid header claiming ``descr`` and ``shape``, then ``data`` (any length)."""
    buffer = io.BytesIO()
    np.lib.format.write_array_header_1_0(buffer, {"descr": descr, "fortran_order": False, "shape": shape})
    return buffer.getvalue() + data


def array_bytes(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array)
    return buffer.getvalue()


def write_zip(path: Path, members: dict[str, bytes]) -> Path:
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            archive.writestr(f"{name}.npy", data)
    return path


def claim_size(path: Path, member: str, size: int) -> None:
    """Make the zip directory claim that ``member`` inflates to ``size`` bytes (a zip bomb's directory)."""
    raw = bytearray(path.read_bytes())
    entry = raw.index(b"PK\x01\x02")  # the first entry of the central directory
    while True:
        name_length = struct.unpack_from("<H", raw, entry + 28)[0]
        if raw[entry + 46 : entry + 46 + name_length].decode() == f"{member}.npy":
            struct.pack_into("<I", raw, entry + 24, size)
            break
        entry = raw.index(b"PK\x01\x02", entry + 4)
    path.write_bytes(bytes(raw))


def metadata(**changes) -> bytes:
    fields = {"format": "kcf-q-table", "version": 1, **describe(agent("hunter1"), task(2), N), **changes}
    text = json.dumps(fields)
    return array_bytes(np.array(text))


def load(path: Path) -> np.ndarray:
    return load_q_table(path, agent=agent("hunter1"), task=task(2), grid_size=N)


def seed_members(steps: bytes) -> dict[str, bytes]:
    return {
        "steps": steps,
        "capped": array_bytes(np.array(0)),
        "run_seed": array_bytes(np.uint64(7)),
        "elapsed_s": array_bytes(np.array(0.5)),
        "agent_steps": array_bytes(np.array(12)),
    }


def seed_run(tmp_path: Path, steps: bytes) -> RunDirectory:
    """A run directory with one seed result (with_transfer, seed 0), and the files ``kcf report`` reads."""
    run = RunDirectory(tmp_path / "run")
    run.seeds_dir.mkdir(parents=True)
    write_zip(run.seed_path("with_transfer", 0), seed_members(steps))
    write_zip(run.seed_path("without_transfer", 0), seed_members(array_bytes(np.arange(5))))
    entry = {key: 0 for key in REPORTED_KEYS} | {"seeds": [0], "episodes": 5}
    (run.path / "metrics.json").write_text(json.dumps({"demo": entry}))
    (run.path / "config.yaml").write_text("name: demo\n")
    (run.path / "run.json").write_text("{}")
    return run


def test_a_seed_result_claiming_7_tib_is_refused_from_its_header(tmp_path):
    run = seed_run(tmp_path, npy("<i8", (TEBI,), b"\0" * 64))
    path = run.seed_path("with_transfer", 0)
    assert path.stat().st_size < 2048
    message = r"cannot read a seed result: stored array claims 8\.0 TiB"
    with pytest.raises(ConfigError, match=message) as caught:
        run.read_seed("with_transfer", 0)
    assert caught.value.file == str(path) and caught.value.element == "steps"
    assert "--resume" in (caught.value.hint or "")


def test_kcf_report_on_such_a_run_is_one_line_and_exit_2(tmp_path, capsys):
    run = seed_run(tmp_path, npy("<i8", (TEBI,), b"\0" * 64))
    assert main(["report", str(run.path)]) == ExitStatus.ERROR
    err = capsys.readouterr().err
    assert err.startswith("kcf report: error: ")
    assert "with_transfer-0.npz: steps: cannot read a seed result" in err
    assert "Traceback" not in err


def test_a_seed_result_whose_directory_claims_4_gb_is_refused_before_inflating(tmp_path):
    run = seed_run(tmp_path, array_bytes(np.arange(5)))
    claim_size(run.seed_path("with_transfer", 0), "steps", 4_000_000_000)
    with pytest.raises(ConfigError, match=r"the member inflates to 3\.7 GiB") as caught:
        run.read_seed("with_transfer", 0)
    assert caught.value.element == "steps"


@pytest.mark.parametrize(
    ("steps", "message"),
    [
        (array_bytes(np.arange(5.0)), r"stored array is float64\(5,\), expected int64\(n,\)"),
        (array_bytes(np.arange(6).reshape(2, 3)), r"stored array is int64\(2, 3\), expected int64\(n,\)"),
        (npy("|O", (3,), b"\0" * 24), r"stored array is object\(3,\)"),
    ],
)
def test_a_seed_curve_is_int64_and_one_dimensional(tmp_path, steps, message):
    run = seed_run(tmp_path, steps)
    with pytest.raises(ConfigError, match=message):
        run.read_seed("with_transfer", 0)


def test_a_seed_result_with_another_member_is_refused(tmp_path):
    run = seed_run(tmp_path, array_bytes(np.arange(5)))
    members = seed_members(array_bytes(np.arange(5))) | {"payload": array_bytes(np.zeros(3))}
    write_zip(run.seed_path("with_transfer", 0), members)
    with pytest.raises(ConfigError, match=r"not a seed result .*found .*'payload\.npy'"):
        run.read_seed("with_transfer", 0)


def test_a_well_formed_seed_result_still_reads(tmp_path):
    run = seed_run(tmp_path, array_bytes(np.arange(5)))
    result = run.read_seed("with_transfer", 0)
    assert result.steps.tolist() == [0, 1, 2, 3, 4] and result.run_seed == 7 and result.agent_steps == 12


def test_a_q_table_claiming_7_tib_is_refused_from_its_header(tmp_path):
    path = write_zip(tmp_path / "h.npz", {"q_table": npy("<f4", (TEBI // 4, 2)), "metadata": metadata()})
    with pytest.raises(KnowledgeError, match=r"stored array is float32\(274877906944, 2\), expected float32"):
        load(path)


def test_a_q_table_whose_directory_claims_4_gb_is_refused(tmp_path):
    table = array_bytes(np.zeros((900, 5), np.float32))
    path = write_zip(tmp_path / "hunter-0.npz", {"q_table": table, "metadata": metadata()})
    claim_size(path, "q_table", 4_000_000_000)
    message = r"inflates to 3\.7 GiB; a float32\(900, 5\) array holds at most"
    with pytest.raises(KnowledgeError, match=message):
        load(path)


def test_a_zip_bomb_q_table_is_refused_without_inflating_it(tmp_path):
    # 32 MiB of zeros compress to 32 KB; the table of hunter1 in 2v1 on 3x3 is 18 KB: nothing is inflated
    path = tmp_path / "hunter-0.npz"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("metadata.npy", metadata())
        with archive.open("q_table.npy", "w") as member:
            member.write(npy("<f4", (8 * 2**20,)))
            for _ in range(32):
                member.write(bytes(2**20))
    assert path.stat().st_size < 100_000
    tracemalloc.start()
    try:
        with pytest.raises(KnowledgeError, match="inflates to 32.0 MiB"):
            load(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 2**20


def test_a_metadata_text_claiming_2_gb_is_refused(tmp_path):
    members = {"q_table": array_bytes(np.zeros(1)), "metadata": npy("<U500000000", ())}
    path = write_zip(tmp_path / "h.npz", members)
    with pytest.raises(KnowledgeError, match=r"stored array claims 1\.9 GiB; at most 4\.0 MiB") as caught:
        read_metadata(path)
    assert caught.value.element == "metadata"


def test_a_deeply_nested_metadata_text_is_a_knowledge_error(tmp_path):
    path = write_zip(tmp_path / "h.npz", {"q_table": b"", "metadata": array_bytes(np.array("[" * 100_000))})
    with pytest.raises(KnowledgeError, match="cannot read the Q-table's metadata"):
        read_metadata(path)


def test_a_q_table_with_another_member_is_refused(tmp_path):
    table = array_bytes(np.zeros((900, 5), np.float32))
    path = write_zip(tmp_path / "h.npz", {"q_table": table, "metadata": metadata(), "extra": table})
    with pytest.raises(KnowledgeError, match="not a kcf Q-table"):
        load(path)


def test_a_stored_curve_claiming_7_tib_is_refused_before_the_tables(tmp_path):
    store = KnowledgeStore(tmp_path / "knowledge")
    entry = store.entry_path("ab" * 32)
    entry.mkdir(parents=True)
    (entry / "meta.json").write_text(json.dumps({"episodes": 20}))
    (entry / "steps.npy").write_bytes(npy("<i8", (TEBI,), b"\0" * 64))
    message = r"stored array is int64\(1099511627776,\), expected int64\(20,\)"
    with pytest.raises(KnowledgeError, match=message):
        store.get("ab" * 32, hunters=[agent("hunter1")], task=task(2), grid_size=N)


def test_a_corrupt_deflate_stream_is_a_read_error(tmp_path):
    path = tmp_path / "h.npz"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("metadata.npy", metadata())
        archive.writestr("q_table.npy", b"")
    raw = path.read_bytes()
    start = raw.index(b"metadata.npy") + len("metadata.npy")  # the deflated data follows the local header
    path.write_bytes(raw[:start] + bytes(b ^ 0x5A for b in raw[start : start + 40]) + raw[start + 40 :])
    with pytest.raises(KnowledgeError, match="cannot read the kcf Q-table"):
        read_metadata(path)
