"""Storage of light-subpath vertices between the light pass and the camera pass of BDPT.

JIT variants keep one flat Dr.Jit array per field, indexed ``slot * lanes + lane`` (slot
major: neighbouring lanes touch neighbouring memory, and the deep slots that Russian
roulette rarely reaches are never paged in): the
light pass scatters into them inside its loop, the camera pass gathers from them in its
own loop (reading them inside the loop that writes them is not allowed by Dr.Jit, hence
two passes). The scalar variant traces one sample at a time and keeps a Python list.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import drjit as dr
import mitsuba as mi


@dataclass
class StoredVertex:
    """One light-subpath vertex y_i as the connections need it."""

    p: Any  # mi.Point3f
    n: Any  # geometric normal
    frame_s: Any  # shading frame tangent
    frame_n: Any  # shading normal
    uv: Any
    wi: Any  # world direction towards y_{i-1}
    beta: Any  # throughput arriving at y_i (Le / pdfs · BSDF products)
    dvcm: Any
    dvc: Any
    bsdf: Any  # mi.BSDFPtr

    def interaction(self, time: Any, wavelengths: Any) -> mi.SurfaceInteraction3f:
        """A surface interaction good enough for BSDF queries (position, frames, uv, wi)."""
        si = dr.zeros(mi.SurfaceInteraction3f)
        si.p = self.p
        si.n = self.n
        si.uv = self.uv
        si.time = time
        si.wavelengths = wavelengths
        si.sh_frame = mi.Frame3f(self.frame_s, dr.cross(self.frame_n, self.frame_s), self.frame_n)
        si.wi = si.to_local(self.wi)
        return si


# (field, Mitsuba type, flat element type, components)
_FIELDS = (
    ("p", "Point3f", "Float", 3),
    ("n", "Vector3f", "Float", 3),
    ("frame_s", "Vector3f", "Float", 3),
    ("frame_n", "Vector3f", "Float", 3),
    ("uv", "Point2f", "Float", 2),
    ("wi", "Vector3f", "Float", 3),
    ("beta", "Spectrum", "Float", 3),
    ("dvcm", "Float", "Float", 1),
    ("dvc", "Float", "Float", 1),
    ("bsdf", "BSDFPtr", "BSDFPtr", 1),
)

# Bytes per stored vertex (JIT), used to size render chunks: 22 floats + one pointer.
BYTES_PER_VERTEX = 4 * 23


def _values(si: mi.SurfaceInteraction3f, wi: Any, beta: Any, dvcm: Any, dvc: Any, bsdf: Any) -> dict[str, Any]:
    return {
        "p": si.p,
        "n": si.n,
        "frame_s": si.sh_frame.s,
        "frame_n": si.sh_frame.n,
        "uv": si.uv,
        "wi": wi,
        "beta": beta,
        "dvcm": dvcm,
        "dvc": dvc,
        "bsdf": bsdf,
    }


def _copy(value: Any) -> Any:
    if value is None or isinstance(value, (bool, int, float, mi.BSDF)):
        return value
    return type(value)(value)


class JitVertexStore:
    """Flat per-field arrays (components interleaved) for ``lanes`` subpaths of ``slots`` vertices."""

    def __init__(self, lanes: int, slots: int) -> None:
        self.slots = slots
        self.lanes = lanes
        size = max(lanes * slots, 1)
        # Uninitialised: the camera pass reads only slots below the per-lane vertex count.
        self._buf = {name: dr.empty(getattr(mi, flat), size * k) for name, _, flat, k in _FIELDS}

    def write(self, slot: Any, lane: Any, si: Any, wi: Any, beta: Any, dvcm: Any, dvc: Any, bsdf: Any, active: Any) -> None:
        idx = slot * self.lanes + lane
        for name, value in _values(si, wi, beta, dvcm, dvc, bsdf).items():
            dr.scatter(self._buf[name], value, idx, active)

    def read(self, slot: Any, lane: Any, active: Any) -> StoredVertex:
        idx = slot * self.lanes + lane
        return StoredVertex(
            **{name: dr.gather(getattr(mi, tname), self._buf[name], idx, active) for name, tname, _, _ in _FIELDS}
        )

    def arrays(self) -> list[Any]:
        """The buffers, for ``dr.eval`` between the two passes."""
        return list(self._buf.values())


class ScalarVertexStore:
    """The scalar variant's store: one light subpath at a time, a Python list of vertices."""

    def __init__(self, lanes: int, slots: int) -> None:
        self.slots = slots
        self._items: dict[int, StoredVertex] = {}

    def write(self, slot: Any, lane: Any, si: Any, wi: Any, beta: Any, dvcm: Any, dvc: Any, bsdf: Any, active: Any) -> None:
        if active:
            values = _values(si, wi, beta, dvcm, dvc, bsdf)
            # Scalar Dr.Jit arrays are mutable Python objects: keep copies.
            self._items[int(slot)] = StoredVertex(**{k: _copy(v) for k, v in values.items()})

    def read(self, slot: Any, lane: Any, active: Any) -> StoredVertex:
        return self._items[int(slot)]

    def clear(self) -> None:
        self._items.clear()

    def arrays(self) -> list[Any]:
        return []


def make_vertex_store(lanes: int, slots: int) -> JitVertexStore | ScalarVertexStore:
    """The store that fits the active Mitsuba variant."""
    if dr.is_jit_v(mi.Float):
        return JitVertexStore(lanes, slots)
    return ScalarVertexStore(lanes, slots)
