"""The optional override file beside an XML scene: ``<stem>.svlight.toml`` (``scene.svlight.toml``
for ``scene.xml``).

Keys (all optional; unknown keys are refused so typos do not pass silently)::

    house_id = "kitchen"          # else the folder name for scene.xml, else the file stem
    unit = 0.01                   # metres per scene unit (0.01: modelled in centimetres)
    up = "z"                      # "y" (default) or "z" for scenes modelled Z-up
    windows = ["glass_*"]         # shapes (names or fnmatch patterns) that are windows
    [labels]                      # shape name or pattern -> label
    "Mesh0*" = "furniture"
    [emitters]                    # shape name or pattern -> radiance [r, g, b]; [0, 0, 0] = not an emitter
    lamp_shade = [20.0, 18.0, 15.0]

Later entries win over earlier ones; ``windows`` is applied after ``[labels]``.
"""

from __future__ import annotations

import fnmatch
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from svlight.scenes.record import LABELS
from svlight.scenes.validate import scene_error

SUFFIX = ".svlight.toml"
_KEYS = ("house_id", "unit", "up", "windows", "labels", "emitters")


@dataclass
class Overrides:
    path: Path | None = None
    house_id: str | None = None
    unit: float = 1.0
    up: str | None = None
    windows: list[str] = field(default_factory=list)
    labels: dict[str, str] = field(default_factory=dict)
    emitters: dict[str, tuple[float, float, float]] = field(default_factory=dict)

    def label_of(self, name: str, label: str) -> str:
        for pattern, value in self.labels.items():
            if fnmatch.fnmatchcase(name, pattern):
                label = value
        return "window" if any(fnmatch.fnmatchcase(name, p) for p in self.windows) else label

    def emission_of(self, name: str, emission: tuple[float, float, float]) -> tuple[float, float, float]:
        for pattern, value in self.emitters.items():
            if fnmatch.fnmatchcase(name, pattern):
                emission = value
        return emission


def override_path(xml_path: Path) -> Path:
    return xml_path.with_name(xml_path.stem + SUFFIX)


def read_overrides(xml_path: Path) -> Overrides:
    """The override file of ``xml_path``, or defaults when there is none (raises SceneError naming it)."""
    path = override_path(xml_path)
    if not path.is_file():
        return Overrides()
    where = str(path)
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, OSError, UnicodeDecodeError) as exc:
        raise scene_error(where, f"cannot be read as TOML: {exc}") from None
    unknown = sorted(set(data) - set(_KEYS))
    if unknown:
        raise scene_error(where, f"unknown key '{unknown[0]}' (known: {', '.join(_KEYS)})")
    out = Overrides(path=path)
    if "house_id" in data:
        out.house_id = _str(data["house_id"], "house_id", where)
    if "unit" in data:
        unit = data["unit"]
        if isinstance(unit, bool) or not isinstance(unit, (int, float)) or not 0 < float(unit) < 1e6:
            raise scene_error(where, f"unit must be a positive number of metres per scene unit, got {unit!r}")
        out.unit = float(unit)
    if "up" in data:
        if data["up"] not in ("y", "z"):
            raise scene_error(where, f"up must be 'y' or 'z', got {data['up']!r}")
        out.up = data["up"]
    if "windows" in data:
        if not isinstance(data["windows"], list) or not all(isinstance(w, str) for w in data["windows"]):
            raise scene_error(where, "windows must be a list of shape names or patterns")
        out.windows = list(data["windows"])
    for pattern, label in _table(data, "labels", where).items():
        if label not in LABELS:
            raise scene_error(where, f"labels.{pattern} = '{label}' is not one of {', '.join(LABELS)}")
        out.labels[pattern] = label
    for pattern, value in _table(data, "emitters", where).items():
        out.emitters[pattern] = _radiance(value, f"emitters.{pattern}", where)
    return out


def _str(value: Any, key: str, where: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise scene_error(where, f"{key} must be a non-empty string")
    return value.strip()


def _table(data: dict[str, Any], key: str, where: str) -> dict[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise scene_error(where, f"{key} must be a table of shape name or pattern -> value")
    return value


def _radiance(value: Any, key: str, where: str) -> tuple[float, float, float]:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [value] * 3
    if (not isinstance(value, list) or len(value) != 3
            or not all(isinstance(c, (int, float)) and not isinstance(c, bool) and c >= 0 for c in value)):
        raise scene_error(where, f"{key} must be a radiance [r, g, b] of non-negative numbers")
    return tuple(float(c) for c in value)
