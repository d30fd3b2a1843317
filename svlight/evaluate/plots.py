"""PNG figures of an evaluation: SH error per degree group with CIs, and a grid of relit spheres."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from svlight.evaluate.metrics import DEGREE_GROUPS

DISPLAY_GAMMA = 2.2
DISPLAY_PEAK = 0.8  # each row's true render peaks here before the display gamma


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")  # files only; never a window
    import matplotlib.pyplot as plt

    return plt


def degree_error_bars(summary: dict, out_png: str | Path, title: str, group: str = "all") -> None:
    """Grouped bars of SH MAE per degree group, one bar per method, 95% CI as error bars.

    ``summary``: ``{method: {group: {"sh_mae_<g>": {"mean", "ci_low", "ci_high"}}}}``.
    """
    plt = _pyplot()
    methods = list(summary)
    degrees = list(DEGREE_GROUPS)
    x = np.arange(len(degrees))
    width = 0.8 / max(len(methods), 1)
    fig, ax = plt.subplots(figsize=(6.0, 3.6))
    for i, method in enumerate(methods):
        stats = [summary[method][group][f"sh_mae_{d}"] for d in degrees]
        mean = np.array([s["mean"] for s in stats])
        err = np.array([[m - s["ci_low"] for m, s in zip(mean, stats)], [s["ci_high"] - m for m, s in zip(mean, stats)]])
        ax.bar(x + (i - (len(methods) - 1) / 2) * width, mean, width, yerr=np.nan_to_num(err), capsize=3, label=method)
    ax.set_xticks(x, [f"degree {d}" for d in degrees])
    ax.set_ylabel("SH MAE")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out_png, dpi=100, bbox_inches="tight")
    plt.close(fig)


def relit_grid(true_imgs: np.ndarray, method_imgs: dict[str, np.ndarray], row_labels: list[str],
               out_png: str | Path) -> None:
    """Rows of relit spheres, true first then each method; ``[R, S, S, 3]`` linear images.

    Each row shares one display scale (its true render peaks at 0.8) so brightness errors show.
    """
    plt = _pyplot()
    cols = {"true": true_imgs, **method_imgs}
    n_rows = len(true_imgs)
    fig, axes = plt.subplots(n_rows, len(cols), figsize=(1.6 * len(cols), 1.6 * n_rows), squeeze=False)
    for r in range(n_rows):
        peak = float(np.max(true_imgs[r]))
        scale = DISPLAY_PEAK / peak if peak > 0 else 1.0
        for c, (name, imgs) in enumerate(cols.items()):
            ax = axes[r, c]
            ax.imshow(np.clip(np.clip(imgs[r] * scale, 0, None) ** (1 / DISPLAY_GAMMA), 0, 1))
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(name, fontsize=9)
            if c == 0:
                ax.set_ylabel(row_labels[r], fontsize=7)
    fig.tight_layout()
    fig.savefig(out_png, dpi=100, bbox_inches="tight")
    plt.close(fig)
