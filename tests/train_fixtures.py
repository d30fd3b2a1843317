"""Tiny consolidated datasets (SplitWriter + the layout's Parquet schemas) for training/eval tests.

Light SH come from random band-limited lighting: coefficients of degrees 0..5 only, drawn with a
1/(1+l)² decay and a positive ambient term, so they are exactly the SH of a smooth lighting.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
import torch
import pyarrow.parquet as pq

from svlight.dataset.layout import IMAGES_SCHEMA, PROBES_SCHEMA
from svlight.dataset.writer import SplitWriter
from svlight.storage.store import Store
from svlight.sh.basis import degrees
from svlight.train.checkpoint import TrainState, last_checkpoint, save_checkpoint
from svlight.train.image_io import write_exr
from svlight.train.model import SVLightNet


@pytest.fixture(autouse=True, scope="module")
def torch_one_thread():
    """Run the module's torch work on one thread, then restore the count.

    The test machine has 2 cores shared with other jobs; two OpenMP threads competing with them
    make a training step 10-20x slower, one thread does not.
    """
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def random_light_sh(rng: np.random.Generator, n: int) -> np.ndarray:
    """``[n, 36, 3]`` SH of random band-limited (l <= 5) lighting with a positive ambient term."""
    l = degrees(5).astype(np.float64)
    sh = rng.normal(size=(n, 36, 3)) * (0.6 / (1.0 + l) ** 2)[None, :, None]
    sh[:, 0, :] = rng.uniform(1.0, 3.0, size=(n, 1)) * rng.uniform(0.8, 1.2, size=(n, 3))
    return sh.astype(np.float32)


def _quadrant_pixel(rng: np.random.Generator, q: int, w: int, h: int) -> tuple[int, int]:
    bx, by = max(1, int(0.05 * w)), max(1, int(0.05 * h))
    x0, x1 = (bx, w // 2) if q % 2 == 0 else (w // 2, w - bx)
    y0, y1 = (by, h // 2) if q < 2 else (h // 2, h - by)
    return int(rng.integers(x0, x1)), int(rng.integers(y0, y1))


def write_dataset(path: str | Path, n_images: int = 6, hw: tuple[int, int] = (48, 64), probes_per_image: int = 4,
                  n_val: int = 2, seed: int = 0) -> str:
    """Write a dataset folder with ``n_images`` (the last ``n_val`` in val), each in its own house."""
    rng = np.random.default_rng(seed)
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    store = Store(str(path))
    h, w = hw
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    image_rows, probe_rows = [], []
    by_split: dict[str, dict[str, list]] = {"train": {}, "val": {}}
    for i in range(n_images):
        split = "val" if i >= n_images - n_val else "train"
        d = by_split[split]
        img_idx = len(d.setdefault("images", []))
        phase = rng.uniform(0, 2 * np.pi, 3)
        img = 0.6 + 0.5 * np.sin(xx[..., None] / w * 6 + phase) * np.cos(yy[..., None] / h * 4 + phase[::-1])
        img = img * rng.uniform(0.3, 2.0) + rng.uniform(0, 0.05, size=(h, w, 3))
        d["images"].append(img.astype(np.float16))
        image_id, house = f"img{i:03d}", f"house{i:03d}"
        image_rows.append({"image_id": image_id, "house_id": house, "scene_id": f"{house}-v0", "split": split,
                           "index": img_idx, "width": w, "height": h, "fov_deg": 60.0,
                           "camera_to_world": np.eye(4, dtype=np.float32).ravel().tolist()})
        light = random_light_sh(rng, probes_per_image)
        for q in range(probes_per_image):
            u, v = _quadrant_pixel(rng, q % 4, w, h)
            p_idx = len(d.setdefault("light_sh", []))
            d["light_sh"].append(light[q])
            d.setdefault("depth_sh", []).append(rng.normal(size=36).astype(np.float32) * 0.3
                                                + np.eye(36, dtype=np.float32)[0] * 8.0)
            d.setdefault("albedo", []).append(rng.uniform(0.1, 0.9, size=(7, 7, 3)).astype(np.float32))
            d.setdefault("shading", []).append(rng.uniform(0.2, 2.0, size=(7, 7)).astype(np.float32))
            probe_rows.append({"probe_id": f"{image_id}-{q}", "image_id": image_id, "house_id": house,
                               "split": split, "index": p_idx, "image_index": img_idx, "quadrant": q % 4,
                               "u": u, "v": v, "u_norm": (u + 0.5) / w, "v_norm": (v + 0.5) / h,
                               "position": [0.0, 1.0, 0.0], "normal": [0.0, 1.0, 0.0],
                               "mean_intensity": 1.0, "light_residual": 0.0, "depth_residual": 0.0})
    for split, d in by_split.items():
        n_img, n_probe = len(d.get("images", [])), len(d.get("light_sh", []))
        writer = SplitWriter(store, "", split, n_img, hw, n_probe)
        if n_img:
            writer.append("images", np.stack(d["images"]))
            for name in ("light_sh", "depth_sh", "albedo", "shading"):
                writer.append(name, np.stack(d[name]))
            rows = sorted((r for r in image_rows if r["split"] == split), key=lambda r: r["index"])
            writer.append("image_id", np.array([r["image_id"] for r in rows]))
            rows = sorted((r for r in probe_rows if r["split"] == split), key=lambda r: r["index"])
            writer.append("probe_id", np.array([r["probe_id"] for r in rows]))
        writer.checksums()  # raises unless every item was written
    pq.write_table(pa.Table.from_pylist(image_rows, schema=IMAGES_SCHEMA), path / "images.parquet")
    pq.write_table(pa.Table.from_pylist(probe_rows, schema=PROBES_SCHEMA), path / "probes.parquet")
    counts = {"images": n_images, "probes": len(probe_rows)}
    (path / "card.json").write_text(json.dumps({"name": "fixture", "counts": counts, "config": {},
                                                "stage_versions": {}, "versions": {}}))
    return str(path)


def write_real_images(folder: str | Path, n: int = 3, hw: tuple[int, int] = (40, 56), seed: int = 1) -> str:
    """A folder of unlabelled 'real' photographs: EXR and PNG mixed."""
    import matplotlib.image as mpimg

    rng = np.random.default_rng(seed)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for i in range(n):
        img = rng.uniform(0.0, 1.0, size=(*hw, 3)).astype(np.float32)
        if i % 2:
            mpimg.imsave(folder / f"photo_{i}.png", img)
        else:
            write_exr(folder / f"photo_{i}.exr", img * 2.0)
    return str(folder)


def write_untrained_run(path: str | Path, seed: int = 0) -> Path:
    """A run directory whose checkpoint holds a freshly initialised network."""
    torch.manual_seed(seed)
    save_checkpoint(last_checkpoint(path), SVLightNet(), None, TrainState())
    return Path(path)
