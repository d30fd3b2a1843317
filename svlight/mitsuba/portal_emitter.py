"""An environment emitter sampled through window portals (a Mitsuba emitter written in Python).

``portal_environment`` wraps the scene's environment (``envmap``, ``constant`` or
``sunsky``) and radiates exactly what it does; only next-event estimation changes. A
direction is sampled from a one-sample mixture (shares below): from the environment's
peaks alone (a sun behind a window), from the whole environment, or through a uniform point
on the window openings (``svlight.mitsuba.portals``), which sends the samples of a room lit
by a sky where light can enter instead of at the walls. The mixture's density
is exact for every direction, including directions that miss the windows (portal part
zero) and directions through several windows (all crossings summed), so ``path`` stays
unbiased with any MIS weight. BDPT starts its light subpaths on the portals too
(``svlight.mitsuba.bdpt.light``).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

from svlight.mitsuba.portals import PortalGeometry, window_triangles
from svlight.scenes.record import SceneRecord

# Next-event estimation mixes up to three densities (one-sample MIS: the variance is at most
# 1 / share times that of each strategy alone):
# - a sun: the environment's peaks alone (texels over PEAK_DENSITY_RATIO times the mean
#   radiance), with the share of the power they hold (at most MAX_PEAK_FRACTION), so a sun
#   keeps the samples plain environment sampling gives it;
# - the whole environment, BACKGROUND_FRACTION (directions that miss every window);
# - the rest through the windows (the sky where it can enter).
# Environments given as plugins (constant, sunsky) have no texels to split: their share of
# environment sampling is the power share of their peaks, found by sampling them.
PEAK_DENSITY_RATIO = 25.0
MAX_PEAK_FRACTION = 0.8
BACKGROUND_FRACTION = 0.1
ENV_FRACTION_RANGE = (0.1, 0.9)
_PEAK_PROBES = 64  # per axis: a fixed 64 × 64 grid of samples of the environment's distribution


def peak_power_share(env: mi.Emitter) -> float:
    """Share of ``env``'s power in its peaks, from a fixed stratified set of its own samples."""
    k = _PEAK_PROBES
    u = (np.arange(k * k) + 0.5) / (k * k)
    v = ((np.arange(k * k) * 37) % (k * k) + 0.5) / (k * k)  # decorrelated second axis
    it = dr.zeros(mi.Interaction3f, k * k)
    ds, _ = env.sample_direction(it, mi.Point2f(mi.Float(u.astype(np.float32)), mi.Float(v.astype(np.float32))))
    pdf = np.array(ds.pdf)
    return float(np.mean(pdf > PEAK_DENSITY_RATIO / (4.0 * np.pi)))


def auto_env_fraction(env: mi.Emitter) -> float:
    """The environment-sampling share for ``env``: its peak power share, clipped to ENV_FRACTION_RANGE."""
    return float(np.clip(peak_power_share(env), *ENV_FRACTION_RANGE))


def split_peaks(env_dict: dict[str, Any]) -> tuple[dict[str, Any] | None, float]:
    """(an ``envmap`` dict of the peaks of an ``envmap`` dict's bitmap alone, their power share).

    (None, 0) where there is no bitmap or no peak. Rows are Mitsuba's pole-pinned latlong rows.
    """
    if env_dict.get("type") != "envmap" or env_dict.get("bitmap") is None:
        return None, 0.0
    data = np.asarray(env_dict["bitmap"], np.float64)
    lum = data[..., :3] @ np.array([0.2126, 0.7152, 0.0722])
    rows = data.shape[0]
    sin_theta = np.sin(np.pi * np.arange(rows) / max(rows - 1, 1))[:, None]
    power = lum * sin_theta
    total = float(power.sum())
    if total <= 0.0:
        return None, 0.0
    mean = total / float(np.broadcast_to(sin_theta, lum.shape).sum())
    peak = lum > PEAK_DENSITY_RATIO * mean
    share = float(power[peak].sum()) / total
    if share <= 0.0:
        return None, 0.0
    peaks = np.where(peak[..., None], data, 0.0).astype(np.float32)
    return {**env_dict, "bitmap": mi.Bitmap(np.ascontiguousarray(peaks))}, share


def _portal_environment_type() -> type:
    """The emitter class for the active variant (``mi.Emitter`` differs per variant)."""

    class PortalEnvironment(mi.Emitter):
        """Environment emitter ``env`` with next-event estimation through ``portals`` (JIT variants)."""

        is_portal_environment = True

        def __init__(
            self,
            env: mi.Emitter,
            portals: PortalGeometry,
            far: float,
            env_fraction: float | None = None,
            peaks: mi.Emitter | None = None,
            peak_fraction: float = 0.0,
            props: mi.Properties | None = None,
        ) -> None:
            super().__init__(props if props is not None else mi.Properties())
            if not mi.has_flag(env.flags(), mi.EmitterFlags.Infinite):
                raise ValueError(f"portal environment: {env.class_().name()} is not an emitter at infinity")
            if env_fraction is None:
                env_fraction = auto_env_fraction(env)
            self.env = env
            self.portals = portals
            self.far = float(far)  # beyond all geometry from any point inside it (shadow rays)
            self.env_fraction = float(env_fraction)
            # (emitter, share) of the directional strategies; the windows get the rest.
            self.strategies = [(env, self.env_fraction)]
            if peaks is not None and peak_fraction > 0.0:
                self.strategies.append((peaks, float(peak_fraction)))
            self.portal_fraction = 1.0 - sum(f for _, f in self.strategies)
            if min(f for _, f in self.strategies) < 0.0 or self.portal_fraction <= 0.0:
                shares = [f for _, f in self.strategies]
                raise ValueError(f"portal environment: shares {shares} leave none to the windows")
            self.m_flags = int(env.flags())

        # -- next-event estimation -----------------------------------------------------------
        def mixture_pdf(self, p: Any, d: Any, active: Any, room: Any = None) -> Any:
            """Solid-angle density at ``p`` with which next-event estimation samples ``d``."""
            it = dr.zeros(mi.Interaction3f)
            it.p = mi.Point3f(p)
            ds = dr.zeros(mi.DirectionSample3f)
            ds.d = d
            pdf = self.portal_fraction * self.portals.solid_angle_from(p, d, active, room)
            for emitter, share in self.strategies:
                pdf = pdf + share * emitter.pdf_direction(it, ds, active)
            return pdf

        def sample_direction(self, ref: mi.Interaction3f, sample: mi.Point2f, active: Any = True):
            # sample.x picks the strategy and is stretched back onto [0, 1) inside its interval.
            lo = 0.0
            d = mi.Vector3f(0.0)
            for emitter, share in self.strategies:
                inside = (sample.x >= lo) & (sample.x < lo + share)
                u = mi.Point2f(dr.clip((sample.x - lo) / share, 0.0, 1.0), sample.y)
                ds_i, _ = emitter.sample_direction(ref, u, active & inside)
                d = dr.select(inside, ds_i.d, d)
                lo += share
            to_windows = sample.x >= lo
            u = mi.Point2f(dr.clip((sample.x - lo) / self.portal_fraction, 0.0, 1.0), sample.y)
            room = self.portals.room_of(ref.p, active)
            y = self.portals.sample_from(ref.p, u, active & to_windows, room)
            d = dr.select(to_windows, dr.normalize(y - ref.p), d)

            pdf = self.mixture_pdf(ref.p, d, active, room)
            ds = dr.zeros(mi.DirectionSample3f)
            ds.d = d
            ds.p = ref.p + d * self.far
            ds.n = -d
            ds.dist = self.far
            ds.time = ref.time
            ds.pdf = pdf
            ds.delta = mi.Bool(False)
            ds.emitter = mi.EmitterPtr(self)
            le = self._radiance(ref, d, active)
            ok = active & (pdf > 0)
            weight = dr.select(ok, le / dr.select(ok, pdf, 1.0), 0.0)
            ds.pdf = dr.select(ok, pdf, 0.0)
            return ds, weight

        def pdf_direction(self, ref: mi.Interaction3f, ds: mi.DirectionSample3f, active: Any = True):
            return self.mixture_pdf(ref.p, ds.d, active)

        def eval_direction(self, ref: mi.Interaction3f, ds: mi.DirectionSample3f, active: Any = True):
            return self._radiance(ref, ds.d, active)

        def _radiance(self, ref: Any, d: Any, active: Any) -> Any:
            # As an escaping ray sees it: envmap's eval_direction reads more of ds than d.
            si = dr.zeros(mi.SurfaceInteraction3f)
            si.wi = -d
            si.time = ref.time
            si.wavelengths = ref.wavelengths
            return self.env.eval(si, active)

        # -- emission seen by escaping rays --------------------------------------------------
        def eval(self, si: mi.SurfaceInteraction3f, active: Any = True):
            return self.env.eval(si, active)

        def sample_wavelengths(self, si: mi.SurfaceInteraction3f, sample: Any, active: Any = True):
            return self.env.sample_wavelengths(si, sample, active)

        def pdf_wavelengths(self, wavelengths: Any, active: Any = True):
            return self.env.pdf_wavelengths(wavelengths, active)

        # -- not provided: zero weight / density ----------------------------------------------
        # Dr.Jit traces every emitter of a vectorised call, so these must run; nothing samples
        # them for real: svlight's bdpt starts light subpaths on the portals itself (it needs the
        # scene for the visibility test back out to the sky), and Mitsuba's own light tracers
        # (ptracer) would see this environment as black.
        def sample_ray(self, time, sample1, sample2, sample3, active=True):
            return dr.zeros(mi.Ray3f), dr.zeros(mi.Spectrum)

        def sample_position(self, time, sample, active=True):
            return dr.zeros(mi.PositionSample3f), dr.zeros(mi.Float)

        def pdf_position(self, ps, active=True):
            return dr.zeros(mi.Float)

        def bbox(self) -> mi.ScalarBoundingBox3f:
            return mi.ScalarBoundingBox3f()

        def traverse(self, callback: Any) -> None:
            pass

        def parameters_changed(self, keys: Any) -> None:
            pass

        def to_string(self) -> str:
            return (
                f"PortalEnvironment[env={self.env.class_().name()}, portals={self.portals.count} triangles, "
                f"area={self.portals.total_area:.3g} m², shares={[f for _, f in self.strategies]}]"
            )

    return PortalEnvironment


def portal_environment(
    env_dict: dict[str, Any], portals: np.ndarray | PortalGeometry, far: float, env_fraction: float | None = None
) -> mi.Emitter:
    """A ``PortalEnvironment`` around the emitter ``env_dict`` loads to, for scene dicts.

    ``portals``: a ``PortalGeometry`` or window triangles ``[T, 3, 3]`` (no rooms).

    ``env_fraction`` None: the shares of the module notes (a bitmap's peaks split off, or
    ``auto_env_fraction``); a number: that share for the whole environment, no peak split.
    """
    env = mi.load_dict(env_dict)
    geometry = portals if isinstance(portals, PortalGeometry) else PortalGeometry(portals)
    cls = _portal_environment_type()
    if env_fraction is None:
        peaks, share = split_peaks(env_dict)
        if peaks is not None:
            return cls(env, geometry, far, BACKGROUND_FRACTION, mi.load_dict(peaks), min(share, MAX_PEAK_FRACTION))
    return cls(env, geometry, far, env_fraction)


def is_portal_environment(emitter: Any) -> bool:
    """True for the emitters ``portal_environment`` makes (whatever the variant)."""
    return bool(getattr(emitter, "is_portal_environment", False))


def with_window_portals(
    env_dict: dict[str, Any],
    record: SceneRecord,
    removed: Iterable[int] = (),
    env_fraction: float | None = None,
) -> Any:
    """The environment seen through ``record``'s windows; ``env_dict`` itself where it has none.

    The scalar variant keeps ``env_dict`` too (portal sampling is written for JIT arrays);
    either way the image converges to the same values, portals only lower the noise.
    """
    triangles, tri_rooms = window_triangles(record, removed, with_rooms=True)
    if len(triangles) == 0 or not dr.is_jit_v(mi.Float):
        return env_dict
    lo, hi = record.bbox()
    far = 2.0 * float(np.linalg.norm(np.asarray(hi, np.float64) - np.asarray(lo, np.float64))) + 1.0
    rooms = np.array([[r.bbox_min, r.bbox_max] for r in record.rooms], np.float64).reshape(-1, 2, 3)
    return portal_environment(env_dict, PortalGeometry(triangles, rooms, tri_rooms), far, env_fraction)
