"""Manifest columns of the split stage (one row per house) and the dataset index."""

import pyarrow as pa

SPLIT_FIELDS = pa.schema([
    pa.field("house_id", pa.string()),
    pa.field("split", pa.string()),  # "train" | "val"
    pa.field("n_images", pa.int32()),
    pa.field("n_probes", pa.int32()),
    pa.field("dataset_dir", pa.string()),
])

HOUSE_INDEX_SCHEMA = pa.schema([
    pa.field("house_id", pa.string()),
    pa.field("split", pa.string()),
    pa.field("ingest_key", pa.string()),
])
