"""Lamps of 3D-FUTURE: which furniture is a lamp, and which of its faces emit.

A model is a lamp when a word of its category (or super-category) is a light word: lamp,
light, lighting, chandelier, sconce, lantern, spotlight, downlight, luminaire.

Its emitting faces, in order:
1. parts (OBJ groups / materials) named for the light: bulb, shade, lampshade, glass,
   light, emitter, emissive, luminaire (``svlight.scenes.labels`` tokens);
2. else a band of the model's height, by the lamp's kind: standing lamps (floor, table, desk)
   emit from the faces whose centre is in the top ``STANDING_SHADE`` of their height (the shade),
   hanging lamps (pendant, ceiling, chandelier) from the faces below ``HANGING_BODY`` of it
   (below the cord and canopy), wall lamps and any other lamp from every face;
   a band that holds no face falls back to every face.
Emitters carry ``lamps.radiance`` (white) and emit from both sides (a shade glows inside and out).
"""

from __future__ import annotations

import numpy as np

from svlight.scenes.labels import name_tokens
from svlight.scenes.threedfront.catalogue import ModelPart

LIGHT_WORDS = frozenset({"lamp", "lamps", "light", "lights", "lighting", "chandelier", "sconce", "lantern",
                         "spotlight", "downlight", "luminaire"})
PART_WORDS = frozenset({"bulb", "lightbulb", "shade", "lampshade", "glass", "light", "emitter", "emissive",
                        "luminaire"})
STANDING = frozenset({"floor", "table", "desk", "standing"})
HANGING = frozenset({"pendant", "ceiling", "chandelier", "hanging", "suspended"})
STANDING_SHADE = 0.4  # top fraction of a standing lamp's height that is its shade
HANGING_BODY = 0.75  # a hanging lamp's fixture: below this fraction of its height (the cord above)


def is_lamp(category: str) -> bool:
    return bool(LIGHT_WORDS & set(name_tokens(category)))


def lamp_kind(category: str) -> str:
    """"standing" | "hanging" | "wall" | "other"."""
    tokens = set(name_tokens(category))
    if HANGING & tokens:
        return "hanging"
    if STANDING & tokens:
        return "standing"
    if "wall" in tokens or "sconce" in tokens:
        return "wall"
    return "other"


def emitting_faces(parts: list[ModelPart], category: str) -> tuple[list[np.ndarray], str]:
    """Per part, a bool mask of its emitting faces, and the rule that chose them."""
    named = [bool(PART_WORDS & set(name_tokens(p.name))) for p in parts]
    if any(named):
        return [np.full(len(p.faces), n) for p, n in zip(parts, named)], "named parts"
    kind = lamp_kind(category)
    if kind in ("wall", "other"):
        return [np.ones(len(p.faces), bool) for p in parts], f"{kind} lamp: every face"
    ys = np.concatenate([p.vertices[:, 1] for p in parts])
    y0, h = float(ys.min()), float(ys.max() - ys.min())
    masks = []
    for p in parts:
        cy = p.vertices[p.faces, 1].mean(axis=1)
        if kind == "standing":
            masks.append(cy >= y0 + (1.0 - STANDING_SHADE) * h)
        else:
            masks.append(cy <= y0 + HANGING_BODY * h)
    if not any(m.any() for m in masks):
        return [np.ones(len(p.faces), bool) for p in parts], f"{kind} lamp: empty band, every face"
    band = f"top {STANDING_SHADE:.0%}" if kind == "standing" else f"lowest {HANGING_BODY:.0%}"
    return masks, f"{kind} lamp: faces in the {band} of its height"
