"""``svlight evaluate``: score a trained run on the val split (and real photographs) against baselines.

Center / off-center (the paper's Table 5 split, which it made by hand): a probe is **center** when
its pixel lies within ``center_fraction`` × the image diagonal of the image centre,
‖((u_norm − ½)·W, (v_norm − ½)·H)‖ ≤ f·√(W² + H²); real probes with a ``center`` flag in
``probes.json`` keep their flag.

Writes into ``out_dir``: ``results.json`` (every summary), ``results.md`` (tables as in the paper),
``sh_error_by_degree.png`` and ``relit_spheres.png`` (and ``real_*.png`` with real photographs).
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

import numpy as np
import torch

from svlight.dataset.reader import open_dataset
from svlight.evaluate.baselines import dataset_mean_sh, global_estimate, model_estimate
from svlight.evaluate.plots import degree_error_bars, relit_grid
from svlight.evaluate.real import envmap_renderer, load_real_folder, real_estimates
from svlight.sh.relight import OBJECT_NAMES, object_normals, relight_sh, to_image
from svlight.evaluate.report import results_markdown
from svlight.evaluate.scoring import SH_METRICS, relight_metric_names, score_probes, summarize_groups
from svlight.train.inference import checkpoint_path, load_model
from svlight.train.loop import resolve_device

if TYPE_CHECKING:  # the config lives with the pipeline; this library only reads its fields
    from svlight.pipeline.config_schema import EvaluateConfig

SPLIT = "val"


def center_mask(u_norm: np.ndarray, v_norm: np.ndarray, width: np.ndarray, height: np.ndarray,
                fraction: float) -> np.ndarray:
    """True where a probe is within ``fraction`` of the image diagonal of the image centre."""
    w, h = np.asarray(width, np.float64), np.asarray(height, np.float64)
    dist = np.hypot((np.asarray(u_norm) - 0.5) * w, (np.asarray(v_norm) - 0.5) * h)
    return dist <= fraction * np.hypot(w, h)


def _groups(center: np.ndarray) -> dict[str, np.ndarray]:
    return {"all": np.ones_like(center, bool), "center": center, "off_center": ~center}


def _json_ready(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _json_ready(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_ready(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not np.isfinite(x) else float(x)
    if isinstance(x, np.integer):
        return int(x)
    return x


def _part(split: str, scores: dict, center: np.ndarray, cfg: EvaluateConfig, objects: dict, rule: str) -> dict:
    groups = _groups(center)
    return {"split": split, "center_rule": rule, "counts": {g: int(m.sum()) for g, m in groups.items()},
            "metrics": list(SH_METRICS), "relight_metrics": list(relight_metric_names(objects)),
            "summary": summarize_groups(scores, groups, cfg.bootstrap, cfg.ci, cfg.seed)}


def _grid(out_png: Path, true_imgs: np.ndarray, estimates: dict[str, np.ndarray], rows: np.ndarray, n: int,
          nmap, labels: list[str]) -> None:
    """Relit-sphere grid of the probes ``rows``; estimates are ``[n, 36, 3]`` or one shared ``[36, 3]``."""
    method_imgs = {name: to_image(relight_sh(np.broadcast_to(e, (n, *np.shape(e)[-2:]))[rows], nmap.visible), nmap)
                   for name, e in estimates.items()}
    relit_grid(true_imgs, method_imgs, labels, out_png)


def evaluate(run_dir: str, dataset_path: str, out_dir: str, cfg: EvaluateConfig, *, real_dir: str | None = None,
             device: str = "auto", log: Callable[[str], Any] = print) -> dict:
    """Evaluate ``run_dir``'s checkpoint; write tables and plots to ``out_dir``.

    Returns the contents of ``results.json`` plus ``"markdown"``, the text of ``results.md``.
    Nothing is left behind on failure: a results folder this call created is removed again.
    """
    out = Path(out_dir)
    created = not out.exists()
    try:
        return _evaluate(run_dir, dataset_path, out, cfg, real_dir=real_dir, device=device, log=log)
    except BaseException:  # a bad checkpoint, an empty split, Ctrl-C: no half-written results folder
        if created and out.is_dir():
            shutil.rmtree(out, ignore_errors=True)
        raise


def _evaluate(run_dir: str, dataset_path: str, out: Path, cfg: EvaluateConfig, *, real_dir: str | None,
              device: str, log: Callable[[str], Any]) -> dict:
    dev = resolve_device(device)
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    ckpt = checkpoint_path(run_dir)
    model = load_model(ckpt, dev)
    ds = open_dataset(dataset_path)
    probes = ds.probes(SPLIT)
    if probes.num_rows == 0:
        raise ValueError(f"{dataset_path}: the {SPLIT} split has no probes to evaluate")
    all_true = ds.probe_arrays(SPLIT, probes["index"].to_numpy(), ["light_sh"])["light_sh"].astype(np.float64)
    global_all = global_estimate(all_true, probes["image_id"].to_numpy(zero_copy_only=False))
    rows = np.arange(probes.num_rows)
    if cfg.max_probes and probes.num_rows > cfg.max_probes:
        rows = np.sort(np.random.default_rng(cfg.seed).choice(probes.num_rows, cfg.max_probes, replace=False))
    log(f"evaluating {ckpt} on {len(rows)} {SPLIT} probes (device {dev})")
    out.mkdir(parents=True, exist_ok=True)  # only once the checkpoint and the dataset have loaded

    train_mean = dataset_mean_sh(ds, "train") if ds.probes("train").num_rows else None
    estimates = {"model": model_estimate(model, dataset_path, SPLIT, rows, dev, cfg.batch_size),
                 "global": global_all[rows]}
    if train_mean is not None:
        estimates["dataset_mean"] = train_mean
    objects = {name: object_normals(name, cfg.relight_size) for name in OBJECT_NAMES}
    true_sh = all_true[rows]
    scores = score_probes(true_sh, estimates, objects)

    images = ds.images_table(SPLIT).select(["image_id", "width", "height"]).to_pylist()
    size = {r["image_id"]: (r["width"], r["height"]) for r in images}
    sub = probes.take(rows)
    wh = np.array([size[i] for i in sub["image_id"].to_pylist()])
    center = center_mask(sub["u_norm"].to_numpy(), sub["v_norm"].to_numpy(), wh[:, 0], wh[:, 1], cfg.center_fraction)
    rule = f"center: within {cfg.center_fraction:g} of the image diagonal of the centre"
    results: dict[str, Any] = {"run_dir": str(run_dir), "checkpoint": str(ckpt), "dataset": str(dataset_path),
                               "config": dataclasses.asdict(cfg),
                               "synthetic": _part(SPLIT, scores, center, cfg, objects, rule)}

    shown = np.random.default_rng(cfg.seed).permutation(len(rows))[:cfg.grid_rows]
    sphere = objects["sphere"]
    _grid(out / "relit_spheres.png", to_image(relight_sh(true_sh[shown], sphere.visible), sphere), estimates,
          shown, len(rows), sphere, [str(p) for p in np.asarray(sub["probe_id"].to_pylist())[shown]])
    degree_error_bars(results["synthetic"]["summary"], out / "sh_error_by_degree.png",
                      f"SH error per degree, {SPLIT} split")

    if real_dir:
        scenes = load_real_folder(real_dir)
        rs = real_estimates(scenes, model, train_mean, dev, cfg.batch_size)
        log(f"real photographs: {len(scenes)} scenes, {len(rs.true_sh)} probes")
        real_scores = score_probes(rs.true_sh, rs.estimates, objects, envmap_renderer(rs.envs, objects))
        ruled = center_mask(rs.u_norm, rs.v_norm, rs.width, rs.height, cfg.center_fraction)
        real_center = np.array([r if c is None else bool(c) for c, r in zip(rs.center, ruled)], bool)
        results["real"] = _part("real", real_scores, real_center, cfg, objects,
                                rule + "; probes.json 'center' flags take precedence")
        shown_r = np.arange(min(cfg.grid_rows, len(rs.true_sh)))
        render = envmap_renderer(rs.envs, objects)
        _grid(out / "real_relit_spheres.png", to_image(render("sphere", shown_r), sphere), rs.estimates, shown_r,
              len(rs.true_sh), sphere, [f"{rs.scene[i]}#{i}" for i in shown_r])
        degree_error_bars(results["real"]["summary"], out / "real_sh_error_by_degree.png",
                          "SH error per degree, real photographs")

    results = _json_ready(results)
    markdown = results_markdown(results)
    (out / "results.json").write_text(json.dumps(results, indent=1, sort_keys=True))
    (out / "results.md").write_text(markdown)
    syn = results["synthetic"]["summary"]["model"]["all"]
    log(f"model on {SPLIT}: SH MAE degree 0 {syn['sh_mae_0']['mean']:.4f}, 1 {syn['sh_mae_1']['mean']:.4f}, "
        f"2-5 {syn['sh_mae_2-5']['mean']:.4f}; bunny si-RMSE {syn['bunny_si_rmse']['mean']:.4f}; wrote {out}")
    return {**results, "markdown": markdown}
