"""Record labels of 3D-FRONT mesh types and 3D-FUTURE furniture categories.

Mesh types: Floor -> floor; Ceiling (and its customised variants) -> ceiling; walls, their
tops, fronts and backs, baseboards, pockets, slab sides, beams, columns, flues -> wall; Window,
Hole and BayWindow -> wall too: in real files they are the reveals, sills, boards and frames
around an opening the wall is already cut for (``openings`` adds the pane the renderer leaves
open, label "window"); Door -> door (its reveals); LightBand -> light (an emitter strip); any
other type by the words of its name (``svlight.scenes.labels``), else "other".
Furniture: lamps' emitting faces -> light, categories naming a door -> door, all else -> furniture.
"""

from __future__ import annotations

from svlight.scenes.labels import infer_label, name_tokens

MESH_TYPES: dict[str, str] = {
    "Floor": "floor",
    "Ceiling": "ceiling",
    **dict.fromkeys(("WallInner", "WallOuter", "WallTop", "WallBottom", "Front", "Back", "Baseboard", "Pocket",
                     "SlabSide", "Beam", "Column", "Flue", "Cornice"), "wall"),
    "Window": "wall",
    "BayWindow": "wall",
    "Hole": "wall",
    "Door": "door",
    "LightBand": "light",
}


def mesh_label(mesh_type: str) -> str:
    if mesh_type in MESH_TYPES:
        return MESH_TYPES[mesh_type]
    found = infer_label(mesh_type)
    return found if found not in (None, "light") else "other"  # only LightBand meshes emit


def furniture_label(category: str) -> str:
    return "door" if "door" in name_tokens(category) else "furniture"
