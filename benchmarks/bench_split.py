"""What the probe cubemaps cost the split stage and the dataset, and how fast ``svlight export`` writes them.

Builds 3 procedural houses at the paper's image and face sizes (640x480, 64x64 faces) with
1 spp (the stored sizes, not the render quality, matter here), then reruns only the split stage
with ``split.cubemaps`` on and off, REPEATS times each, alternating; prints median seconds, the
dataset's bytes on disk for each, their ratios, and the median export time per probe for each
format. Run: ``python benchmarks/bench_split.py [ROOT]``.
"""

from __future__ import annotations

import io
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from rich.console import Console

from svlight.export import FORMATS
from svlight.export.dataset import export_dataset
from svlight.pipeline.config import preset_config
from svlight.pipeline.runner import BuildOptions, run_build

REPEATS = 3
SIZES = {"scenes": {"source": "procedural", "n_houses": 3},
         "camera_render": {"width": 640, "height": 480, "spp": 1}, "probes": {"face_size": 64, "spp": 1}}


def _config(cubemaps: bool):
    return preset_config("smoke", {**SIZES, "split": {"cubemaps": cubemaps}})


def _build(root: str, cubemaps: bool, only: str | None = None) -> float:
    t0 = time.perf_counter()
    report = run_build(_config(cubemaps), root, BuildOptions(cluster="sync", only=only),
                       console=Console(file=io.StringIO()))
    if report.exit_code != 0:
        raise SystemExit(f"build failed: {[s.failures for s in report.stages]}")
    return time.perf_counter() - t0


def _dataset_bytes(root: str) -> int:
    out = Path(root) / "outputs" / "split"
    return sum(f.stat().st_size for d in out.iterdir() for f in d.rglob("*") if f.is_file())


def main() -> None:
    root = sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp(prefix="bench-split-")
    _build(root, True)  # everything upstream, once
    times: dict[bool, list[float]] = {True: [], False: []}
    sizes: dict[bool, int] = {}
    for _ in range(REPEATS):
        for cubemaps in (True, False):
            shutil.rmtree(Path(root) / "manifests" / "split", ignore_errors=True)
            shutil.rmtree(Path(root) / "outputs" / "split", ignore_errors=True)
            times[cubemaps].append(_build(root, cubemaps, only="split"))
            sizes[cubemaps] = _dataset_bytes(root)
    on, off = statistics.median(times[True]), statistics.median(times[False])
    print(f"split stage, median of {REPEATS}: with cubemaps {on:.2f} s, without {off:.2f} s, ratio {on / off:.2f}")
    print(f"dataset on disk: with cubemaps {sizes[True] / 2**20:.1f} MiB, without {sizes[False] / 2**20:.1f} MiB, "
          f"ratio {sizes[True] / sizes[False]:.2f}")
    # The last build was without cubemaps: rebuild the split with them for the export.
    shutil.rmtree(Path(root) / "manifests" / "split", ignore_errors=True)
    _build(root, True, only="split")
    for fmt in FORMATS:
        per_probe = []
        for _ in range(REPEATS):
            out = tempfile.mkdtemp(prefix="bench-export-")
            t0 = time.perf_counter()
            doc = export_dataset(root, fmt, out)
            n = sum(e["kind"] == "probe" for e in doc["files"])
            per_probe.append((time.perf_counter() - t0) / max(n, 1))
            shutil.rmtree(out)
        print(f"export {fmt}: median {1e3 * statistics.median(per_probe):.1f} ms per probe ({n} probes, with images)")
    if len(sys.argv) < 2:
        shutil.rmtree(root)


if __name__ == "__main__":
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    main()
