"""Loader: shard-shuffled epochs cover every probe once, are seeded, worker-independent, half real."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import torch

from svlight.dataset.reader import open_dataset
from svlight.train.augment import flip_sh
from svlight.train.image_io import list_images
from svlight.train.batches import ProbeBatches, make_loader, shard_shuffled_order

from train_fixtures import torch_one_thread, write_dataset, write_real_images  # noqa: F401  (autouse fixture)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> str:
    # 20 train images -> two image shards (16 + 4), 2 probes each.
    return write_dataset(tmp_path_factory.mktemp("ds"), n_images=22, hw=(24, 32), probes_per_image=2, n_val=2)


def test_shard_shuffled_order_unit() -> None:
    shard_of = np.repeat([0, 1, 2], [5, 3, 4])
    order = shard_shuffled_order(shard_of, np.random.default_rng(0))
    assert sorted(order.tolist()) == list(range(12))
    runs = shard_of[order]
    assert (np.diff(runs) != 0).sum() == 2  # each shard visited in one contiguous run
    again = shard_shuffled_order(shard_of, np.random.default_rng(0))
    np.testing.assert_array_equal(order, again)


def test_epoch_covers_every_probe_once_and_is_seeded(dataset: str) -> None:
    batches = ProbeBatches(dataset, "train", 6, seed=5, drop_last=False)
    index = open_dataset(dataset).probes("train")["index"].to_numpy()
    orders = [batches.epoch_order(e) for e in (0, 1)]
    for order in orders:
        assert sorted(batches.probe_index[order].tolist()) == sorted(index.tolist())
        shards = batches.image_index[order] // batches.shard_size
        assert batches.shard_size == 16 and (np.diff(shards) != 0).sum() == 1
    assert not np.array_equal(orders[0], orders[1])  # a new shuffle every epoch
    np.testing.assert_array_equal(ProbeBatches(dataset, "train", 6, seed=5).epoch_order(1), orders[1])
    assert not np.array_equal(ProbeBatches(dataset, "train", 6, seed=6).epoch_order(1), orders[1])

    # The real iteration, with 2 worker processes, yields exactly that order, every probe once.
    batches.set_epoch(1)
    got = [b for b in make_loader(batches, workers=2)]
    seen = torch.cat([b["probe_index"] for b in got]).numpy()
    np.testing.assert_array_equal(seen, batches.probe_index[orders[1]])
    assert [len(b["probe_index"]) for b in got] == [6] * 6 + [4]
    assert all(not b["is_real"].any() for b in got)
    # ... and so does one process, starting from batch 4 (a resumed epoch).
    batches.set_epoch(1, start_batch=4)
    tail = [b for b in make_loader(batches, workers=0)]
    assert len(tail) == 3
    for a, b in zip(tail, got[4:]):
        for key in ("probe_index", "image", "light_sh", "patch"):
            torch.testing.assert_close(a[key], b[key], rtol=0, atol=0)


def test_drop_last_and_targets(dataset: str) -> None:
    batches = ProbeBatches(dataset, "train", 6, seed=0)
    assert batches.batches_per_epoch == 40 // 6
    b = batches.batch(0, 0)
    ds = open_dataset(dataset)
    # Augmentation scales light SH by the exposure only: the ratio to the stored SH is one number
    # per sample, after un-mirroring the flipped ones.
    stored = ds.probe_arrays("train", b["probe_index"].numpy())["light_sh"]
    for i in range(6):
        got = b["light_sh"][i].numpy()
        ratio = got[0] / stored[i][0]
        assert 0.16 <= ratio.mean() <= 3.0
        ok = [np.allclose(got, ratio.mean() * s, rtol=1e-4) for s in (stored[i], flip_sh(stored[i]))]
        assert any(ok)


def test_half_real_batches(dataset: str, tmp_path) -> None:
    real = write_real_images(tmp_path / "real", n=3)
    batches = ProbeBatches(dataset, "train", 4, seed=1, real_images=list_images(real))
    assert (batches.n_syn, batches.n_real) == (2, 2)
    assert batches.batches_per_epoch == 20
    b = batches.batch(0, 3)
    np.testing.assert_array_equal(b["is_real"].numpy(), [False, False, True, True])
    assert (b["probe_index"][:2] >= 0).all() and (b["probe_index"][2:] == -1).all()
    assert torch.isfinite(b["light_sh"][:2]).all() and torch.isnan(b["light_sh"][2:]).all()
    assert torch.isnan(b["albedo"][2:]).all() and torch.isfinite(b["image"]).all()
    assert 0 <= float(b["image"].min()) and float(b["image"].max()) <= 1
    assert b["coord_mask"][2:].sum() > 0
    again = batches.batch(0, 3)
    for key in ("image", "patch", "coord_mask"):
        torch.testing.assert_close(again[key], b[key], rtol=0, atol=0)
    other = batches.batch(1, 3)
    assert not torch.equal(other["image"][2:], b["image"][2:])
    # Spawned workers read EXR photographs even though this process already used Mitsuba (a forked
    # worker would hang); the iteration runs across an epoch boundary, batch indices included.
    batches.set_epoch(0, start_batch=19, end_epoch=2)
    got = list(itertools.islice(make_loader(batches, workers=1), 2))
    assert [(int(g["epoch"][0]), int(g["batch"][0])) for g in got] == [(0, 19), (1, 0)]
    assert got[0]["is_real"].sum() == 2
    torch.testing.assert_close(got[1]["image"], batches.batch(1, 0)["image"], rtol=0, atol=0)
