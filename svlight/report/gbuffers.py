"""Per-camera G-buffer sheets: the image, its albedo, normal and depth AOVs, and each probe's 7x7 targets.

The 7x7 albedo and shading are the albedo/shading decoder's targets (paper §4.2), computed here
with the dataset's own ``patch_targets`` from the stored image and albedo, so the sheet shows
exactly what training reads. Figures use ``matplotlib.figure.Figure`` (no pyplot, no display).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

from svlight.dataset.targets import patch_bounds, patch_targets
from svlight.imaging.tonemap import median_exposure, tonemap

DPI = 80
QUADRANT_COLOURS = ("#e6194b", "#3cb44b", "#4363d8", "#f58231")  # as the contact sheets


@dataclass(frozen=True)
class ProbeTargets:
    probe_id: str
    quadrant: int
    u: int
    v: int
    albedo: np.ndarray  # [7, 7, 3] mean albedo per patch cell
    shading: np.ndarray  # [7, 7] mean shading (luminance of the image / luminance of the albedo)


def probe_targets(rgb: np.ndarray, albedo: np.ndarray, probes: list[tuple[str, int, int, int]]) -> list[ProbeTargets]:
    """The 7x7 targets of each ``(probe_id, quadrant, u, v)``, as the dataset stores them."""
    out = []
    for pid, q, u, v in probes:
        alb, sh = patch_targets(rgb, albedo, int(u), int(v))
        out.append(ProbeTargets(pid, int(q), int(u), int(v), alb, sh))
    return out


def normal_rgb(normal: np.ndarray) -> np.ndarray:
    """World normals as colours (x, y, z) -> (r, g, b) = (n + 1) / 2; black where nothing was hit."""
    hit = np.linalg.norm(normal, axis=-1, keepdims=True) > 0
    return np.where(hit, (np.clip(normal, -1, 1) + 1.0) / 2.0, 0.0)


def gbuffer_sheet(image_id: str, rgb: np.ndarray, albedo: np.ndarray, normal: np.ndarray, depth: np.ndarray,
                  targets: list[ProbeTargets], out_png: str) -> str:
    """Top row: image, albedo, normals, depth; below, per probe: its patch outline, 7x7 albedo, 7x7 shading."""
    rgb, albedo = np.asarray(rgb, np.float32), np.asarray(albedo, np.float32)
    normal, depth = np.asarray(normal, np.float32), np.asarray(depth, np.float32)
    h, w = depth.shape
    n_rows = 1 + (1 if targets else 0)
    cols = max(4, 2 * len(targets))
    fig = Figure(figsize=(3.0 * 4, 2.6 * n_rows + 0.4), dpi=DPI)
    grid = fig.add_gridspec(n_rows, cols)
    top = [fig.add_subplot(grid[0, i * cols // 4:(i + 1) * cols // 4]) for i in range(4)]
    exposure = median_exposure(rgb)
    top[0].imshow(tonemap(rgb, exposure))
    top[0].set_title("image (median → 0.18)")
    for t in targets:
        xs, ys = patch_bounds(t.u, t.v, w, h)
        colour = QUADRANT_COLOURS[t.quadrant % 4]
        top[0].plot([xs[0], xs[-1], xs[-1], xs[0], xs[0]], [ys[0], ys[0], ys[-1], ys[-1], ys[0]], color=colour, lw=1)
        top[0].plot([t.u], [t.v], "+", color=colour, ms=8, mew=2)
    top[0].set_xlim(-0.5, w - 0.5)  # patches reaching past the border are clipped, as their cells are padded
    top[0].set_ylim(h - 0.5, -0.5)
    top[1].imshow(np.clip(albedo, 0, 1) ** (1 / 2.2))
    top[1].set_title("albedo (gamma 2.2)")
    top[2].imshow(normal_rgb(normal))
    top[2].set_title("world normal (n+1)/2")
    hit = depth > 0
    shown = np.where(hit, depth, np.nan)
    im = top[3].imshow(shown, cmap="viridis", vmin=0.0, vmax=float(np.nanmax(shown)) if hit.any() else 1.0)
    top[3].set_title(f"depth, m ({int((~hit).sum())} px no hit)")
    fig.colorbar(im, ax=top[3], fraction=0.046, pad=0.02)
    for ax in top:
        ax.set_axis_off()
    if targets:
        for i, t in enumerate(targets):
            # Each probe on its own scale; masked cells (a window, the sky, an emitter: NaN) show in red.
            finite = t.shading[np.isfinite(t.shading)]
            s_max = max(float(np.percentile(finite, 95)), 1e-6) if finite.size else 1.0
            a = fig.add_subplot(grid[1, 2 * i])
            a.imshow(np.clip(t.albedo, 0, 1) ** (1 / 2.2), interpolation="nearest")
            a.set_title(f"q{t.quadrant} albedo", color=QUADRANT_COLOURS[t.quadrant % 4], fontsize=9)
            s = fig.add_subplot(grid[1, 2 * i + 1])
            grey = colormaps["gray"].with_extremes(bad="#d04040")
            s.imshow(np.ma.masked_invalid(t.shading), cmap=grey, vmin=0.0, vmax=s_max, interpolation="nearest")
            s.set_title(f"q{t.quadrant} shading ≤{s_max:.3g}", color=QUADRANT_COLOURS[t.quadrant % 4], fontsize=9)
            for ax in (a, s):
                ax.set_axis_off()
    fig.suptitle(f"{image_id}: G-buffers and the 7×7 albedo / shading targets of each probe", fontsize=12)
    fig.tight_layout()
    fig.savefig(out_png)
    return out_png
