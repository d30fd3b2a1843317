"""The columns every manifest row carries, before a stage's own columns."""

from __future__ import annotations

import pyarrow as pa

# Columns left out of the build digest: they differ between otherwise identical builds.
VOLATILE_COLUMNS = ("committed_at", "duration_s", "worker", "error_message", "traceback", "traceback_digest")

COMMON_FIELDS = [
    pa.field("stage", pa.string(), nullable=False),
    pa.field("stage_version", pa.int32(), nullable=False),
    pa.field("unit_key", pa.string(), nullable=False),
    pa.field("unit_id", pa.string(), nullable=False),
    pa.field("item_id", pa.string(), nullable=False),
    pa.field("status", pa.string(), nullable=False),
    pa.field("reason", pa.string()),
    pa.field("error_class", pa.string()),
    pa.field("error_message", pa.string()),
    pa.field("traceback_digest", pa.string()),
    pa.field("traceback", pa.string()),
    pa.field("inputs", pa.map_(pa.string(), pa.list_(pa.string()))),  # name -> upstream unit keys
    pa.field("array_path", pa.string()),
    pa.field("checksums", pa.string()),  # JSON {array name: checksum}
    pa.field("row_digest", pa.string()),
    pa.field("committed_at", pa.timestamp("us", tz="UTC")),
    pa.field("duration_s", pa.float64()),
    pa.field("worker", pa.string()),
]
COMMON_NAMES = tuple(f.name for f in COMMON_FIELDS)

NO_DIGEST = b"digest"  # field metadata key: b"false" leaves a stage column out of the row digest


def manifest_schema(stage_fields: pa.Schema) -> pa.Schema:
    """The full manifest schema of a stage: common columns then the stage's own."""
    clash = set(stage_fields.names) & set(COMMON_NAMES)
    if clash:
        raise ValueError(f"stage columns clash with common manifest columns: {sorted(clash)}")
    return pa.schema(COMMON_FIELDS + list(stage_fields))


def undigested(name: str, typ: pa.DataType) -> pa.Field:
    """A stage column left out of the row digest (machine-specific paths, timings)."""
    return pa.field(name, typ, metadata={NO_DIGEST: b"false"})
