"""Semantic labels inferred from names (shape, material, texture file), shared by the file-based sources.

A name is split into lower-case word tokens (on punctuation, digits and camelCase).
A "window" token wins, then a light token ("ceiling_light" is a light, not a ceiling),
then the first other token found in the vocabulary below. A name with no such token is
searched for vocabulary words of five letters or more (and a few shorter ones: wall, door,
lamp, desk, sofa, sink, roof) inside its tokens ("backwall", "woodfloor", "diningtable"),
with the same preference. Names without a known word give
``None`` and the caller decides (emitter -> "light", else "other").
"""

from __future__ import annotations

import re

_VOCABULARY: dict[str, str] = {
    **dict.fromkeys(
        ("wall", "walls", "baseboard", "skirting", "column", "columns", "pillar", "pillars", "arch", "arches",
         "beam", "beams", "brick", "bricks", "plaster", "wallpaper", "paneling", "panelling", "paint",
         "drywall", "facade",
         # German, French, Spanish / Portuguese, Italian, Dutch
         "wand", "waende", "mur", "murs", "pared", "paredes", "parede", "parete", "pareti", "muro", "muur"),
        "wall",
    ),
    **dict.fromkeys(("floor", "floors", "flooring", "ground", "parquet", "laminate", "carpet", "stairs", "stair",
                     "step", "steps", "staircase", "boden", "fussboden", "sol", "suelo", "piso", "chao",
                     "pavimento", "vloer"), "floor"),
    **dict.fromkeys(("ceiling", "ceil", "roof", "decke", "plafond", "techo", "teto", "soffitto"), "ceiling"),
    # Not "glass": in public scenes it names bottles and balustrades as often as panes (docs/scenes.md).
    **dict.fromkeys(("window", "windows", "windowpane", "pane", "glazing", "skylight", "fenster", "fenetre",
                     "ventana", "janela", "finestra", "raam"), "window"),
    **dict.fromkeys(("door", "doors", "doorframe", "doorway", "tuer", "porte", "puerta", "porta", "deur"),
                    "door"),
    **dict.fromkeys(
        ("light", "lights", "lamp", "lamps", "emitter", "bulb", "lightbulb", "luminaire", "chandelier", "sconce",
         "lantern", "spotlight", "downlight", "lampshade", "emission", "emissive", "lampe", "lampara",
         "lampada", "leuchte"),
        "light",
    ),
    **dict.fromkeys(
        (
            # furniture
            "table", "desk", "chair", "chairs", "sofa", "couch", "bed", "shelf", "shelves", "bookshelf",
            "bookcase", "cabinet", "cabinets", "wardrobe", "closet", "dresser", "drawer", "drawers", "stool",
            "bench", "furniture", "nightstand", "armchair", "cupboard", "counter", "countertop", "sideboard",
            "ottoman", "mattress", "headboard", "seat", "sink", "bathtub", "bath", "tub", "shower", "toilet",
            "fridge", "refrigerator", "oven", "stove", "cooker", "microwave", "dishwasher", "piano",
            "fireplace", "radiator", "tv", "television", "monitor", "computer", "laptop", "speaker",
            # decor
            "plant", "plants", "vase", "pot", "rug", "curtain", "curtains", "blind", "blinds", "painting",
            "picture", "frame", "poster", "mirror", "book", "books", "pillow", "cushion", "blanket", "clock",
            "sculpture", "statue", "candle", "bowl", "cup", "plate", "bottle", "basket", "towel", "flower",
            "flowers", "leaf", "leaves", "decor", "decoration", "ornament", "kettle", "branch", "branches",
            "balustrade", "railing", "banister", "handrail",
            # German, French, Spanish, Italian, Dutch
            "tisch", "stuhl", "schrank", "regal", "bett", "chaise", "canape", "armoire", "mesa", "silla",
            "cama", "armario", "tavolo", "sedia", "divano", "letto", "tafel", "stoel", "kast",
        ),
        "furniture",
    ),
}
_SUBSTRING_MIN = 5  # shorter words ("bed", "pot", "arch") would match inside unrelated tokens ...
_SUBSTRING_SHORT = ("wall", "door", "lamp", "desk", "sofa", "sink", "roof")  # ... except these
_SUBSTRING_WORDS = sorted((w for w in _VOCABULARY if len(w) >= _SUBSTRING_MIN or w in _SUBSTRING_SHORT),
                          key=len, reverse=True)
_TOKEN = re.compile(r"[A-Z]?[a-z]+|[A-Z]+(?![a-z])")


def name_tokens(name: str) -> list[str]:
    """Lower-case word tokens of a name: ``"room1_TableLeg_3"`` -> ``["room", "table", "leg"]``."""
    return [t.lower() for t in _TOKEN.findall(name)]


def infer_label(name: str | None) -> str | None:
    """The label the words of ``name`` point to, or None."""
    if not name:
        return None
    tokens = name_tokens(name)
    labels = [_VOCABULARY[t] for t in tokens if t in _VOCABULARY]
    if not labels:
        labels = [_VOCABULARY[w] for t in tokens for w in _SUBSTRING_WORDS if w in t]
    for preferred in ("window", "light"):
        if preferred in labels:
            return preferred
    return labels[0] if labels else None
