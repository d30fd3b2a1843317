"""The run's metrics log: one row per training step and per validation pass, as CSV and JSON lines."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

CSV_NAME = "metrics.csv"
JSONL_NAME = "metrics.jsonl"
COLUMNS = ("split", "step", "epoch", "batch", "epoch_fraction", "lr", "da_lambda", "i_sh", "d_sh", "rs_mse",
           "rs_recons", "da", "total", "samples_per_s", "seconds")


class MetricsLog:
    """Appends rows to ``metrics.csv`` (fixed columns) and ``metrics.jsonl`` (every key) in a run dir."""

    def __init__(self, run_dir: str | Path) -> None:
        self.csv_path = Path(run_dir) / CSV_NAME
        self.jsonl_path = Path(run_dir) / JSONL_NAME

    def rows(self) -> list[dict[str, Any]]:
        if not self.jsonl_path.exists():
            return []
        return [json.loads(line) for line in self.jsonl_path.read_text().splitlines() if line.strip()]

    def reset(self, keep: list[dict[str, Any]] | None = None) -> None:
        """Rewrite both files with ``keep`` (nothing by default)."""
        self.csv_path.parent.mkdir(parents=True, exist_ok=True)
        with self.csv_path.open("w", newline="") as fh:
            csv.DictWriter(fh, COLUMNS, extrasaction="ignore").writeheader()
        self.jsonl_path.write_text("")
        for row in keep or []:
            self.append(row)

    def truncate_after(self, step: int) -> None:
        """Drop rows logged after ``step``: a resumed run re-does those steps and logs them again."""
        self.reset([r for r in self.rows() if r["step"] <= step])

    def append(self, row: dict[str, Any]) -> None:
        row = {k: _plain(v) for k, v in row.items()}
        if not self.csv_path.exists():
            self.reset()
        with self.csv_path.open("a", newline="") as fh:
            csv.DictWriter(fh, COLUMNS, extrasaction="ignore").writerow(row)
        with self.jsonl_path.open("a") as fh:
            fh.write(json.dumps(row, sort_keys=True) + "\n")


def _plain(v: Any) -> Any:
    if hasattr(v, "item"):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None  # JSON has no NaN/inf
    return v
