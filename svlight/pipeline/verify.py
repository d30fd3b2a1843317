"""``svlight verify``: every row has its data, checksums match, nothing is orphaned; a build digest."""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import pyarrow as pa

from svlight.data_manifests.io import read_stage, stage_names_on_disk
from svlight.data_manifests.query import plan_keys, rows_of_units
from svlight.pipeline.keys import KEY_LENGTH, array_checksum, sha256_hex
from svlight.pipeline.store import Store


@dataclass
class VerifyReport:
    rows: int = 0
    arrays_checked: int = 0
    files_checked: int = 0
    problems: list[str] = field(default_factory=list)
    digest: str = ""

    @property
    def clean(self) -> bool:
        return not self.problems


def unit_dirs(store: Store, top: str) -> dict[str, set[str]]:
    """Key-named unit locations on disk: arrays/<stage>/<kk>/<key>.zarr and outputs/<stage>/<key>."""
    out: dict[str, set[str]] = {}
    for stage in store.ls(top):
        found: set[str] = set()
        if top == "arrays":
            for kk in store.ls(f"arrays/{stage}"):
                found.update(f"arrays/{stage}/{kk}/{n}" for n in store.ls(f"arrays/{stage}/{kk}"))
        else:
            found.update(f"outputs/{stage}/{n}" for n in store.ls(f"outputs/{stage}"))
        out[stage] = found
    return out


def output_dirs(checksums: dict[str, str]) -> set[str]:
    """The key-named output folders (outputs/<stage>/<key>) a row's file/zarr checksums point into."""
    out = set()
    for k in checksums:
        if k.startswith(("file:", "zarr:")):
            out.add("/".join(k[5:].split(":")[0].split("/")[:3]))
    return out


def _check_unit(store: Store, stage: str, unit_id: str, array_path: str | None, checksums: dict[str, str],
                report: VerifyReport) -> None:
    arrays = {k: v for k, v in checksums.items() if not k.startswith(("file:", "zarr:"))}
    files = {k[5:]: v for k, v in checksums.items() if k.startswith("file:")}
    for k, want in checksums.items():
        if k.startswith("zarr:"):
            group, name = k[5:].split(":")
            try:
                got = array_checksum(store.read_arrays(group, [name])[name])
            except Exception as exc:
                report.problems.append(f"{stage} {unit_id}: cannot read array {group}/{name}: {exc}")
                continue
            report.arrays_checked += 1
            if got != want:
                report.problems.append(f"{stage} {unit_id}: checksum mismatch for array {group}/{name}")
    if arrays:
        if not array_path or not store.exists(array_path):
            report.problems.append(f"{stage} {unit_id}: arrays missing at {array_path}")
        else:
            try:
                data = store.read_arrays(array_path, sorted(arrays))
            except Exception as exc:  # unreadable or missing array inside the group
                report.problems.append(f"{stage} {unit_id}: cannot read arrays at {array_path}: {exc}")
                data = {}
            for name, want in arrays.items():
                if name in data:
                    report.arrays_checked += 1
                    if array_checksum(data[name]) != want:
                        report.problems.append(f"{stage} {unit_id}: checksum mismatch for array '{name}' at {array_path}")
    for rel, want in files.items():
        if not store.exists(rel):
            report.problems.append(f"{stage} {unit_id}: file missing: {rel}")
            continue
        report.files_checked += 1
        if sha256_hex(store.read_bytes(rel))[:KEY_LENGTH] != want:
            report.problems.append(f"{stage} {unit_id}: checksum mismatch for file {rel}")


def digest_lines(table: pa.Table) -> list[str]:
    cols = ["stage", "unit_key", "item_id", "status", "reason", "error_class", "checksums", "row_digest"]
    t = table.select(cols)
    return ["|".join("" if v is None else str(v) for v in row.values()) for row in t.to_pylist()]


def verify(store: Store) -> VerifyReport:
    report = VerifyReport()
    referenced: set[str] = set()
    lines: list[str] = []
    for stage in stage_names_on_disk(store):
        table = read_stage(store, stage)
        if table is None:
            continue
        report.rows += table.num_rows
        seen_units: set[str] = set()
        for row in table.select(["unit_key", "unit_id", "array_path", "checksums"]).to_pylist():
            if row["unit_key"] in seen_units:
                continue
            seen_units.add(row["unit_key"])
            sums = json.loads(row["checksums"] or "{}")
            if row["array_path"]:
                referenced.add(row["array_path"])
            referenced.update(output_dirs(sums))
            _check_unit(store, stage, row["unit_id"], row["array_path"], sums, report)
        keys = plan_keys(store, stage)
        if keys is not None:
            table = table.filter(rows_of_units(table, keys))
        lines.extend(digest_lines(table))
    for top in ("arrays", "outputs"):
        for stage, dirs in unit_dirs(store, top).items():
            for d in sorted(dirs - referenced):
                report.problems.append(f"{stage}: orphan {d} has no manifest row (run svlight gc)")
    for rel in store.temp_files():
        report.problems.append(f"half-written temp file {rel} (run svlight gc)")
    report.digest = sha256_hex("\n".join(sorted(lines)))
    return report
