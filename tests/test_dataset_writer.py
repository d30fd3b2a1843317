"""SplitWriter: named dimensions, attributes, optional cubemaps, streamed checksums equal the stored arrays'."""

from __future__ import annotations

import numpy as np
import pytest
import zarr

from svlight.dataset.layout import DIMS, PROBE_ARRAYS, PROBE_CUBE_ARRAYS
from svlight.dataset.reader import Dataset
from svlight.dataset.writer import SplitWriter
from svlight.storage.keys import KEY_LENGTH, array_checksum
from svlight.storage.store import Store


def _fill(writer: SplitWriter, rng: np.random.Generator) -> None:
    for name, arr in writer.arrays.items():
        if name in ("sh_l", "sh_m", "face"):
            continue
        data = rng.random(arr.shape)
        if name in ("image_id", "probe_id"):
            data = np.array([f"{name}-{k}-" + "x" * int(rng.integers(0, 40)) for k in range(arr.shape[0])])
        for b in range(0, arr.shape[0], 3):  # blocks that do not line up with shards
            writer.append(name, data[b : b + 3])


def test_writer_names_every_dimension_and_checksums_what_it_stored(tmp_path) -> None:
    store = Store(str(tmp_path))
    w = SplitWriter(store, "ds", "train", 5, (6, 8), 7, face_size=4, group_attrs={"split": "train"},
                    array_attrs={"light_cube": {"units": "radiance"}})
    _fill(w, np.random.default_rng(0))
    sums = w.checksums()
    g = zarr.open_group(store.zarr_store("ds/train.zarr", read_only=True), mode="r")
    assert g.attrs["split"] == "train" and g["light_cube"].attrs["units"] == "radiance"
    for name in (*PROBE_ARRAYS, *PROBE_CUBE_ARRAYS, "images", "sh_l", "sh_m", "image_id", "probe_id", "face"):
        assert tuple(g[name].metadata.dimension_names) == DIMS[name]
        assert sums[f"zarr:ds/train.zarr:{name}"] == array_checksum(g[name][...])[:KEY_LENGTH]
        assert sums[f"zarr:ds/train.zarr:{name}"] == store.array_checksum("ds/train.zarr", name, items_per_read=2)
    assert g["face"][...].tolist() == ["+X", "-X", "+Y", "-Y", "+Z", "-Z"]
    assert g["probe_id"][...].tolist()[1].startswith("probe_id-1-")
    assert g["light_cube"].shape == (7, 6, 4, 4, 3) and g["depth_cube"].shape == (7, 6, 4, 4)
    assert g["sh_l"][...].tolist()[:4] == [0, 1, 1, 1] and g["sh_m"][...].tolist()[:4] == [0, -1, 0, 1]


def test_without_cubemaps_the_reader_says_so(tmp_path) -> None:
    store = Store(str(tmp_path))
    w = SplitWriter(store, "", "val", 2, (4, 4), 3)
    _fill(w, np.random.default_rng(1))
    w.checksums()
    assert not any(n in zarr.open_group(str(tmp_path / "val.zarr"), mode="r") for n in PROBE_CUBE_ARRAYS)
    with pytest.raises(FileNotFoundError, match="no probe cubemaps"):
        Dataset(store, "").probe_cubes("val", [0])


def test_an_unfinished_split_has_no_checksums(tmp_path) -> None:
    w = SplitWriter(Store(str(tmp_path)), "", "train", 2, (4, 4), 1)
    w.append("images", np.zeros((1, 4, 4, 3)))
    with pytest.raises(ValueError, match="images: 1 of 2 items written"):
        w.checksums()
