"""The build root: the store (local path or fsspec URL), content keys and checksums, the root lock, and Parquet manifest I/O and queries."""
