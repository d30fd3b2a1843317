"""Per-probe scores of several light estimates against the truth, and their grouped summaries.

The truth is given as SH (synthetic probes: the dataset's fit) and, for the relighting metrics,
optionally as a function that renders the test objects under the true lighting (real probes: the
full environment map, ``relight.relight_envmap``); without one the objects are relit by the true SH.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from svlight.evaluate.metrics import degree1_angle_deg, rmse, sh_mae_by_degree, si_rmse, summarize
from svlight.sh.relight import NormalMap, relight_sh

CHUNK = 128  # probes relit at once: bounds the [chunk, pixels, 3] renders in memory
SH_METRICS = ("sh_mae_0", "sh_mae_1", "sh_mae_2-5", "angle_deg")

# (object name, probe rows) -> true renders [rows, P, 3]
TrueRenderer = Callable[[str, np.ndarray], np.ndarray]


def relight_metric_names(objects: dict[str, NormalMap]) -> tuple[str, ...]:
    return tuple(f"{obj}_{m}" for obj in objects for m in ("rmse", "si_rmse"))


def score_probes(true_sh: np.ndarray, estimates: dict[str, np.ndarray], objects: dict[str, NormalMap],
                 true_render: TrueRenderer | None = None) -> dict[str, dict[str, np.ndarray]]:
    """``{method: {metric: [N]}}`` for SH MAE per degree group, degree-1 angle and relighting errors.

    An estimate is ``[N, 36, 3]`` or one ``[36, 3]`` shared by every probe (broadcast).
    """
    true_sh = np.asarray(true_sh, np.float64)
    n = len(true_sh)
    full = {name: np.broadcast_to(np.asarray(e, np.float64), true_sh.shape) for name, e in estimates.items()}
    scores: dict[str, dict[str, np.ndarray]] = {}
    for name, est in full.items():
        mae = sh_mae_by_degree(est, true_sh)
        scores[name] = {f"sh_mae_{g}": v for g, v in mae.items()}
        scores[name]["angle_deg"] = degree1_angle_deg(est, true_sh)
        for metric in relight_metric_names(objects):
            scores[name][metric] = np.zeros(n)
    for obj, nmap in objects.items():
        normals = nmap.visible
        for s in range(0, n, CHUNK):
            rows = np.arange(s, min(s + CHUNK, n))
            truth = true_render(obj, rows) if true_render is not None else relight_sh(true_sh[rows], normals)
            for name, est in full.items():
                pred = relight_sh(est[rows], normals)
                scores[name][f"{obj}_rmse"][rows] = rmse(pred, truth)
                scores[name][f"{obj}_si_rmse"][rows] = si_rmse(pred, truth)
    return scores


def summarize_groups(scores: dict[str, dict[str, np.ndarray]], groups: dict[str, np.ndarray], n_boot: int,
                     ci: float, seed: int) -> dict[str, dict[str, dict[str, dict[str, float]]]]:
    """``{method: {group: {metric: summary}}}`` over boolean probe masks ``groups``."""
    out: dict = {}
    for method, metrics in scores.items():
        out[method] = {}
        for group, mask in groups.items():
            out[method][group] = {m: summarize(v[mask], n_boot, ci, seed) for m, v in metrics.items()}
    return out
