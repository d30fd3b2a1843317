"""What a format reader hands the loader: one shape in file coordinates with its converted material."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from svlight.scenes.meshfile.source_materials import Converted


@dataclass
class RawShape:
    name: str
    material_name: str | None
    vertices: np.ndarray  # float64 [V, 3], file coordinates (scene-graph transforms applied)
    faces: np.ndarray  # int64 [F, 3]
    converted: Converted | None  # None: the source gives no material (default reflectance)
    normals: np.ndarray | None = None  # float64 [V, 3], file frame
    uvs: np.ndarray | None = None  # float64 [V, 2], v up
    exact_reflectance: tuple[float, float, float] | None = None  # svlight's own glTF extra
