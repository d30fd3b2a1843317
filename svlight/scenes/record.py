"""The normalized scene record every scene source is ingested into.

World units are metres, +Y up (DESIGN.md §6). A record is a flat list of triangle
meshes ("shapes"), each with one diffuse material, an optional emitted radiance and a
semantic label, plus the rooms and any viewpoints the source supplies.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

LABELS = ("wall", "floor", "ceiling", "window", "door", "furniture", "light", "other")


class SceneError(ValueError):
    """A scene source that cannot be turned into a valid record (the message names the file)."""


@dataclass
class Shape:
    """One triangle mesh with a diffuse material and an optional emitter."""

    name: str
    label: str
    vertices: np.ndarray  # float32 [V, 3], world metres, +Y up
    faces: np.ndarray  # int32 [F, 3], indices into this shape's vertices
    reflectance: tuple[float, float, float] = (0.5, 0.5, 0.5)  # linear RGB diffuse albedo
    emission: tuple[float, float, float] = (0.0, 0.0, 0.0)  # radiance; zero = not an emitter
    room: int = -1  # index into SceneRecord.rooms, -1 when unknown

    @property
    def is_emitter(self) -> bool:
        return max(self.emission) > 0.0

    @property
    def is_window(self) -> bool:
        return self.label == "window"


@dataclass
class Room:
    index: int
    name: str
    bbox_min: tuple[float, float, float]
    bbox_max: tuple[float, float, float]


@dataclass
class Viewpoint:
    """A camera supplied by the source: used as it is by the cameras stage."""

    origin: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_deg: float = 60.0


@dataclass
class SceneRecord:
    house_id: str
    source: str  # "procedural" | "mesh" | "mitsuba_xml"
    shapes: list[Shape]
    rooms: list[Room] = field(default_factory=list)
    viewpoints: list[Viewpoint] = field(default_factory=list)
    environment: dict[str, Any] | None = None  # an environment emitter the source itself carries
    meta: dict[str, Any] = field(default_factory=dict)

    # -- summaries -------------------------------------------------------------
    @property
    def n_faces(self) -> int:
        return int(sum(len(s.faces) for s in self.shapes))

    @property
    def n_vertices(self) -> int:
        return int(sum(len(s.vertices) for s in self.shapes))

    def bbox(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box of all non-window geometry."""
        pts = [s.vertices for s in self.shapes if len(s.vertices)]
        allv = np.concatenate(pts) if pts else np.zeros((1, 3), np.float32)
        return allv.min(axis=0), allv.max(axis=0)

    # -- (de)serialization to flat arrays + JSON attributes -----------------------
    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Flatten to concatenated arrays (for Zarr) and JSON-able attributes."""
        vcount = np.array([len(s.vertices) for s in self.shapes], np.int64)
        fcount = np.array([len(s.faces) for s in self.shapes], np.int64)
        arrays = {
            "vertices": np.concatenate([s.vertices for s in self.shapes]).astype(np.float32)
            if self.shapes
            else np.zeros((0, 3), np.float32),
            "faces": np.concatenate([s.faces for s in self.shapes]).astype(np.int32)
            if self.shapes
            else np.zeros((0, 3), np.int32),
            "shape_vertex_count": vcount,
            "shape_face_count": fcount,
            "reflectance": np.array([s.reflectance for s in self.shapes], np.float32).reshape(-1, 3),
            "emission": np.array([s.emission for s in self.shapes], np.float32).reshape(-1, 3),
        }
        attrs = {
            "house_id": self.house_id,
            "source": self.source,
            "shapes": [{"name": s.name, "label": s.label, "room": s.room} for s in self.shapes],
            "rooms": [
                {"index": r.index, "name": r.name, "bbox_min": list(r.bbox_min), "bbox_max": list(r.bbox_max)}
                for r in self.rooms
            ],
            "viewpoints": [
                {"origin": list(v.origin), "target": list(v.target), "up": list(v.up), "fov_deg": v.fov_deg}
                for v in self.viewpoints
            ],
            "environment": self.environment,
            "meta": self.meta,
        }
        json.dumps(attrs)  # fail early on anything not JSON-able
        return arrays, attrs

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], attrs: dict[str, Any]) -> "SceneRecord":
        vcount = np.asarray(arrays["shape_vertex_count"])
        fcount = np.asarray(arrays["shape_face_count"])
        voff = np.concatenate([[0], np.cumsum(vcount)])
        foff = np.concatenate([[0], np.cumsum(fcount)])
        verts, faces = np.asarray(arrays["vertices"]), np.asarray(arrays["faces"])
        refl, emis = np.asarray(arrays["reflectance"]), np.asarray(arrays["emission"])
        shapes = []
        for i, meta in enumerate(attrs["shapes"]):
            shapes.append(
                Shape(
                    name=meta["name"],
                    label=meta["label"],
                    room=int(meta["room"]),
                    vertices=verts[voff[i] : voff[i + 1]],
                    faces=faces[foff[i] : foff[i + 1]],
                    reflectance=tuple(float(x) for x in refl[i]),
                    emission=tuple(float(x) for x in emis[i]),
                )
            )
        rooms = [
            Room(r["index"], r["name"], tuple(r["bbox_min"]), tuple(r["bbox_max"])) for r in attrs.get("rooms", [])
        ]
        vps = [
            Viewpoint(tuple(v["origin"]), tuple(v["target"]), tuple(v["up"]), float(v["fov_deg"]))
            for v in attrs.get("viewpoints", [])
        ]
        return cls(
            house_id=attrs["house_id"],
            source=attrs["source"],
            shapes=shapes,
            rooms=rooms,
            viewpoints=vps,
            environment=attrs.get("environment"),
            meta=attrs.get("meta", {}),
        )
