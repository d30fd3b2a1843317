"""Contact sheets: a camera image with its probes marked, and each probe's light, SH and depth crosses.

Figures are built on ``matplotlib.figure.Figure`` (no pyplot), so nothing global changes and
no display is needed. Every light panel of one sheet uses the same exposure (the image's
median luminance → 0.18) and a plain gamma, as the paper's previews: dark probes look dark.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib import colormaps
from matplotlib import patheffects
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from svlight.report.cubemap_layout import cubemap_to_cross, face_label_positions
from svlight.imaging.tonemap import median_exposure, tonemap
from svlight.sh.basis import lmax_of
from svlight.sh.reconstruct import reconstruct_cubemap

QUADRANT_COLOURS = ("#e6194b", "#3cb44b", "#4363d8", "#f58231")  # one per quadrant 0..3
DPI = 80
_OUTLINE = (patheffects.withStroke(linewidth=2.5, foreground="black"),)


@dataclass(frozen=True)
class ProbePanel:
    """What a sheet shows of one probe; arrays are None where a stage did not produce them."""

    probe_id: str
    quadrant: int
    status: str  # "kept", "filtered", "not sampled", "not rendered", ...
    u: int | None = None
    v: int | None = None
    reason: str | None = None
    light: np.ndarray | None = None  # [6, n, n, 3] linear radiance
    depth: np.ndarray | None = None  # [6, n, n] metres
    light_sh: np.ndarray | None = None  # [K, 3]
    far_m: float | None = None  # the depth given to misses
    mean_intensity: float | None = None
    light_residual: float | None = None


@dataclass(frozen=True)
class ImagePanel:
    image_id: str
    rgb: np.ndarray  # [H, W, 3] linear HDR
    probes: tuple[ProbePanel, ...]


def _rgba_cross(cube: np.ndarray, exposure: float) -> np.ndarray:
    ldr = tonemap(cube, exposure)  # uint8 [6, n, n, 3]
    alpha = np.full(ldr.shape[:-1] + (1,), 255, np.uint8)
    return cubemap_to_cross(np.concatenate([ldr, alpha], axis=-1), fill=0)  # empty cells transparent


def _label_faces(ax: Axes, n: int) -> None:
    size = 7 if n < 16 else 8
    for name, x, y in face_label_positions(n):
        ax.text(x, y, "-Z view" if name == "-Z" else name, ha="center", va="center", color="white", fontsize=size,
                alpha=0.85, path_effects=list(_OUTLINE))


def _blank(ax: Axes, message: str) -> None:
    ax.set_axis_off()
    ax.text(0.5, 0.5, message, ha="center", va="center", transform=ax.transAxes, fontsize=10, color="0.4",
            wrap=True)


def _cross_axes(ax: Axes) -> None:
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)


def draw_light(ax: Axes, cube: np.ndarray | None, exposure: float, title: str) -> None:
    """A light cubemap as a tonemapped cross."""
    if cube is None:
        _blank(ax, "no light probe")
        return
    ax.imshow(_rgba_cross(cube, exposure), interpolation="nearest")
    _label_faces(ax, cube.shape[1])
    _cross_axes(ax)
    ax.set_title(title, fontsize=10)


def sh_cubemap(light_sh: np.ndarray, n: int) -> np.ndarray:
    """The SH reconstruction on an n-texel cubemap, negative ringing lobes clipped to 0 for display."""
    return np.maximum(reconstruct_cubemap(np.asarray(light_sh, np.float64), n), 0.0)


def draw_depth(fig: Figure, ax: Axes, depth: np.ndarray | None, far_m: float | None, title: str) -> None:
    """A depth cubemap as a colormapped cross with a colorbar in metres; misses (far) in white."""
    if depth is None:
        _blank(ax, "no depth probe")
        return
    depth = np.asarray(depth, np.float64)
    far = float(far_m) if far_m is not None else np.inf
    hit = depth < far
    vmax = float(depth[hit].max()) if hit.any() else (far if np.isfinite(far) else 1.0)
    cmap = colormaps["viridis"].with_extremes(over="white", bad=(0, 0, 0, 0))
    cross = np.ma.masked_invalid(cubemap_to_cross(depth))
    im = ax.imshow(cross, cmap=cmap, vmin=0.0, vmax=max(vmax, 1e-3), interpolation="nearest")
    _label_faces(ax, depth.shape[1])
    _cross_axes(ax)
    ax.set_title(title, fontsize=10)
    missed = not hit.all()
    bar = fig.colorbar(im, ax=ax, fraction=0.035, pad=0.02, extend="max" if missed else "neither")
    bar.set_label("distance (m)" + (f"; white: no hit ({far:g} m)" if missed else ""), fontsize=9)
    bar.ax.tick_params(labelsize=8)


def draw_image(ax: Axes, panel: ImagePanel, exposure: float, highlight: str | None = None) -> None:
    """The tonemapped image with quadrant guides and each probe marked and numbered by quadrant."""
    h, w = panel.rgb.shape[:2]
    ax.imshow(tonemap(panel.rgb, exposure), interpolation="nearest" if w < 200 else "antialiased")
    ax.axvline(w / 2 - 0.5, color="white", lw=0.8, ls=":", alpha=0.6)
    ax.axhline(h / 2 - 0.5, color="white", lw=0.8, ls=":", alpha=0.6)
    size = max(w, h)
    for p in panel.probes:
        if p.u is None or p.v is None:
            continue
        colour = QUADRANT_COLOURS[p.quadrant % 4]
        faded = highlight is not None and p.probe_id != highlight
        marker = "X" if p.status == "filtered" else "o"
        ax.plot(p.u, p.v, marker=marker, ms=11, mfc=colour, mec="white", mew=1.5, alpha=0.35 if faded else 1.0)
        ax.text(p.u + 0.025 * size, p.v - 0.025 * size, f"q{p.quadrant}", color="white", fontsize=11,
                fontweight="bold", path_effects=list(_OUTLINE), alpha=0.35 if faded else 1.0)
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    ax.set_xticks([])
    ax.set_yticks([])


def _probe_caption(p: ProbePanel) -> str:
    bits = [f"q{p.quadrant}  {p.probe_id}", p.status]
    if p.u is not None:
        bits.append(f"pixel ({p.u}, {p.v})")
    if p.mean_intensity is not None:
        bits.append(f"mean intensity {p.mean_intensity:.3g}")
    if p.light_residual is not None:
        bits.append(f"light SH residual {p.light_residual:.2f}")
    if p.reason:
        bits.append(p.reason)
    return "  ·  ".join(bits)


def _draw_probe_panels(fig: Figure, axes: list[Axes], p: ProbePanel, exposure: float) -> None:
    draw_light(axes[0], p.light, exposure, "light probe")
    if p.light_sh is not None and p.light is not None:
        title = f"SH reconstruction (l ≤ {lmax_of(len(p.light_sh))}; negative lobes black)"
        draw_light(axes[1], sh_cubemap(p.light_sh, p.light.shape[1]), exposure, title)
    else:
        _blank(axes[1], "no SH fit" + (f" ({p.status})" if p.status != "kept" else ""))
    draw_depth(fig, axes[2], p.depth, p.far_m, "depth probe")


def image_sheet(panel: ImagePanel, out_png: str) -> str:
    """One PNG: the image with its probes, then per placed probe its light, SH reconstruction and depth crosses."""
    exposure = median_exposure(panel.rgb)
    placed = sorted((p for p in panel.probes if p.u is not None), key=lambda p: p.quadrant)
    unplaced = sorted((p for p in panel.probes if p.u is None), key=lambda p: p.quadrant)
    h, w = panel.rgb.shape[:2]
    image_h, row_h, top = 5.4, 4.3, 0.9 + 0.3 * bool(unplaced)
    fig = Figure(figsize=(15, image_h + row_h * max(len(placed), 1) + top), dpi=DPI)
    heights = [image_h] + [row_h] * max(len(placed), 1)
    grid = fig.add_gridspec(len(heights), 3, height_ratios=heights, hspace=0.3, wspace=0.04,
                            left=0.02, right=0.97, top=1 - top / fig.get_figheight(), bottom=0.01)
    fig.suptitle(f"{panel.image_id}   ({w}×{h}, exposure ×{exposure:.3g}, gamma 2.2; "
                 "● probe, ✕ dropped by the filter)", fontsize=13, y=1 - 0.25 / fig.get_figheight())
    if unplaced:
        text = "no probe placed in " + "; ".join(f"q{p.quadrant} ({p.reason or p.status})" for p in unplaced)
        fig.text(0.5, 1 - 0.6 / fig.get_figheight(), text, ha="center", va="top", fontsize=11, color="#b00000")
    draw_image(fig.add_subplot(grid[0, :]), panel, exposure)
    if not placed:
        _blank(fig.add_subplot(grid[1, :]), "no probes placed in this image")
    for i, p in enumerate(placed, start=1):
        axes = [fig.add_subplot(grid[i, j]) for j in range(3)]
        _draw_probe_panels(fig, axes, p, exposure)
        axes[0].text(0.0, 1.17, _probe_caption(p), transform=axes[0].transAxes, fontsize=11,
                     color=QUADRANT_COLOURS[p.quadrant % 4], fontweight="bold", ha="left", va="bottom")
    fig.savefig(out_png, dpi=DPI)
    return out_png


def probe_sheet(panel: ImagePanel, probe_id: str, out_png: str) -> str:
    """One PNG for one probe: the image with it marked, its light cross, SH reconstruction and depth."""
    p = next(q for q in panel.probes if q.probe_id == probe_id)
    exposure = median_exposure(panel.rgb)
    fig = Figure(figsize=(14, 9.4), dpi=DPI)
    grid = fig.add_gridspec(2, 2, hspace=0.22, wspace=0.08, left=0.02, right=0.95, top=0.9, bottom=0.02)
    fig.suptitle(_probe_caption(p) + f"\nexposure ×{exposure:.3g}, gamma 2.2", fontsize=12,
                 color=QUADRANT_COLOURS[p.quadrant % 4])
    ax_img = fig.add_subplot(grid[0, 0])
    draw_image(ax_img, panel, exposure, highlight=probe_id)
    ax_img.set_title(panel.image_id, fontsize=10)
    _draw_probe_panels(fig, [fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 0]),
                             fig.add_subplot(grid[1, 1])], p, exposure)
    fig.savefig(out_png, dpi=DPI)
    return out_png


def panorama_sheet(panoramas: list[tuple[str, np.ndarray]], out_png: str) -> str:
    """Latlong panoramas ``[H, W, 3]`` in a two-column grid, each at its own median exposure."""
    cols = 2 if len(panoramas) > 1 else 1
    rows = max(1, -(-len(panoramas) // cols))
    fig = Figure(figsize=(7.2 * cols, 3.9 * rows), dpi=DPI, layout="constrained")
    for i, (name, latlong) in enumerate(panoramas):
        ax = fig.add_subplot(rows, cols, i + 1)
        exposure = median_exposure(latlong)
        ax.imshow(tonemap(latlong, exposure), interpolation="nearest" if latlong.shape[1] < 256 else "antialiased")
        ax.set_title(f"{name}   (exposure ×{exposure:.3g}; max radiance {float(latlong.max()):.3g})", fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
    if not panoramas:
        _blank(fig.add_subplot(), "no panoramas")
    fig.savefig(out_png, dpi=DPI)
    return out_png
