"""Checkpoints: plain tensors and lists only (weights_only loads them), exact RNG restore, and no
code from data files: a checkpoint or weights file carrying a pickled callable is refused, not run."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
import pytest
import torch

from pipeline_helpers import run_cli
from svlight.train.checkpoint import (CheckpointError, TrainState, load_checkpoint, load_weights_file,
                                      save_checkpoint)
from svlight.train.densenet import DenseNet121Trunk, load_torchvision_state_dict


class _RunsCode:
    """Unpickling this calls ``exec``: it creates the marker file."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (exec, (f"open({str(self.marker)!r}, 'w').close()",))


def _tiny() -> tuple[torch.nn.Module, torch.optim.Optimizer]:
    torch.manual_seed(0)
    model = torch.nn.Sequential(torch.nn.Linear(4, 3), torch.nn.BatchNorm1d(3))
    opt = torch.optim.Adam(model.parameters(), lr=1e-3, betas=(0.9, 0.999))
    model(torch.randn(5, 4)).sum().backward()
    opt.step()
    return model, opt


def test_checkpoints_load_with_weights_only_and_restore_every_rng(tmp_path: Path) -> None:
    model, opt = _tiny()
    path = tmp_path / "last.pt"
    np.random.seed(3)
    random.seed(4)
    torch.manual_seed(5)
    save_checkpoint(path, model, opt, TrainState(step=7, epoch=1, batch=2), {"dataset": "d"})
    expected = (np.random.random(3), random.random(), torch.rand(3))
    payload = torch.load(path, weights_only=True)  # nothing but tensors and plain containers
    assert payload["state"] == {"step": 7, "epoch": 1, "batch": 2}

    fresh, fresh_opt = _tiny()
    np.random.seed(99)
    random.seed(99)
    torch.manual_seed(99)
    state, extra = load_checkpoint(path, fresh, fresh_opt)
    assert state == TrainState(7, 1, 2) and extra == {"dataset": "d"}
    got = (np.random.random(3), random.random(), torch.rand(3))
    assert np.array_equal(got[0], expected[0]) and got[1] == expected[1] and torch.equal(got[2], expected[2])
    for a, b in zip(model.state_dict().values(), fresh.state_dict().values()):
        assert torch.equal(a, b)
    assert fresh_opt.state_dict()["state"][0]["exp_avg"].equal(opt.state_dict()["state"][0]["exp_avg"])


def test_a_checkpoint_carrying_a_pickled_callable_is_not_run(tmp_path: Path) -> None:
    marker = tmp_path / "code-ran"
    model, opt = _tiny()
    path = tmp_path / "evil.pt"
    torch.save({"format": 2, "model": model.state_dict(), "optimizer": None,
                "state": {"step": 0, "epoch": 0, "batch": 0}, "rng": _RunsCode(marker), "extra": {}}, path)
    with pytest.raises(CheckpointError, match=rf"{path}: refused: it needs code"):
        load_checkpoint(path, model)
    assert not marker.exists()
    with pytest.raises(CheckpointError):
        load_torchvision_state_dict(DenseNet121Trunk(n_blocks=1), path)  # the --pretrained path
    assert not marker.exists()
    torch.load(path, weights_only=False)  # the same file loaded unsafely does run it: the test is live
    assert marker.exists()


def test_unreadable_and_foreign_files_get_one_line(tmp_path: Path) -> None:
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a torch file")
    with pytest.raises(CheckpointError, match="junk.pt: not a readable torch file"):
        load_weights_file(junk)
    old = tmp_path / "old.pt"
    torch.save({"format": 1, "model": {}}, old)
    with pytest.raises(CheckpointError, match="checkpoint format 1, expected 2"):
        load_checkpoint(old, torch.nn.Linear(1, 1))
    with pytest.raises(FileNotFoundError):
        load_weights_file(tmp_path / "absent.pt")


def test_predict_refuses_such_a_checkpoint_with_an_error_line(tmp_path: Path) -> None:
    marker = tmp_path / "code-ran"
    path = tmp_path / "evil.pt"
    torch.save({"format": 2, "model": _RunsCode(marker)}, path)
    import matplotlib.image as mpimg

    mpimg.imsave(tmp_path / "photo.png", np.full((60, 80, 3), 0.5, np.float32))
    res = run_cli("predict", str(path), str(tmp_path / "photo.png"), "--at", "10,10",
                  "--out", str(tmp_path / "p.png"))
    assert res.returncode == 2, res.stdout + res.stderr
    assert res.stderr.startswith("error:") and "refused" in res.stderr and "Traceback" not in res.stderr
    assert not marker.exists()


def test_junk_file_is_a_checkpoint_error(tmp_path):
    import pytest

    from svlight.train.checkpoint import CheckpointError, load_weights_file

    junk = tmp_path / "junk.pth"
    junk.write_bytes(b"this is not a torch file\n" * 8)
    with pytest.raises(CheckpointError, match="not a readable torch file"):
        load_weights_file(junk)
