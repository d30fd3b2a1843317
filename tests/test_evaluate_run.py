"""evaluate(): tables and plots of a run on the fixture's val split; the center rule."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np

from svlight.evaluate.run import center_mask, evaluate
from svlight.pipeline.config_schema import EvaluateConfig

from train_fixtures import torch_one_thread, write_dataset, write_untrained_run  # noqa: F401  (autouse fixture)

METHODS = {"model", "global", "dataset_mean"}


def test_center_rule() -> None:
    # 640×480: diagonal 800; fraction 0.25 -> 200 px from the centre.
    u = np.array([0.5, (320 + 199) / 640, (320 + 201) / 640, 0.0])
    v = np.array([0.5, 0.5, 0.5, 0.0])
    np.testing.assert_array_equal(center_mask(u, v, 640, 480, 0.25), [True, True, False, False])


def test_evaluate_writes_tables_and_plots(tmp_path: Path) -> None:
    data = write_dataset(tmp_path / "ds", n_images=5, probes_per_image=4, n_val=2)
    run = write_untrained_run(tmp_path / "run")
    cfg = EvaluateConfig(bootstrap=50, relight_size=24, grid_rows=3, batch_size=8, max_probes=6)
    results = evaluate(str(run), data, str(tmp_path / "eval"), cfg, device="cpu", log=lambda _: None)
    out = tmp_path / "eval"
    for name in ("results.json", "results.md", "sh_error_by_degree.png", "relit_spheres.png"):
        assert (out / name).stat().st_size > 0, name
    assert mpimg.imread(out / "relit_spheres.png").shape[0] > mpimg.imread(out / "sh_error_by_degree.png").shape[0]
    saved = json.loads((out / "results.json").read_text())
    md = results.pop("markdown")
    assert saved == results and md == (out / "results.md").read_text()
    syn = saved["synthetic"]
    assert set(syn["summary"]) == METHODS
    counts = syn["counts"]
    assert counts["all"] == 6 and counts["center"] + counts["off_center"] == 6
    for method in METHODS:
        all_ = syn["summary"][method]["all"]
        for metric in ("sh_mae_0", "sh_mae_1", "sh_mae_2-5", "angle_deg", "sphere_rmse", "bunny_si_rmse"):
            s = all_[metric]
            assert s["n"] == 6 and s["ci_low"] <= s["mean"] <= s["ci_high"], (method, metric)
    # the perfect-global baseline knows the true mean light, so it beats an untrained network
    assert syn["summary"]["global"]["all"]["sh_mae_0"]["mean"] < syn["summary"]["model"]["all"]["sh_mae_0"]["mean"]
    assert "| 2-5 (MAE) |" in md and "Off-center" in md and "bunny_si_rmse" in md and "Real" not in md


def test_a_failed_evaluation_leaves_no_results_folder(tmp_path: Path) -> None:
    import pytest

    data = write_dataset(tmp_path / "ds", n_images=3, probes_per_image=2, n_val=1)
    bad = tmp_path / "run" / "last.pth"
    bad.parent.mkdir()
    bad.write_bytes(b"not a checkpoint")
    cfg = EvaluateConfig(bootstrap=10, relight_size=8, grid_rows=1, batch_size=4, max_probes=2)
    with pytest.raises(ValueError, match="last.pth"):
        evaluate(str(bad), data, str(tmp_path / "run" / "eval"), cfg, device="cpu", log=lambda _: None)
    assert not (tmp_path / "run" / "eval").exists()
    # a folder that was there before is the user's: it stays
    keep = tmp_path / "mine"
    keep.mkdir()
    with pytest.raises(ValueError):
        evaluate(str(bad), data, str(keep), cfg, device="cpu", log=lambda _: None)
    assert keep.is_dir()
