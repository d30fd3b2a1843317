"""Training loop: a CPU smoke run lowers the loss; a resumed run continues exactly."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from svlight.pipeline.config_schema import TrainConfig
from svlight.train.checkpoint import last_checkpoint
from svlight.train.densenet import DenseNet121
from svlight.train.loop import build_model, lr_at_epoch, planned_steps, train

from train_fixtures import torch_one_thread, write_dataset, write_real_images  # noqa: F401  (autouse fixture)

LOSS_KEYS = ("i_sh", "d_sh", "rs_mse", "rs_recons", "da", "total")


def _rows(run: Path) -> list[dict]:
    return [r for r in map(json.loads, (run / "metrics.jsonl").read_text().splitlines()) if r["split"] == "train"]


def test_schedule_helpers() -> None:
    cfg = TrainConfig(epochs=2, epochs_late=1, lr=1e-3, lr_late=1e-4)
    assert [lr_at_epoch(e, cfg) for e in range(3)] == [1e-3, 1e-3, 1e-4]
    assert planned_steps(cfg, 5) == 15
    assert planned_steps(TrainConfig(epochs=2, epochs_late=1, max_steps=4), 5) == 4


def test_smoke_training_lowers_the_loss(tmp_path: Path) -> None:
    # One train image with two probes: every step sees the same batch (no random augmentation).
    data = write_dataset(tmp_path / "ds", n_images=2, probes_per_image=2, n_val=1, seed=3)
    cfg = TrainConfig(batch_size=2, max_steps=4, loader_workers=0, exposure=(1.0, 1.0), gamma=(2.1, 2.1),
                      hflip=False, val_max_batches=1)
    lines: list[str] = []
    result = train(data, str(tmp_path / "run"), cfg, log=lines.append)
    rows = _rows(tmp_path / "run")
    assert [r["step"] for r in rows] == [1, 2, 3, 4]
    assert rows[-1]["total"] < 0.8 * rows[0]["total"]
    assert rows[-1]["i_sh"] < rows[0]["i_sh"]
    assert result["steps"] == 4 and result["val"] is not None and result["train"]["total"] == rows[-1]["total"]
    assert any("from scratch" in line for line in lines)
    run = tmp_path / "run"
    assert last_checkpoint(run).is_file()
    config = json.loads((run / "config.json").read_text())
    assert config["train"]["batch_size"] == 2 and config["pretrained"] is None
    header = (run / "metrics.csv").read_text().splitlines()[0].split(",")
    assert {"step", "total", "i_sh", "lr", "da_lambda"} <= set(header)


def test_resume_continues_exactly(tmp_path: Path) -> None:
    torch.use_deterministic_algorithms(True)
    try:
        data = write_dataset(tmp_path / "ds", n_images=6, probes_per_image=4, n_val=2)
        base = dict(batch_size=2, loader_workers=0, val_max_batches=1)
        # Four steps, resumed after two (mid-epoch: 16 train probes in batches of 2); each step of the
        # paper's network costs ~2 s on one thread, so the halves are as short as they can be.
        straight = train(data, str(tmp_path / "a"), TrainConfig(max_steps=4, **base), log=lambda _: None)
        train(data, str(tmp_path / "b"), TrainConfig(max_steps=2, **base), log=lambda _: None)
        # The second half runs with worker processes: the batches must not depend on that.
        resumed = train(data, str(tmp_path / "b"), TrainConfig(max_steps=4, **{**base, "loader_workers": 2}),
                        log=lambda _: None)
    finally:
        torch.use_deterministic_algorithms(False)
    a, b = _rows(tmp_path / "a"), _rows(tmp_path / "b")
    assert [r["step"] for r in b] == [1, 2, 3, 4]
    for ra, rb in zip(a, b):
        assert {k: ra[k] for k in LOSS_KEYS} == {k: rb[k] for k in LOSS_KEYS}, ra["step"]
    assert len({r["total"] for r in a}) == 4  # the batches really differ step to step
    assert straight["train"] == resumed["train"] and straight["val"] == resumed["val"]
    wa = torch.load(last_checkpoint(tmp_path / "a"), weights_only=False)["model"]
    wb = torch.load(last_checkpoint(tmp_path / "b"), weights_only=False)["model"]
    assert all(torch.equal(wa[k], wb[k]) for k in wa)


def test_rejects_a_batch_of_one(tmp_path: Path) -> None:
    data = write_dataset(tmp_path / "ds", n_images=2, n_val=1)
    with pytest.raises(ValueError, match="at least 2"):
        train(data, str(tmp_path / "run"), TrainConfig(batch_size=1), log=lambda _: None)


def test_pretrained_weights_reach_both_trunks(tmp_path: Path) -> None:
    torch.manual_seed(1)
    imagenet = DenseNet121().state_dict()  # torchvision's densenet121 names and shapes
    torch.save(imagenet, tmp_path / "densenet121.pth")
    lines: list[str] = []
    model = build_model(str(tmp_path / "densenet121.pth"), seed=0, log=lines.append)
    key = "features.denseblock2.denselayer3.conv1.weight"
    assert torch.equal(model.global_trunk.state_dict()[key], imagenet[key])
    assert torch.equal(model.local_trunk.state_dict()[key], imagenet[key])
    assert "both trunks" in lines[0]
    fresh = build_model(None, seed=0, log=lines.append)
    assert not torch.equal(fresh.global_trunk.state_dict()[key], imagenet[key])


def test_half_real_training_step(tmp_path: Path) -> None:
    data = write_dataset(tmp_path / "ds", n_images=3, probes_per_image=2, n_val=1)
    real = write_real_images(tmp_path / "real", n=2)
    cfg = TrainConfig(batch_size=4, max_steps=1, loader_workers=0, val_max_batches=1)
    result = train(data, str(tmp_path / "run"), cfg, real_dir=real, log=lambda _: None)
    (row,) = _rows(tmp_path / "run")
    assert row["da"] > 0 and row["da_lambda"] == 0.0 and result["train"]["total"] == row["total"]
    assert json.loads((tmp_path / "run" / "config.json").read_text())["real_images"] == 2
    with pytest.raises(FileNotFoundError):
        train(data, str(tmp_path / "run2"), cfg, real_dir=str(tmp_path / "ds" / "train.zarr"), log=lambda _: None)


def test_resume_with_other_settings_is_refused_naming_the_keys(tmp_path: Path) -> None:
    import dataclasses

    from svlight.train.checkpoint import TrainState, save_checkpoint
    from svlight.train.loop import CONFIG_NAME, RunConfigError, config_differences, stored_run_config

    run = tmp_path / "run"
    started = TrainConfig(batch_size=4, max_steps=2, loader_workers=0)
    (run / "checkpoints").mkdir(parents=True)
    (run / CONFIG_NAME).write_text(json.dumps({"train": json.loads(json.dumps(dataclasses.asdict(started))),
                                               "real_dir": None}))
    save_checkpoint(last_checkpoint(run), torch.nn.Linear(1, 1), None, TrainState(step=2))
    assert stored_run_config(run)["train"]["batch_size"] == 4
    # max_steps, loader workers and threads may change; the schedule may not
    assert config_differences(stored_run_config(run)["train"],
                              dataclasses.replace(started, max_steps=9, loader_workers=2, threads=1)) == []
    with pytest.raises(RunConfigError, match=r"train\.batch_size: 4 -> 2; train\.lr: 0\.0001 -> 0\.001"):
        train("unused", str(run), dataclasses.replace(started, batch_size=2, lr=1e-3), log=lambda _: None)
    with pytest.raises(RunConfigError, match="real_dir: None -> 'photos'"):
        train("unused", str(run), started, real_dir="photos", log=lambda _: None)
    (run / CONFIG_NAME).write_text("{not json")
    with pytest.raises(RunConfigError, match="unreadable run config"):
        stored_run_config(run)


def test_model_input_sizes_are_checked_before_anything_runs(tmp_path: Path) -> None:
    fixed = r"train\.image_size = \(320, 240\): the network's input is fixed at \(341, 256\)"
    with pytest.raises(ValueError, match=fixed):
        train("unused", str(tmp_path / "run"), TrainConfig(image_size=(320, 240)), log=lambda _: None)
    with pytest.raises(ValueError, match=r"train\.patch_size"):
        train("unused", str(tmp_path / "run"), TrainConfig(patch_size=128), log=lambda _: None)
    assert not (tmp_path / "run").exists()
