"""Bidirectional path tracing for Mitsuba 3, written on Dr.Jit: the ``bdpt`` integrator.

Call :func:`register_bdpt` after ``mi.set_variant(...)``; scenes can then use
``{"type": "bdpt", "max_depth": -1, "rr_depth": 5}``. All strategies (s, t) are used:
s = 0 (camera path hits an emitter or escapes to one at infinity), s = 1 (next-event
estimation), t = 1 (light tracing splatted onto the film), s, t ≥ 2 (vertex connections:
one light vertex per camera vertex, chosen uniformly),
combined with the power heuristic over all strategies of a path length (Veach 1997,
with the recursive weights of Georgiev 2012).

Properties:

- ``max_depth`` (int, -1): longest path in edges as in Mitsuba's ``path``; -1 means
  unbounded, paths end by Russian roulette only.
- ``bidir_depth`` (int, 16): paths of up to this many edges use every strategy; longer
  ones (rare: Russian roulette) use only s = 0 and s = 1 of the camera subpath, MIS-weighted
  between the two as in ``path``. Unbiased at every length; it bounds the light-vertex store.
- ``rr_depth`` (int, 5): subpath depth at which Russian roulette starts.
- ``hide_emitters`` (bool, false): directly visible emitters render black.
- ``strategy_s``, ``strategy_t`` (int, -1): debug, render only strategy (s, t);
  ``strategy_mis`` (bool, true) keeps its MIS weight, false renders it unweighted.

Supported: area emitters (one-sided, diffuse emission) and emitters at infinity
(``envmap``, ``constant``, ``sunsky``, and those wrapped by
``svlight.mitsuba.portal_emitter``, whose light subpaths start on the window portals); smooth BSDFs (diffuse, two-sided, rough
conductors/plastics) take part in every connection, delta BSDFs (``thindielectric``,
``dielectric``, smooth ``conductor``) only in the strategies that do not connect at them.
Thin glass (``thindielectric``, ``null``: a null component and nothing smooth) is crossed
without a vertex, and connections pass it with its transmittance (``null_surfaces``), as
``volpath``'s shadow rays do; a mask over a smooth BSDF stays a delta vertex that blocks them.
Perspective sensors and the ``batch`` sensor. Not supported: participating media, point,
spot and directional emitters, thin-lens cameras (for light tracing).
"""

from __future__ import annotations

from typing import Any

import drjit as dr
import mitsuba as mi

from svlight.mitsuba.bdpt.config import BDPTConfig
from svlight.mitsuba.bdpt.render import render_bdpt


class BDPTIntegrator(mi.SamplingIntegrator):
    """Mitsuba integrator ``bdpt``: renders whole images (override of ``render``)."""

    def __init__(self, props: mi.Properties) -> None:
        super().__init__(props)
        self.config = BDPTConfig.from_properties(props)

    def render(
        self,
        scene: mi.Scene,
        sensor: Any = 0,
        seed: Any = 0,
        spp: int = 0,
        develop: bool = True,
        evaluate: bool = True,
    ) -> mi.TensorXf:
        if isinstance(sensor, int):
            sensor = scene.sensors()[sensor]
        return render_bdpt(scene, sensor, _scalar_int(seed), int(spp), self.config, develop)

    def sample(self, *args: Any, **kwargs: Any) -> Any:
        raise RuntimeError("bdpt renders whole images: use mi.render() / integrator.render()")

    def aov_names(self) -> list[str]:
        return []

    def to_string(self) -> str:
        c = self.config
        return (
            f"BDPTIntegrator[max_depth={c.max_depth}, bidir_depth={c.bidir_depth}, "
            f"rr_depth={c.rr_depth}, hide_emitters={c.hide_emitters}]"
        )


def _scalar_int(value: Any) -> int:
    """Seeds arrive as Python ints or as width-1 Dr.Jit arrays (mi.UInt32)."""
    if dr.is_array_v(value):
        return int(value[0])
    return int(value)


def register_bdpt() -> None:
    """Register ``bdpt`` with Mitsuba for the current variant (idempotent)."""
    mi.register_integrator("bdpt", lambda props: BDPTIntegrator(props))
