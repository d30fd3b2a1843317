"""Units of 3D-FUTURE models: about 45 ``raw_model.obj`` files are in centimetres, not metres.

Placed as metres such a model is a hundred times too large and swallows the house. A model is
taken to be in centimetres when
1. its extent is ``CM_RATIO`` (within a factor ``CM_TOLERANCE``) times the size its furniture
   entry's ``bbox`` gives (the house file's, metres) or model_info's ``boundingBox`` (the
   toolbox table's, centimetres), else
2. without a size to compare with, when its largest extent exceeds ``MAX_OBJECT_M`` (no
   furnishing of a house is that large; a centimetre model of anything over 8 cm is).
Its vertices are then scaled by 1/100, and the record says which rule did it.
"""

from __future__ import annotations

import numpy as np

CM_RATIO = 100.0
CM_TOLERANCE = 3.0  # ratios in [100 / 3, 100 * 3] read as centimetres
MAX_OBJECT_M = 8.0


def model_scale(extent: np.ndarray, expected_m: tuple[float, float, float] | None) -> tuple[float, str]:
    """(factor to metres, why): 1.0 and "" for a model in metres."""
    ext = np.asarray(extent, np.float64)
    size = float(ext.max()) if ext.size else 0.0
    if size <= 0:
        return 1.0, ""
    if expected_m is not None and max(expected_m) > 0:
        # Compare sorted extents: the entry's bbox and the model's axes need not be in the same order.
        ratio = float(np.median(np.sort(ext)[::-1][:3] / np.maximum(np.sort(expected_m)[::-1], 1e-6)))
        if CM_RATIO / CM_TOLERANCE <= ratio <= CM_RATIO * CM_TOLERANCE:
            return 1.0 / CM_RATIO, f"centimetres: extent {size:.3g} is {ratio:.0f}x the entry's size"
        return 1.0, ""
    if size > MAX_OBJECT_M:
        return 1.0 / CM_RATIO, f"centimetres: extent {size:.3g} (> {MAX_OBJECT_M:g} as metres), no size to compare"
    return 1.0, ""
