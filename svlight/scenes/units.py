"""A documented unit guess for scenes modelled in centimetres or millimetres (docs/mesh_files.md, "Units").

A house is 2-50 m across. A source whose largest extent is above ``GUESS_ABOVE_M`` and whose unit
was left at its default (1: metres) is taken to be in a power-of-ten unit: of 0.1, 0.01, 0.001, ...
those that bring the extent into ``GUESSED_EXTENT_M``, the one closest (in ratio) to
``TYPICAL_EXTENT_M`` (4000 units is a 4 m room in millimetres rather than a 40 m hall in centimetres). The record is scaled, the guess
is recorded in ``meta`` (``unit``, ``unit_guessed``, ``unit_note``) and logged as a warning. An explicit
unit other than 1 (sidecar or override file) is used as given and never guessed over.
"""

from __future__ import annotations

import logging
from dataclasses import replace

import numpy as np

from svlight.scenes.record import Room, SceneRecord, Viewpoint

GUESS_ABOVE_M = 100.0
GUESSED_EXTENT_M = (2.0, 50.0)
TYPICAL_EXTENT_M = 8.0
MAX_POWER = 6

log = logging.getLogger(__name__)


def guess_unit(extent: float) -> float | None:
    """The power-of-ten unit that brings ``extent`` (in the file's units) to a house's size, or None."""
    if not np.isfinite(extent) or extent <= GUESS_ABOVE_M:
        return None
    units = [10.0 ** -k for k in range(1, MAX_POWER + 1)]
    fits = [u for u in units if GUESSED_EXTENT_M[0] <= extent * u <= GUESSED_EXTENT_M[1]]
    return min(fits, key=lambda u: abs(np.log(extent * u / TYPICAL_EXTENT_M))) if fits else None


def apply_unit_guess(record: SceneRecord, origin: str) -> SceneRecord:
    """``record`` scaled by the guessed unit when its extent says it is not in metres; else unchanged."""
    if float(record.meta.get("unit", 1.0)) != 1.0 or not record.shapes:
        return record
    lo, hi = record.bbox()
    extent = float(np.max(np.asarray(hi) - np.asarray(lo)))
    unit = guess_unit(extent)
    if unit is None:
        return record
    s = np.float32(unit)

    def scaled(p):
        return tuple(float(x) * unit for x in p)

    shapes = [replace(sh, vertices=(np.asarray(sh.vertices, np.float32) * s).astype(np.float32))
              for sh in record.shapes]
    rooms = [Room(r.index, r.name, scaled(r.bbox_min), scaled(r.bbox_max)) for r in record.rooms]
    viewpoints = [Viewpoint(scaled(v.origin), scaled(v.target), v.up, v.fov_deg) for v in record.viewpoints]
    note = (f"largest extent {extent:.4g} > {GUESS_ABOVE_M:g} units: taken as unit = {unit:g} "
            f"({extent * unit:.3g} m); set unit explicitly to override")
    log.warning("%s: %s", origin, note)
    meta = {**record.meta, "unit": unit, "unit_guessed": True, "unit_note": note}
    return replace(record, shapes=shapes, rooms=rooms, viewpoints=viewpoints, meta=meta)
