"""The build root on a local path and on fsspec's in-memory filesystem: atomic puts, Zarr v3 units."""

from __future__ import annotations

import pickle
import uuid
from pathlib import Path
from typing import Iterator

import numpy as np
import pytest
import zarr

from svlight.storage.keys import array_checksum
from svlight.storage.store import TMP_MARK, Store

pytestmark = pytest.mark.filterwarnings("ignore:fs .* was not created with `asynchronous=True`")


@pytest.fixture(params=["local", "memory"])
def store(request: pytest.FixtureRequest, tmp_path: Path) -> Iterator[Store]:
    if request.param == "local":
        yield Store(str(tmp_path / "root"))
        return
    s = Store(f"memory://svlight-store-{uuid.uuid4().hex}")
    try:
        yield s
    finally:
        s.rm("")


def _unit_arrays(rng: np.random.Generator) -> dict[str, np.ndarray]:
    return {
        "hdr": rng.random((3, 4, 5, 3)).astype(np.float16) * 100,  # 3 items of 4x5 RGB
        "sh": rng.standard_normal((3, 36, 3)).astype(np.float32),
        "ids": np.arange(7, dtype=np.int32),
        "empty": np.zeros((0, 3), np.float32),
        "empty1d": np.zeros(0, np.int64),
    }


def test_put_atomic_and_read(store: Store) -> None:
    assert not store.exists("a/b/file.bin")
    store.put_atomic("a/b/file.bin", b"first")
    store.put_atomic("a/b/file.bin", b"second")  # overwrite
    assert store.exists("a/b/file.bin") and store.read_bytes("a/b/file.bin") == b"second"
    assert store.ls("a/b") == ["file.bin"]  # no temp file left behind
    store.put_atomic("a/b/empty.bin", b"")
    assert store.read_bytes("a/b/empty.bin") == b""


def test_ls_walk_rm(store: Store) -> None:
    for rel in ("x/2.txt", "x/1.txt", "x/sub/3.txt"):
        store.put_atomic(rel, rel.encode())
    assert store.ls("x") == ["1.txt", "2.txt", "sub"]
    assert store.ls("nothing/here") == []
    assert sorted(store.walk_files("x")) == ["x/1.txt", "x/2.txt", "x/sub/3.txt"]
    store.rm("x/sub")
    assert store.ls("x") == ["1.txt", "2.txt"]
    store.rm("x/missing")  # removing what is not there is a no-op
    assert list(store.walk_files("nothing")) == []


def test_write_read_arrays_round_trip(store: Store) -> None:
    arrays = _unit_arrays(np.random.default_rng(0))
    rel = Store.unit_array_rel("probes", "ab" + "0" * 30)
    assert rel == f"arrays/probes/ab/ab{'0' * 30}.zarr"
    sums = store.write_arrays(rel, arrays, attrs={"house_id": "h1", "n": 3, "nested": {"a": [1, 2]}})
    assert sums == {k: array_checksum(v) for k, v in arrays.items()}
    back = store.read_arrays(rel)
    assert sorted(back) == sorted(arrays)
    for name, arr in arrays.items():
        assert back[name].dtype == arr.dtype and back[name].shape == arr.shape, name
        assert np.array_equal(back[name], arr), name
        assert array_checksum(back[name]) == sums[name]
    assert store.read_arrays(rel, ["ids"]).keys() == {"ids"}
    assert store.read_attrs(rel) == {"house_id": "h1", "n": 3, "nested": {"a": [1, 2]}}


def test_chunk_is_one_item_and_shard_is_the_unit(store: Store) -> None:
    rel = "arrays/probes/cd/cd.zarr"
    store.write_arrays(rel, _unit_arrays(np.random.default_rng(1)))
    zs = store.zarr_store(rel, read_only=True)
    hdr = zarr.open_array(zs, path="hdr", mode="r")
    assert hdr.chunks == (1, 4, 5, 3) and hdr.shards == (3, 4, 5, 3)
    sh = zarr.open_array(zs, path="sh", mode="r")
    assert sh.chunks == (1, 36, 3) and sh.shards == (3, 36, 3)
    ids = zarr.open_array(zs, path="ids", mode="r")  # 1-D: not itemized by default
    assert ids.chunks == (7,) and ids.shards is None
    # One shard = one stored object holding all of the unit's items.
    data = [f for f in store.walk_files(f"{rel}/hdr") if not f.endswith("zarr.json")]
    assert len(data) == 1


def test_item_arrays_selects_what_is_itemized(store: Store) -> None:
    rel = "arrays/probes/ef/ef.zarr"
    arrays = _unit_arrays(np.random.default_rng(2))
    store.write_arrays(rel, arrays, item_arrays=("ids",))
    zs = store.zarr_store(rel, read_only=True)
    assert zarr.open_array(zs, path="ids", mode="r").chunks == (1,)
    assert zarr.open_array(zs, path="ids", mode="r").shards == (7,)
    assert zarr.open_array(zs, path="hdr", mode="r").shards is None
    assert np.array_equal(store.read_arrays(rel, ["hdr"])["hdr"], arrays["hdr"])


def test_rewrite_replaces_a_partial_group(store: Store) -> None:
    rel = "arrays/s/00/k.zarr"
    store.write_arrays(rel, {"a": np.ones((2, 2)), "b": np.zeros((2, 2))})
    store.write_arrays(rel, {"a": np.full((3, 2), 2.0)})  # a re-run after a killed attempt
    back = store.read_arrays(rel)
    assert list(back) == ["a"] and np.array_equal(back["a"], np.full((3, 2), 2.0))


def test_store_pickles_as_its_url(store: Store) -> None:
    store.put_atomic("f.txt", b"hello")
    twin = pickle.loads(pickle.dumps(store))
    assert twin.url == store.url and twin.read_bytes("f.txt") == b"hello"


def test_local_put_leaves_no_temp_file(tmp_path: Path) -> None:
    s = Store(str(tmp_path))
    for i in range(20):
        s.put_atomic("m/part.parquet", bytes([i]) * 100)
    assert [p.name for p in (tmp_path / "m").iterdir()] == ["part.parquet"]
    assert TMP_MARK not in "".join(s.ls("m"))
