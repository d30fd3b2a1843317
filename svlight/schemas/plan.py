"""Schema of the per-stage plan files: the unit keys the last build planned."""

import pyarrow as pa

PLAN_SCHEMA = pa.schema([
    pa.field("unit_key", pa.string(), nullable=False),
    pa.field("unit_id", pa.string(), nullable=False),
])
