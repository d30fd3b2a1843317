"""Wavefront MTL material libraries: the statements a renderer needs, at full precision.

Read per ``newmtl``: ``Kd`` ``Ks`` ``Ke`` ``Tf`` ``Ka`` (one value = grey), ``Ns`` ``Ni`` ``d``
(or ``Tr`` = 1 - d) ``illum``, the PBR extension's ``Pr`` / ``Pm``, and the texture maps
``map_Kd`` ``map_Ke`` (with their ``-s``/``-o``/``-bm``… options skipped). Other statements
(bump and normal maps, ``map_Ks``…) are listed in ``ignored`` so a caller can say
what was dropped. ``spectral`` / ``xyz`` colours are ignored the same way.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from svlight.scenes.meshfile.obj import logical_lines, read_text
from svlight.scenes.validate import scene_error

_COLOURS = ("Kd", "Ks", "Ke", "Tf", "Ka")
_SCALARS = ("Ns", "Ni", "d", "Tr", "illum", "Pr", "Pm")
_MAPS = ("map_Kd", "map_Ke")
# Texture-map options and how many values each takes (-o/-s/-t take 1 to 3 numbers).
_OPTION_ARGS = {"-blendu": 1, "-blendv": 1, "-bm": 1, "-boost": 1, "-cc": 1, "-clamp": 1, "-imfchan": 1,
                "-mm": 2, "-texres": 1, "-type": 1, "-o": 3, "-s": 3, "-t": 3}


@dataclass
class MtlMaterial:
    name: str
    colours: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    scalars: dict[str, float] = field(default_factory=dict)
    maps: dict[str, str] = field(default_factory=dict)  # statement -> file name as written (relative)
    ignored: list[str] = field(default_factory=list)

    def colour(self, key: str) -> tuple[float, float, float] | None:
        return self.colours.get(key)

    def scalar(self, key: str) -> float | None:
        return self.scalars.get(key)

    @property
    def opacity(self) -> float:
        if "d" in self.scalars:
            return self.scalars["d"]
        return 1.0 - self.scalars["Tr"] if "Tr" in self.scalars else 1.0


def parse_mtl(path: Path) -> dict[str, MtlMaterial]:
    """Materials by name; raises SceneError naming the file and line of a malformed value."""
    where = str(path)
    materials: dict[str, MtlMaterial] = {}
    current: MtlMaterial | None = None
    for number, line in logical_lines(read_text(path)):
        parts = line.split()
        if not parts:
            continue
        keyword = parts[0]
        if keyword == "newmtl":
            name = line.split(None, 1)[1].strip() if len(parts) > 1 else ""
            current = materials.setdefault(name, MtlMaterial(name))
            continue
        if current is None:
            continue  # statements before the first newmtl belong to no material
        try:
            if keyword in _COLOURS:
                if parts[1:2] and parts[1] in ("spectral", "xyz"):
                    current.ignored.append(f"{keyword} {parts[1]}")
                    continue
                values = [float(p) for p in parts[1:4]]
                if len(values) not in (1, 3):
                    raise ValueError("expected one or three numbers")
                r, g, b = values * 3 if len(values) == 1 else values
                current.colours[keyword] = (r, g, b)
            elif keyword in _SCALARS:
                current.scalars[keyword] = float(parts[1])
            elif keyword in _MAPS:
                current.maps[keyword] = map_file_name(parts[1:])
            else:
                current.ignored.append(keyword)
        except (ValueError, IndexError):
            raise scene_error(where, f"line {number}: malformed '{keyword}' in material '{current.name}': "
                              f"{line.strip()!r}") from None
    return materials


def map_file_name(tokens: list[str]) -> str:
    """The file name of a ``map_*`` statement: options skipped, the rest joined (names may hold spaces)."""
    i = 0
    while i < len(tokens) and tokens[i].startswith("-") and tokens[i] in _OPTION_ARGS:
        n = _OPTION_ARGS[tokens[i]]
        i += 1
        if n == 3:  # -o / -s / -t: one to three numbers
            taken = 0
            while taken < 3 and i < len(tokens) - 1 and _is_number(tokens[i]):
                i, taken = i + 1, taken + 1
        else:
            i += n
    name = " ".join(tokens[i:]).strip()
    if not name:
        raise ValueError("no file name")
    return name.replace("\\", "/")  # files written on Windows


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
