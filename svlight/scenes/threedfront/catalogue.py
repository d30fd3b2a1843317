"""The 3D-FUTURE model folder: categories (``model_info.json``) and models (``<jid>/raw_model.obj`` + ``texture.png``).

``model_info.json`` at the top of the folder is the published list of
``{"model_id", "super-category", "category", "style", "theme", "material"}`` entries. A model
is ``<jid>/raw_model.obj`` (metres, +Y up, origin at the model's placement point) with its UV
atlas ``<jid>/texture.png``; its ``model.mtl`` is not read: every part samples ``texture.png``
as its diffuse colour, and the MTL's emission values (set on most models) would light every
piece of furniture.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from svlight.scenes.meshfile.obj import parse_obj
from svlight.scenes.record import SceneError
from svlight.scenes.validate import scene_error

MODEL_INFO = "model_info.json"
MODEL_OBJ = "raw_model.obj"
MODEL_TEXTURE = "texture.png"


@dataclass(frozen=True)
class Category:
    super_category: str
    category: str

    @property
    def text(self) -> str:
        return f"{self.super_category} / {self.category}" if self.super_category else self.category


@dataclass
class ModelPart:
    """One OBJ group / material run of a model, in model space."""

    name: str
    vertices: np.ndarray  # float64 [V, 3]
    faces: np.ndarray  # int64 [F, 3]
    uvs: np.ndarray | None
    normals: np.ndarray | None


def read_model_info(future: Path) -> dict[str, Category]:
    """Categories by model id; {} when the file is absent (the house files' own categories are used)."""
    path = future / MODEL_INFO
    if not path.is_file():
        return {}
    try:
        entries = json.loads(path.read_bytes().decode("utf-8-sig"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise scene_error(str(path), f"unreadable 3D-FUTURE model_info.json ({exc})") from None
    if not isinstance(entries, list):
        raise scene_error(str(path), "3D-FUTURE model_info.json must be a list of model entries")
    out = {}
    for e in entries:
        if isinstance(e, dict) and isinstance(e.get("model_id"), str):
            cat, sup = e.get("category"), e.get("super-category")
            if isinstance(cat, str) and cat.strip():
                out[e["model_id"]] = Category(str(sup or "").strip(), cat.strip())
    return out


def model_obj(future: Path, jid: str) -> Path:
    return future / jid / MODEL_OBJ


def model_texture(future: Path, jid: str) -> Path:
    return future / jid / MODEL_TEXTURE


def read_model(future: Path, jid: str) -> list[ModelPart]:
    """The parts of a model's raw_model.obj; SceneError naming the file."""
    path = model_obj(future, jid)
    if not path.is_file():
        raise scene_error(str(path), f"3D-FUTURE model file not found (furniture jid {jid})")
    try:
        obj = parse_obj(path)
    except SceneError:
        raise
    except (OSError, ValueError) as exc:
        raise scene_error(str(path), f"unreadable model ({type(exc).__name__}: {exc})") from None
    names: set[str] = set()
    parts = []
    for i, s in enumerate(obj.shapes):
        name = s.group or s.material or f"part{i}"
        base, k = name, 1
        while name in names:
            name, k = f"{base}_{k}", k + 1
        names.add(name)
        parts.append(ModelPart(name, s.vertices, s.faces, s.uvs, s.normals))
    return parts
