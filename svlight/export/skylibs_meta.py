"""skylibs' metadata sidecar: ``<name>.meta.xml`` beside ``<name>.exr`` names the map's format.

``envmap.EnvironmentMap(path)`` without a format argument reads ``os.path.splitext(path)[0] +
".meta.xml"`` and takes the ``format`` attribute of its first ``<data>`` element
(``envmap.xmlhelper.EnvmapXMLParser.getFormat``).
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

SKYLIBS_FORMATS = ("latlong", "cube")


def sidecar_path(image_path: str | Path) -> Path:
    """The sidecar skylibs looks for beside ``image_path`` (its extension replaced by ``.meta.xml``)."""
    p = Path(image_path)
    return p.with_name(p.stem + ".meta.xml")


def write_sidecar(image_path: str | Path, fmt: str) -> Path:
    """Write the ``.meta.xml`` that tells skylibs ``image_path`` is a ``fmt`` map; returns its path."""
    if fmt not in SKYLIBS_FORMATS:
        raise ValueError(f"unknown skylibs format {fmt!r} (choose from {', '.join(SKYLIBS_FORMATS)})")
    path = sidecar_path(image_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f'<?xml version="1.0" encoding="utf-8"?>\n<envmap>\n  <data format={quoteattr(fmt)}/>\n</envmap>\n')
    return path
