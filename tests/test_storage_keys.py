"""Content-addressed unit keys, canonical JSON, key-seeded randomness and array checksums."""

from __future__ import annotations

import numpy as np
import pytest

from svlight.storage.keys import (KEY_LENGTH, array_checksum, canonical_json, rng_for_key, seed_for_key,
                                   unit_key)

BASE = dict(stage="probes", version=1, config_slice={"probes": {"spp": 16, "face_size": 8}},
            input_keys=["k1", "k2"], seed=0, unit_id="img-0001")


def _key(**changes) -> str:
    args = {**BASE, **changes}
    return unit_key(args["stage"], args["version"], args["config_slice"], args["input_keys"], args["seed"],
                    args["unit_id"])


def test_canonical_json_is_stable_under_dict_order() -> None:
    a = {"b": {"y": 2, "x": [1, 2]}, "a": 1.5}
    b = {"a": 1.5, "b": {"x": [1, 2], "y": 2}}
    assert canonical_json(a) == canonical_json(b) == '{"a":1.5,"b":{"x":[1,2],"y":2}}'


def test_canonical_json_normalizes_types() -> None:
    assert canonical_json({"t": (1, 2)}) == canonical_json({"t": [1, 2]})
    assert canonical_json({"n": np.int64(3), "f": np.float32(0.5)}) == '{"f":0.5,"n":3}'
    assert canonical_json({1: "x"}) == '{"1":"x"}'
    for bad in (float("nan"), float("inf"), np.float64("-inf")):
        with pytest.raises(ValueError):
            canonical_json({"x": bad})


def test_unit_key_shape() -> None:
    key = _key()
    assert len(key) == KEY_LENGTH and int(key, 16) >= 0
    assert _key() == key  # deterministic


def test_unit_key_changes_with_every_part() -> None:
    keys = [
        _key(),
        _key(stage="probes2"),
        _key(version=2),
        _key(config_slice={"probes": {"spp": 17, "face_size": 8}}),
        _key(input_keys=["k1", "k3"]),
        _key(input_keys=["k1"]),
        _key(seed=1),
        _key(unit_id="img-0002"),
    ]
    assert len(set(keys)) == len(keys)


def test_unit_key_ignores_input_and_dict_order() -> None:
    assert _key(input_keys=["k2", "k1"]) == _key()
    assert _key(config_slice={"probes": {"face_size": 8, "spp": 16}}) == _key()


def test_rng_for_key_is_reproducible_and_key_specific() -> None:
    a = rng_for_key("abc").random(8)
    assert np.array_equal(a, rng_for_key("abc").random(8))
    assert not np.array_equal(a, rng_for_key("abd").random(8))
    assert not np.array_equal(a, rng_for_key("abc", "camera").random(8))
    assert np.array_equal(rng_for_key("abc", "camera").random(8), rng_for_key("abc", "camera").random(8))


def test_seed_for_key() -> None:
    seeds = {seed_for_key(f"k{i}") for i in range(200)}
    assert len(seeds) == 200 and all(0 <= s < 2**31 for s in seeds)
    assert seed_for_key("k1", "probe") == seed_for_key("k1", "probe") != seed_for_key("k1", "image")


def test_array_checksum_depends_on_dtype_shape_and_bytes() -> None:
    base = np.zeros(4, np.int32)
    sums = {
        array_checksum(base),
        array_checksum(np.zeros(4, np.float32)),  # same bytes, other dtype
        array_checksum(np.zeros((2, 2), np.int32)),  # same bytes, other shape
        array_checksum(np.array([0, 0, 0, 1], np.int32)),
        array_checksum(np.zeros(4, ">i4")),  # byte order is part of the dtype
    }
    assert len(sums) == 5
    assert array_checksum(base) == array_checksum(np.zeros(4, np.int32))


def test_array_checksum_ignores_memory_layout() -> None:
    a = np.arange(12, dtype=np.float64).reshape(3, 4)
    assert array_checksum(a.T) == array_checksum(np.ascontiguousarray(a.T))
    assert array_checksum(a[:, ::2]) == array_checksum(a[:, ::2].copy())
    assert array_checksum(a.T) != array_checksum(a)


def test_streamed_checksum_equals_whole_array_checksum():
    import numpy as np

    from svlight.storage.keys import array_checksum, streamed_array_checksum

    a = np.random.default_rng(0).random((10, 3, 2)).astype(np.float32)
    blocks = [a[i : i + 4] for i in range(0, 10, 4)]
    assert streamed_array_checksum(a.dtype, a.shape, blocks) == array_checksum(a)
    assert streamed_array_checksum(a.dtype, a.shape, blocks[:-1]) != array_checksum(a)


def test_store_checksum_reads_in_blocks(tmp_path):
    import numpy as np

    from svlight.storage.keys import array_checksum
    from svlight.storage.store import Store

    store = Store(str(tmp_path))
    a = np.arange(300, dtype=np.float32).reshape(100, 3)
    store.write_arrays("g", {"a": a})
    assert store.array_checksum("g", "a", items_per_read=7) == array_checksum(a)
