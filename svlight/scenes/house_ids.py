"""Default house ids for file sources: the file stem, or the folder name when the stem is generic.

Scene collections are usually laid out one folder per scene (``kitchen/scene.xml``,
``bedroom/scene.xml``, ``loft/model.obj``): there the stem says nothing and would give
every house the same id, so the folder names the house.
"""

from __future__ import annotations

import re
from pathlib import Path

# "scene", "scene_v3", "model-2", "untitled1", ...: stems that name no particular house.
_GENERIC = re.compile(r"^(scene|model|mesh|main|index|house|untitled|export|default|object|level|map)"
                      r"([_\- ]?v?\d+)?$", re.IGNORECASE)


def is_generic_stem(stem: str) -> bool:
    return bool(_GENERIC.match(stem))


def default_house_id(path: Path) -> str:
    """``kitchen/scene.xml`` -> ``kitchen``; ``kitchen.xml`` -> ``kitchen``."""
    path = Path(path)
    if is_generic_stem(path.stem) and path.parent.name not in ("", ".", ".."):
        return path.parent.name
    if is_generic_stem(path.stem):
        parent = path.resolve().parent.name
        return parent or path.stem
    return path.stem
