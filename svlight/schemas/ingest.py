"""Manifest columns of the ingest stage (one row per house)."""

import pyarrow as pa

from svlight.schemas.manifest import undigested

INGEST_FIELDS = pa.schema([
    pa.field("house_id", pa.string()),
    pa.field("source", pa.string()),
    undigested("location", pa.string()),
    pa.field("source_digest", pa.string()),
    pa.field("n_shapes", pa.int32()),
    pa.field("n_vertices", pa.int64()),
    pa.field("n_faces", pa.int64()),
    pa.field("n_emitters", pa.int32()),
    pa.field("n_windows", pa.int32()),
    pa.field("n_rooms", pa.int32()),
    pa.field("n_viewpoints", pa.int32()),
    pa.field("bbox_min", pa.list_(pa.float32())),
    pa.field("bbox_max", pa.list_(pa.float32())),
])
