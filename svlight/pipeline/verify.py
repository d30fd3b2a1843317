"""``svlight verify``: every row has its data, checksums match, nothing is orphaned; a build digest.

The digest covers the current plan's rows *and* the checksums of their data as read back now,
so a damaged chunk changes it. Each finding names its stage, unit and path; the units behind
them are collected (``bad_units``, ``damaged_files``) for ``svlight verify --repair``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import pyarrow as pa

from svlight.storage.manifest_io import read_stage, stage_names_on_disk
from svlight.storage.manifest_query import plan_keys, rows_of_units
from svlight.storage.keys import KEY_LENGTH, array_checksum, sha256_hex
from svlight.storage.store import Store

UNREADABLE = "unreadable"
MISSING = "missing"


@dataclass
class VerifyReport:
    rows: int = 0
    arrays_checked: int = 0
    files_checked: int = 0
    problems: list[str] = field(default_factory=list)
    digest: str = ""
    bad_units: dict[str, set[str]] = field(default_factory=dict)  # stage -> keys of units with bad data
    damaged_files: list[str] = field(default_factory=list)  # unreadable manifest files (root-relative)
    orphans: list[str] = field(default_factory=list)  # unit folders no row vouches for
    temp_files: list[str] = field(default_factory=list)

    @property
    def clean(self) -> bool:
        return not self.problems

    def advice(self, root: str) -> str:
        """What to run about the problems found (one line; empty when clean)."""
        fixes = []
        if self.bad_units or self.damaged_files:
            fixes.append(f"svlight verify {root} --repair (quarantines the bad units under "
                         f"{root}/quarantine and re-runs exactly them)")
        if self.orphans or self.temp_files:
            fixes.append(f"svlight gc {root} (orphans and temp files)")
        return "; ".join(fixes)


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
                report: VerifyReport) -> tuple[list[str], dict[str, str]]:
    """Problems of one unit's data, and the checksums of its data as read now (for the digest)."""
    problems: list[str] = []
    actual: dict[str, str] = {}
    arrays = {k: v for k, v in checksums.items() if not k.startswith(("file:", "zarr:"))}
    files = {k[5:]: v for k, v in checksums.items() if k.startswith("file:")}
    for k, want in checksums.items():
        if k.startswith("zarr:"):
            group, name = k[5:].split(":")
            try:
                actual[k] = got = store.array_checksum(group, name)
            except Exception as exc:
                actual[k] = UNREADABLE
                problems.append(f"{stage} {unit_id}: cannot read array {group}/{name}: {_short(exc)}")
                continue
            report.arrays_checked += 1
            if got != want:
                problems.append(f"{stage} {unit_id}: checksum mismatch for array {group}/{name}")
    if arrays:
        if not array_path or not store.exists(array_path):
            actual.update({name: MISSING for name in arrays})
            problems.append(f"{stage} {unit_id}: arrays missing at {array_path}")
        else:
            for name, want in sorted(arrays.items()):
                try:  # one array at a time, so one unreadable array does not hide the others
                    data = store.read_arrays(array_path, [name])[name]
                except Exception as exc:  # unreadable or missing array inside the group
                    actual[name] = UNREADABLE
                    problems.append(f"{stage} {unit_id}: cannot read array '{name}' at {array_path}: {_short(exc)}")
                    continue
                report.arrays_checked += 1
                actual[name] = array_checksum(data)
                if actual[name] != want:
                    problems.append(f"{stage} {unit_id}: checksum mismatch for array '{name}' at {array_path}")
    for rel, want in files.items():
        if not store.exists(rel):
            actual[f"file:{rel}"] = MISSING
            problems.append(f"{stage} {unit_id}: file missing: {rel}")
            continue
        report.files_checked += 1
        actual[f"file:{rel}"] = got = sha256_hex(store.read_bytes(rel))[:KEY_LENGTH]
        if got != want:
            problems.append(f"{stage} {unit_id}: checksum mismatch for file {rel}")
    return problems, actual


def _short(exc: BaseException) -> str:
    return (" ".join(str(exc).split()) or type(exc).__name__)[:200]


def digest_lines(table: pa.Table) -> list[str]:
    cols = ["stage", "unit_key", "item_id", "status", "reason", "error_class", "checksums", "row_digest"]
    t = table.select(cols)
    return ["|".join("" if v is None else str(v) for v in row.values()) for row in t.to_pylist()]


def verify(store: Store) -> VerifyReport:
    report = VerifyReport()
    referenced: set[str] = set()
    lines: list[str] = []
    for stage in stage_names_on_disk(store):
        damaged: list[str] = []
        table = read_stage(store, stage, damaged=damaged)
        for line in damaged:
            report.damaged_files.append(line.split(": ", 1)[0])
            report.problems.append(f"{stage}: damaged manifest file {line} (its units count as missing)")
        if table is None:
            continue
        report.rows += table.num_rows
        keys = plan_keys(store, stage)
        data_lines: dict[str, str] = {}
        for row in table.select(["unit_key", "unit_id", "array_path", "checksums"]).to_pylist():
            key = row["unit_key"]
            if key in data_lines:
                continue
            sums = json.loads(row["checksums"] or "{}")
            if row["array_path"]:
                referenced.add(row["array_path"])
            referenced.update(output_dirs(sums))
            problems, actual = _check_unit(store, stage, row["unit_id"], row["array_path"], sums, report)
            if problems:
                report.problems.extend(problems)
                report.bad_units.setdefault(stage, set()).add(key)
            data_lines[key] = f"{stage}|{key}|data|{json.dumps(actual, sort_keys=True)}"
        if keys is not None:
            table = table.filter(rows_of_units(table, keys))
        lines.extend(digest_lines(table))
        lines.extend(v for k, v in data_lines.items() if keys is None or k in keys)
    for top in ("arrays", "outputs"):
        for stage, dirs in unit_dirs(store, top).items():
            for d in sorted(dirs - referenced):
                report.orphans.append(d)
                report.problems.append(f"{stage}: orphan {d} has no manifest row (run svlight gc)")
    for rel in store.temp_files():
        report.temp_files.append(rel)
        report.problems.append(f"half-written temp file {rel} (run svlight gc)")
    report.digest = sha256_hex("\n".join(sorted(lines)))
    return report
