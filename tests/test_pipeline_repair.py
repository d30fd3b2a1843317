"""Damage is contained and repairable: a damaged manifest file is skipped and named, verify's
digest covers the data, ``verify --repair`` quarantines bad units and re-runs exactly them."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from pipeline_helpers import FILE_REGISTRY, build, cli_here, numbers_config, quiet_console, submitted
from svlight.storage.manifest_io import compact, part_rel, read_stage
from svlight.storage.manifest_query import build_status
from svlight.pipeline.repair import QUARANTINE, repair
from svlight.pipeline.runner import BuildOptions
from svlight.storage.store import Store
from svlight.pipeline.verify import verify
from svlight.pipeline.testing import REGISTRY


@pytest.fixture(scope="module")
def clean_digest(tmp_path_factory: pytest.TempPathFactory) -> str:
    root = tmp_path_factory.mktemp("reference") / "root"
    assert build(numbers_config(5), root, registry=FILE_REGISTRY).exit_code == 0
    return verify(Store(str(root))).digest


@pytest.fixture
def root(tmp_path: Path) -> Path:
    assert build(numbers_config(5), tmp_path / "root", registry=FILE_REGISTRY).exit_code == 0
    return tmp_path / "root"


def _row(root: Path, stage: str, unit_id: str) -> dict:
    return next(r for r in read_stage(Store(str(root)), stage).to_pylist() if r["unit_id"] == unit_id)


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _flip_chunk_byte(root: Path, array_path: str) -> None:
    [chunk] = [p for p in (root / array_path / "square").rglob("*") if p.is_file() and p.name != "zarr.json"]
    data = bytearray(chunk.read_bytes())
    data[len(data) // 2] ^= 0xFF
    chunk.write_bytes(bytes(data))


def _repair(root: Path):
    return repair(Store(str(root)), BuildOptions(cluster="sync"), console=quiet_console())


def test_a_truncated_part_is_named_skipped_and_rebuilt(root: Path, clean_digest: str) -> None:
    row = _row(root, "squares", "n000002")
    part = part_rel("squares", row["unit_key"])
    _truncate(root / part)
    store = Store(str(root))
    found = verify(store)
    assert any(part in p and "damaged manifest" in p for p in found.problems), found.problems
    assert read_stage(store, "squares").num_rows == 4  # its unit counts as missing, the rest reads
    assert {s.stage for s in build_status(store)} >= {"numbers", "squares"}  # status does not crash
    again = build(numbers_config(5), root, registry=FILE_REGISTRY)  # a plain build re-runs just that unit
    assert again.exit_code == 0 and submitted(again)["squares"] == 1
    after = verify(store)
    assert after.clean, after.problems
    assert after.digest == clean_digest


def test_a_damaged_compacted_segment_is_skipped_and_left_for_repair(root: Path, clean_digest: str) -> None:
    store = Store(str(root))
    compact(store, "numbers")
    [seg] = (root / "manifests" / "numbers").glob("compacted-*.parquet")
    _truncate(seg)
    assert read_stage(store, "numbers") is None
    assert compact(store, "numbers") == 0 and seg.exists()  # never merged away, never deleted
    fixed = _repair(root)
    assert f"manifests/numbers/{seg.name}" in fixed.moved
    assert (root / fixed.quarantine / "manifests" / "numbers" / seg.name).exists()
    assert fixed.after.clean, fixed.after.problems
    assert fixed.after.digest == clean_digest


@pytest.mark.parametrize("damage", ["truncated part", "flipped chunk byte", "deleted array",
                                    "deleted unit group", "changed output file"])
def test_verify_names_the_damage_and_repair_restores_the_digest(root: Path, clean_digest: str,
                                                               damage: str) -> None:
    row = _row(root, "squares", "n000003")
    named = row["array_path"]
    if damage == "truncated part":
        named = part_rel("squares", row["unit_key"])
        _truncate(root / named)
    elif damage == "flipped chunk byte":
        _flip_chunk_byte(root, row["array_path"])
    elif damage == "deleted array":
        shutil.rmtree(root / row["array_path"] / "square")
    elif damage == "deleted unit group":
        shutil.rmtree(root / row["array_path"])
    else:
        sums = json.loads(_row(root, "notes", "notes")["checksums"])
        [named] = [k[5:] for k in sums if k.startswith("file:")]
        (root / named).write_text("total=31\n")
    store = Store(str(root))
    found = verify(store)
    assert not found.clean and any(named in p for p in found.problems), found.problems
    assert found.digest != clean_digest  # the digest covers the data, not only the rows
    assert "--repair" in found.advice(str(root))

    fixed = _repair(root)
    assert fixed.moved and (root / fixed.quarantine).is_dir()
    ran = {s.name: s.submitted for s in fixed.build.stages}
    assert sum(ran.values()) == 1, ran  # exactly the bad unit re-ran
    assert fixed.after.clean, fixed.after.problems
    assert fixed.after.digest == clean_digest


@pytest.mark.parametrize("gone", ["unit group", "one array inside the group", "the group's zarr.json"])
def test_plain_build_reruns_a_unit_whose_data_is_gone(root: Path, clean_digest: str, gone: str) -> None:
    group = root / _row(root, "squares", "n000001")["array_path"]
    if gone == "unit group":
        shutil.rmtree(group)
    elif gone == "one array inside the group":  # the folder stays: a listing of the stage finds it
        shutil.rmtree(group / "square")
    else:
        (group / "zarr.json").unlink()
    assert not verify(Store(str(root))).clean
    console = quiet_console()
    again = build(numbers_config(5), root, registry=FILE_REGISTRY, console=console)
    assert submitted(again) == {"numbers": 0, "squares": 1, "total": 0, "notes": 0}
    assert "data is gone" in console.file.getvalue()
    assert verify(Store(str(root))).digest == clean_digest


def test_cli_repair_of_several_kinds_of_damage_at_once(tmp_path: Path) -> None:
    ref, root = tmp_path / "ref", tmp_path / "root"
    for r in (ref, root):
        assert build(numbers_config(6), r, registry=REGISTRY).exit_code == 0
    digest = verify(Store(str(ref))).digest
    rows = {u: _row(root, "squares", u) for u in ("n000000", "n000001", "n000002", "n000003")}
    _truncate(root / part_rel("squares", rows["n000000"]["unit_key"]))
    _flip_chunk_byte(root, rows["n000001"]["array_path"])
    shutil.rmtree(root / rows["n000002"]["array_path"] / "square")
    shutil.rmtree(root / rows["n000003"]["array_path"])

    bad = cli_here("verify", str(root))
    assert bad.returncode == 1
    for unit in ("n000001", "n000002", "n000003"):
        assert unit in bad.stderr
    assert part_rel("squares", rows["n000000"]["unit_key"]) in bad.stderr
    assert "--repair" in bad.stderr

    fixed = cli_here("verify", str(root), "--repair", "--workers", "0")
    assert fixed.returncode == 0, fixed.stderr
    assert fixed.stdout.strip().splitlines()[-1] == "clean"
    assert f"digest {digest}" in fixed.stdout
    assert (root / QUARANTINE).is_dir()
    assert cli_here("verify", str(root)).returncode == 0
