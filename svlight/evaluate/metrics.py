"""Error measures of the paper's Tables 3-5, per probe, and bootstrap confidence intervals.

- **SH MAE per degree group** (Tables 3-4: degrees 0, 1, 2–5): for one probe, the mean of
  |pred − true| over the coefficients of the group's degrees (1, 3 and 32 of them) *and* the three
  colour channels; the table value is the mean over probes.
- **Degree-1 angle**: the angle between the dominant light directions of the predicted and the true
  degree-1 coefficients. With this project's basis (Y_1,−1 = −c·y, Y_10 = c·z, Y_11 = −c·x) the
  first moment ∫ L(ω) ω dω of the luminance points along d = (−L_11, −L_1,−1, L_10)
  (``svlight.sh.direction.dominant_direction``, Rec. 709 luminance of the RGB coefficients), and
  angle = atan2(|d_p × d_t|, d_p · d_t), in degrees. Undefined (NaN) when a degree-1 lobe is zero;
  summaries skip NaNs.
- **Relighting RMSE**: sqrt of the mean over the object's pixels and the three channels of
  (pred − true)², in the linear radiance units of the probe (no normalisation).
- **si-RMSE** (scale-invariant, after Grosse et al. 2009, whole-object version): one scale α for all
  three channels, α = argmin_α Σ (α·pred − true)² = Σ pred·true / Σ pred² over the object's pixels
  and channels (α = 0 for an all-black prediction), then the RMSE of α·pred against true.
- **Bootstrap**: ``n`` resamples of the probes with replacement from a seeded generator; the interval
  is the (1−ci)/2 and (1+ci)/2 percentiles of the resampled means.
"""

from __future__ import annotations

import numpy as np

from svlight.sh.basis import degrees
from svlight.sh.direction import angle_between_deg, dominant_direction

DEGREE_GROUPS: dict[str, tuple[int, ...]] = {"0": (0,), "1": (1,), "2-5": (2, 3, 4, 5)}


def sh_mae_by_degree(pred: np.ndarray, true: np.ndarray) -> dict[str, np.ndarray]:
    """Per-probe MAE of each degree group: ``[N, 36, C]`` pairs -> ``{group: [N]}``."""
    pred, true = np.asarray(pred, np.float64), np.asarray(true, np.float64)
    if pred.shape != true.shape:
        raise ValueError(f"prediction {pred.shape} and truth {true.shape} differ")
    deg = degrees(int(np.sqrt(pred.shape[-2])) - 1)
    err = np.abs(pred - true)
    return {name: err[..., np.isin(deg, group), :].mean(axis=(-2, -1)) for name, group in DEGREE_GROUPS.items()}


def degree1_angle_deg(pred: np.ndarray, true: np.ndarray) -> np.ndarray:
    """Per-probe angle (degrees) between dominant directions of the degree-1 coefficients: ``[N]``."""
    return angle_between_deg(dominant_direction(np.asarray(pred)), dominant_direction(np.asarray(true)))


def rmse(pred: np.ndarray, true: np.ndarray) -> np.ndarray:
    """RMSE over the last two axes (pixels, channels): ``[..., P, C]`` pairs -> ``[...]``."""
    d = np.asarray(pred, np.float64) - np.asarray(true, np.float64)
    return np.sqrt(np.mean(d * d, axis=(-2, -1)))


def si_scale(pred: np.ndarray, true: np.ndarray) -> np.ndarray:
    """The least-squares scale α of ``pred`` onto ``true`` over (pixels, channels): ``[...]``."""
    pred, true = np.asarray(pred, np.float64), np.asarray(true, np.float64)
    num = np.sum(pred * true, axis=(-2, -1))
    den = np.sum(pred * pred, axis=(-2, -1))
    return np.divide(num, den, out=np.zeros_like(num), where=den > 0)


def si_rmse(pred: np.ndarray, true: np.ndarray) -> np.ndarray:
    """Scale-invariant RMSE: RMSE of α·pred against true with one α per object (all channels)."""
    alpha = si_scale(pred, true)
    return rmse(alpha[..., None, None] * np.asarray(pred, np.float64), true)


def bootstrap_ci(values: np.ndarray, n_boot: int = 1000, ci: float = 0.95, seed: int = 0) -> tuple[float, float, float]:
    """(mean, low, high): the mean of ``values`` (NaNs skipped) and its percentile bootstrap interval."""
    v = np.asarray(values, np.float64).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan"), float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    per_block = max(1, (1 << 22) // v.size)  # resamples per block: bounded memory for big test sets
    means = np.concatenate([v[rng.integers(0, v.size, size=(min(per_block, n_boot - s), v.size))].mean(axis=1)
                            for s in range(0, n_boot, per_block)])
    lo, hi = np.percentile(means, [50.0 * (1.0 - ci), 50.0 * (1.0 + ci)])
    return float(v.mean()), float(lo), float(hi)


def summarize(values: np.ndarray, n_boot: int = 1000, ci: float = 0.95, seed: int = 0) -> dict[str, float]:
    """``{"mean", "ci_low", "ci_high", "n"}`` of per-probe values."""
    mean, lo, hi = bootstrap_ci(values, n_boot, ci, seed)
    n = int(np.isfinite(np.asarray(values, np.float64)).sum())
    return {"mean": mean, "ci_low": lo, "ci_high": hi, "n": n}
