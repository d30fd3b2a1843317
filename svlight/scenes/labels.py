"""Semantic labels inferred from shape names, shared by the file-based scene sources.

A name is split into lower-case word tokens (on punctuation, digits and camelCase).
A "window" token wins, then a light token ("ceiling_light" is a light, not a ceiling),
then the first other token found in the vocabulary below. Names without a known token
give ``None`` and the caller decides (emitter -> "light", else "other").
"""

from __future__ import annotations

import re

_VOCABULARY: dict[str, str] = {
    **dict.fromkeys(("wall", "walls"), "wall"),
    **dict.fromkeys(("floor", "floors", "ground"), "floor"),
    **dict.fromkeys(("ceiling", "ceil", "roof"), "ceiling"),
    **dict.fromkeys(("window", "windows"), "window"),
    **dict.fromkeys(("door", "doors"), "door"),
    **dict.fromkeys(("light", "lights", "lamp", "emitter", "bulb", "luminaire", "chandelier"), "light"),
    **dict.fromkeys(
        (
            "table", "desk", "chair", "sofa", "couch", "bed", "shelf", "bookshelf", "cabinet",
            "wardrobe", "dresser", "stool", "bench", "furniture", "nightstand", "armchair", "cupboard",
        ),
        "furniture",
    ),
}

_TOKEN = re.compile(r"[A-Z]?[a-z]+|[A-Z]+(?![a-z])")


def name_tokens(name: str) -> list[str]:
    """Lower-case word tokens of a name: ``"room1_TableLeg_3"`` -> ``["room", "table", "leg"]``."""
    return [t.lower() for t in _TOKEN.findall(name)]


def infer_label(name: str) -> str | None:
    """The label the tokens of ``name`` point to, or None."""
    labels = [_VOCABULARY[t] for t in name_tokens(name) if t in _VOCABULARY]
    for preferred in ("window", "light"):
        if preferred in labels:
            return preferred
    return labels[0] if labels else None
