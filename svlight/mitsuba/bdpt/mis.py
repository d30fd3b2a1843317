"""Recursive multiple-importance-sampling bookkeeping for BDPT (power heuristic, β = 2).

Veach's MIS weight of strategy (s, t) for a path x_0..x_k (x_0 on a light, x_k the
sensor) is w = p_s² / Σ_j p_j², p_j the area-measure density of the path when its first j
vertices come from the light subpath and the others from the camera subpath. Instead of
re-walking both subpaths for every connection, every subpath vertex carries two running
quantities (Georgiev 2012, "Implementing vertex connection and merging", without the
merging terms), so each connection weight costs O(1):

- ``dvcm`` = 1 / p(x_i)²: p(x_i) the area density with which *this* subpath generated x_i;
- ``dvc``: the sum over all strategies that would have generated x_i and more of the
  vertices before it from the *other* side, divided by the pieces that depend on the vertex
  the connection will be made to (filled in at connection time).

At a connection the sum over the strategies on one side is
``m(p_other(x)) * (dvcm + m(p_rev(x)) * dvc)``, where ``p_other(x)`` is the area density
with which the other subpath would have generated x and ``p_rev(x)`` the solid-angle
density, at x, of scattering back towards the vertex before x. ``m`` squares (power 2).
Russian roulette is left out of all densities: the weights stay a partition of unity,
which is all unbiasedness needs.
"""

from __future__ import annotations

from typing import Any

import drjit as dr


def safe_div(a: Any, b: Any) -> Any:
    """a / b, and 0 where b == 0 (the scalar variant raises on float division by zero)."""
    nonzero = b != 0
    return dr.select(nonzero, a / dr.select(nonzero, b, 1.0), 0.0)


def safe_rcp(b: Any) -> Any:
    return safe_div(1.0, b)


def mis(x: Any) -> Any:
    """The power-heuristic exponent (β = 2) applied to one density factor."""
    return dr.square(x)


def after_hit(dvcm: Any, dvc: Any, dist2: Any, cos_in: Any) -> tuple[Any, Any]:
    """Convert the solid-angle quantities left by the previous scatter to area measure at the hit."""
    inv = safe_rcp(mis(cos_in))
    return dvcm * mis(dist2) * inv, dvc * inv


def after_scatter(
    dvcm: Any, dvc: Any, pdf_fwd: Any, pdf_rev: Any, cos_out: Any, is_delta: Any
) -> tuple[Any, Any]:
    """Quantities for the next vertex after sampling a direction with density ``pdf_fwd``.

    A delta lobe cannot be connected to, so the strategies ending there drop out
    (dvcm = 0); its forward and reverse densities are equal and cancel in dvc.
    """
    inv_fwd = safe_rcp(pdf_fwd)
    dvc_smooth = mis(cos_out * inv_fwd) * (dvc * mis(pdf_rev) + dvcm)
    dvc_new = dr.select(is_delta, dvc * mis(cos_out), dvc_smooth)
    dvcm_new = dr.select(is_delta, 0.0, mis(inv_fwd))
    return dvcm_new, dvc_new


def side_sum(pdf_other_area: Any, dvcm: Any, dvc: Any, pdf_rev: Any) -> Any:
    """Σ_j (p_j / p_s)² over the strategies that move the connection into one subpath."""
    return mis(pdf_other_area) * (dvcm + mis(pdf_rev) * dvc)


def weight(*sums: Any) -> Any:
    """Power-heuristic weight from the per-side sums; 0 where they overflow to inf/NaN."""
    total = 1.0
    for s in sums:
        total = total + s
    w = dr.rcp(total)
    return dr.select(dr.isfinite(w) & (w > 0), w, 0.0)
