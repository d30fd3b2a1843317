"""``verify``: a clean build is clean; every kind of damage is reported with its path; the digest."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from pipeline_helpers import FILE_REGISTRY, build, cli_here, numbers_config
from svlight.storage.manifest_io import compact, read_stage
from svlight.storage.store import TMP_MARK, Store
from svlight.pipeline.verify import verify

ORPHAN_ZARR = "arrays/squares/ab/ab" + "0" * 30 + ".zarr"
ORPHAN_OUTPUT = "outputs/notes/" + "c" * 32


@pytest.fixture
def root(tmp_path: Path) -> Path:
    """A finished build of the testing DAG plus a stage that writes an output file."""
    report = build(numbers_config(5), tmp_path / "root", registry=FILE_REGISTRY)
    assert report.exit_code == 0
    return tmp_path / "root"


def _unit(root: Path, stage: str, unit_id: str) -> dict:
    table = read_stage(Store(str(root)), stage)
    return next(r for r in table.to_pylist() if r["unit_id"] == unit_id)


def _square_path(root: Path, unit_id: str = "n000004") -> str:
    return _unit(root, "squares", unit_id)["array_path"]


def _notes_file(root: Path) -> str:
    sums = json.loads(_unit(root, "notes", "notes")["checksums"])
    [rel] = [k[5:] for k in sums if k.startswith("file:")]
    return rel


def _problems_naming(root: Path, path: str) -> list[str]:
    report = verify(Store(str(root)))
    assert not report.clean
    return [p for p in report.problems if path in p]


def test_clean_build(root: Path) -> None:
    report = verify(Store(str(root)))
    assert report.clean, report.problems
    assert report.rows == 5 + 5 + 1 + 1
    assert (report.arrays_checked, report.files_checked) == (5, 1)
    assert re.fullmatch(r"[0-9a-f]{64}", report.digest)
    assert (root / _notes_file(root)).read_text() == "total=30\n"


def test_digest_is_a_function_of_the_content(root: Path, tmp_path: Path) -> None:
    again = build(numbers_config(5), tmp_path / "again", registry=FILE_REGISTRY)
    assert again.exit_code == 0
    assert verify(Store(str(tmp_path / "again"))).digest == verify(Store(str(root))).digest
    other = build(numbers_config(5, build={"seed": 1}), tmp_path / "other", registry=FILE_REGISTRY)
    assert other.exit_code == 0
    assert verify(Store(str(tmp_path / "other"))).digest != verify(Store(str(root))).digest


def test_digest_survives_compaction(root: Path) -> None:
    store = Store(str(root))
    before = verify(store).digest
    for stage in ("numbers", "squares", "total", "notes"):
        compact(store, stage)
    after = verify(store)
    assert after.clean and after.digest == before


@pytest.mark.parametrize("where", ["first", "middle", "last"])
def test_flipped_byte_in_an_array_chunk(root: Path, where: str) -> None:
    # first: the compressed chunk's header; middle: its payload; last: the shard index checksum.
    rel = _square_path(root)
    [chunk] = [p for p in (root / rel / "square").rglob("*") if p.is_file() and p.name != "zarr.json"]
    data = bytearray(chunk.read_bytes())
    data[{"first": 0, "middle": len(data) // 2, "last": len(data) - 1}[where]] ^= 0xFF
    chunk.write_bytes(bytes(data))
    assert _problems_naming(root, rel)


def test_deleted_array(root: Path) -> None:
    rel = _square_path(root, "n000003")
    shutil.rmtree(root / rel / "square")
    [problem] = _problems_naming(root, rel)
    assert "n000003" in problem


def test_deleted_unit_group(root: Path) -> None:
    rel = _square_path(root, "n000001")
    shutil.rmtree(root / rel)
    [problem] = _problems_naming(root, rel)
    assert "missing" in problem


def test_deleted_output_file(root: Path) -> None:
    rel = _notes_file(root)
    (root / rel).unlink()
    [problem] = _problems_naming(root, rel)
    assert "missing" in problem


def test_changed_output_file(root: Path) -> None:
    rel = _notes_file(root)
    (root / rel).write_text("total=31\n")
    [problem] = _problems_naming(root, rel)
    assert "checksum" in problem


def test_orphan_zarr_dir(root: Path) -> None:
    (root / ORPHAN_ZARR).mkdir(parents=True)
    (root / ORPHAN_ZARR / "zarr.json").write_text("{}")
    [problem] = _problems_naming(root, ORPHAN_ZARR)
    assert "orphan" in problem


def test_orphan_output_dir(root: Path) -> None:
    (root / ORPHAN_OUTPUT).mkdir(parents=True)
    (root / ORPHAN_OUTPUT / "x.txt").write_text("x")
    assert _problems_naming(root, ORPHAN_OUTPUT)


def test_temp_file(root: Path) -> None:
    name = f"manifests/numbers/{TMP_MARK}0123-part-x.parquet"
    (root / name).write_bytes(b"half")
    [problem] = _problems_naming(root, name)
    assert "temp" in problem


def test_cli_exit_status_and_report(root: Path) -> None:
    clean = cli_here("verify", str(root))
    assert clean.returncode == 0, clean.stderr
    assert f"digest {verify(Store(str(root))).digest}" in clean.stdout
    assert clean.stdout.strip().splitlines()[-1] == "clean"

    damaged = [_square_path(root, "n000002"), _notes_file(root), ORPHAN_ZARR,
               f"manifests/squares/{TMP_MARK}9-part-y.parquet"]
    shutil.rmtree(root / damaged[0] / "square")
    (root / damaged[1]).unlink()
    (root / ORPHAN_ZARR).mkdir(parents=True)
    (root / damaged[3]).write_bytes(b"")
    bad = cli_here("verify", str(root))
    assert bad.returncode == 1
    assert "NOT CLEAN: 4 problem(s)" in bad.stdout
    for path in damaged:
        assert path in bad.stderr, path
