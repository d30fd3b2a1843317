"""Summary plots of a build: probe intensities vs the filter threshold, rejections, SH energy, fit residuals."""

from __future__ import annotations

from collections import Counter
from typing import Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from svlight.storage.manifest_query import reason_category, summarise_reasons  # noqa: F401  (re-exported for the report)

DPI = 80
KEPT, DROPPED = "#3cb44b", "#e6194b"


def _no_data(ax: Axes, message: str) -> None:
    ax.text(0.5, 0.5, message, ha="center", va="center", transform=ax.transAxes, fontsize=12, color="0.4")
    ax.set_xticks([])
    ax.set_yticks([])


def _save(fig: Figure, out_png: str) -> str:
    fig.savefig(out_png, dpi=DPI)
    return out_png


def intensity_histogram(mean_intensity: Sequence[float], threshold: float | None, out_png: str) -> str:
    """Histogram (log x) of probes' mean intensity, split at the filter threshold, with the threshold line."""
    x = np.asarray(mean_intensity, np.float64)
    fig = Figure(figsize=(7.5, 4.2), dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    ax.set_title("probe mean intensity (solid-angle weighted mean of RGB)")
    if x.size == 0:
        _no_data(ax, "no rendered probes")
        return _save(fig, out_png)
    positive = x[x > 0]
    zeros = int(np.count_nonzero(x <= 0))
    lo = float(positive.min()) if positive.size else 1e-4
    hi = float(positive.max()) if positive.size else 1.0
    if threshold:
        lo, hi = min(lo, threshold), max(hi, threshold)
    bins = np.geomspace(lo / 1.5, hi * 1.5, 31)
    t = threshold if threshold is not None else -np.inf
    ax.hist([positive[positive >= t], positive[positive < t]], bins=bins, stacked=True, color=[KEPT, DROPPED],
            label=[f"kept ({int(np.count_nonzero(positive >= t))})",
                   f"below threshold ({int(np.count_nonzero(positive < t)) + zeros})"])
    if threshold is not None:
        ax.axvline(threshold, color="black", ls="--", lw=1.5, label=f"filter threshold {threshold:g}")
    ax.set_xscale("log")
    ax.set_xlabel("mean intensity (linear radiance)")
    ax.set_ylabel("probes")
    ax.yaxis.get_major_locator().set_params(integer=True)
    if zeros:
        ax.text(0.01, 0.97, f"{zeros} black probe(s) not shown on the log axis", transform=ax.transAxes,
                va="top", fontsize=9, color=DROPPED)
    ax.legend(fontsize=9)
    return _save(fig, out_png)


def rejection_bars(reasons: Mapping[str, Counter], out_png: str) -> str:
    """Horizontal bar chart of rejected items per (stage, reason category)."""
    rows = [(stage, cat, n) for stage, counts in reasons.items()
            for cat, n in sorted(_categorise(counts).items(), key=lambda kv: -kv[1])]
    fig = Figure(figsize=(7.5, max(2.2, 1.3 + 0.4 * len(rows))), dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    ax.set_title("rejections per stage")
    if not rows:
        _no_data(ax, "no rejections in this build")
        return _save(fig, out_png)
    labels = [f"{stage}: {cat}" if len(cat) < 60 else f"{stage}: {cat[:57]}..." for stage, cat, _ in rows]
    counts = [n for _, _, n in rows]
    y = np.arange(len(rows))[::-1]
    ax.barh(y, counts, color=DROPPED, height=0.6)
    ax.set_ylim(-0.7, len(rows) - 0.3)
    ax.set_yticks(y, labels, fontsize=9)
    for yi, n in zip(y, counts):
        ax.text(n, yi, f" {n}", va="center", fontsize=9)
    ax.set_xlabel("rejected items")
    ax.set_xlim(0, max(counts) * 1.15)
    ax.xaxis.get_major_locator().set_params(integer=True)
    return _save(fig, out_png)


def _categorise(counts: Counter) -> Counter:
    return summarise_reasons(counts)


def energy_fractions(energy: np.ndarray) -> np.ndarray:
    """Per probe, each degree's share of the total SH energy ``[P, L+1]`` (0 for an all-zero probe)."""
    e = np.asarray(energy, np.float64)
    total = e.sum(axis=1, keepdims=True)
    return np.divide(e, total, out=np.zeros_like(e), where=total > 0)


def energy_per_degree_plot(energy: np.ndarray, out_png: str) -> str:
    """Box plot (log y) over probes of each SH degree's share of the light energy Σ_m,rgb c_lm²."""
    e = np.asarray(energy, np.float64).reshape(len(energy), -1) if len(energy) else np.zeros((0, 0))
    fig = Figure(figsize=(7.5, 4.2), dpi=DPI, layout="constrained")
    ax = fig.add_subplot()
    ax.set_title("light SH energy per degree (share of each probe's total)")
    if e.size == 0:
        _no_data(ax, "no SH fits")
        return _save(fig, out_png)
    frac = energy_fractions(e)
    floor = 1e-6  # a zero share cannot sit on a log axis
    ax.boxplot([np.maximum(frac[:, l], floor) for l in range(frac.shape[1])], positions=range(frac.shape[1]),
               widths=0.6, showmeans=True)
    ax.set_yscale("log")
    ax.set_xlabel("degree l")
    ax.set_ylabel("Σ_m,rgb c²  /  total")
    ax.set_xticks(range(frac.shape[1]), [str(l) for l in range(frac.shape[1])])
    ax.text(0.99, 0.97, f"{len(e)} probes; triangles: means", transform=ax.transAxes, ha="right", va="top",
            fontsize=9)
    return _save(fig, out_png)


def residual_histograms(light_residual: Sequence[float], depth_residual: Sequence[float], out_png: str) -> str:
    """Histograms of the relative L2 error of the SH fits, light and depth side by side."""
    fig = Figure(figsize=(10, 3.8), dpi=DPI, layout="constrained")
    for i, (name, values) in enumerate((("light", light_residual), ("depth", depth_residual))):
        ax = fig.add_subplot(1, 2, i + 1)
        ax.set_title(f"{name} SH fit residual (relative L2)")
        v = np.asarray(values, np.float64)
        v = v[np.isfinite(v)]
        if v.size == 0:
            _no_data(ax, "no SH fits")
            continue
        ax.hist(v, bins=min(30, max(5, v.size)), color="#4363d8")
        ax.axvline(float(np.median(v)), color="black", ls="--", lw=1.2, label=f"median {np.median(v):.3f}")
        ax.set_xlabel("‖L − L̂‖ / ‖L‖ over the sphere")
        ax.set_ylabel("probes")
        ax.yaxis.get_major_locator().set_params(integer=True)
        ax.legend(fontsize=9)
    return _save(fig, out_png)
