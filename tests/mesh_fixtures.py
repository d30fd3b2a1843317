"""Third-party-style mesh scenes written by the tests (nothing downloaded).

- ``write_obj_room``: OBJ+MTL as exporters write them — tabs, CRLF, comments, ``g``/``o``
  groups, negative indices, quads and a pentagon, ``v/vt/vn`` and ``v//vn`` corners,
  ``Kd`` x ``map_Kd`` (with map options), ``Ke`` emitter, glass (``illum 7``), metal
  (``illum 3``), a translucent curtain (``d``), a Phong plastic.
- ``write_glb_room``: GLB with a base-colour texture, metallic-roughness factors,
  ``KHR_materials_emissive_strength``, ``KHR_materials_transmission`` glass, UVs, normals.
- ``write_centimetre_room``: the same kind of room modelled in centimetres.
All rooms are 4 x 2.6 x 3 m boxes seen from inside (in their file units).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image

W, H, D = 4.0, 2.6, 3.0
FLOOR_TEXTURE = np.array([[[200, 40, 40]] * 4] * 2 + [[[40, 40, 200]] * 4] * 2, np.uint8)  # top red, bottom blue


def srgb_mean(pixels: np.ndarray) -> np.ndarray:
    """Mean linear RGB of uint8 sRGB pixels (computed independently of svlight)."""
    x = pixels.reshape(-1, pixels.shape[-1])[:, :3] / 255.0
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4).mean(axis=0)


def write_obj_room(folder: Path, scale: float = 1.0, name: str = "room") -> Path:
    """OBJ + MTL + PNG in ``folder``; returns the OBJ path."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "textures").mkdir(exist_ok=True)
    Image.fromarray(FLOOR_TEXTURE).save(folder / "textures" / "oak floor.png")
    s = scale
    w, h, d = W * s, H * s, D * s
    lines = [
        "# Exported by SomeTool 2.1",
        f"mtllib {name}.mtl",
        "",
        "o Floor_01",
        # tabs and repeated spaces between numbers
        f"v\t0\t0\t0", f"v  {w}  0  0", f"v {w} 0 {d}", f"v 0 0 {d}",
        "vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1",
        "vn 0 1 0",
        "usemtl oak",
        # one quad, negative (relative) indices, v/vt/vn corners; counter-clockwise seen from above
        "f -1/-1/-1 -2/-2/-1 -3/-3/-1 -4/-4/-1",
        "",
        "g ceiling",
        f"v 0 {h} 0", f"v {w} {h} 0", f"v {w} {h} {d}", f"v 0 {h} {d}",
        "usemtl white",
        "f 5 6 7 8",
        "g walls",
        f"v 0 0 0", f"v 0 {h} 0", f"v {w} {h} 0", f"v {w} 0 0",  # z = 0 wall
        f"v 0 0 {d}", f"v {w} 0 {d}", f"v {w} {h} {d}", f"v 0 {h} {d}",  # z = d wall
        f"v 0 0 0", f"v 0 0 {d}", f"v 0 {h} {d}", f"v 0 {h} 0",  # x = 0 wall
        f"v {w} 0 0", f"v {w} {h} 0", f"v {w} {h} {d}", f"v {w} 0 {d}",  # x = w wall
        "vn 0 0 1",
        "f 9//2 10//2 11//2 12//2",
        "f -12 -11 -10 -9",
        "f -8 -7 -6 -5",
        "f -4 -3 -2 -1",
        "",
        "g Object_7",  # an unnamed pane of glass, 2 cm inside the x = w wall
        f"v {w - 0.02 * s} {0.9 * s} {1.0 * s}", f"v {w - 0.02 * s} {0.9 * s} {2.0 * s}",
        f"v {w - 0.02 * s} {2.0 * s} {2.0 * s}", f"v {w - 0.02 * s} {2.0 * s} {1.0 * s}",
        "usemtl Material.003",
        "f -4 -3 -2 -1",
        "",
        "o ceiling_lamp",  # faces down into the room
        f"v {1.5 * s} {h - 0.01 * s} {1.0 * s}", f"v {2.5 * s} {h - 0.01 * s} {1.0 * s}",
        f"v {2.5 * s} {h - 0.01 * s} {2.0 * s}", f"v {1.5 * s} {h - 0.01 * s} {2.0 * s}",
        "usemtl emissive",
        "f -4 -3 -2 -1",
        "",
        "o SteelTable",  # a pentagon top: fan-triangulated into 3 triangles
        f"v {1.0 * s} {0.75 * s} {1.0 * s}", f"v {1.6 * s} {0.75 * s} {1.0 * s}", f"v {1.8 * s} {0.75 * s} {1.4 * s}",
        f"v {1.3 * s} {0.75 * s} {1.8 * s}", f"v {0.8 * s} {0.75 * s} {1.4 * s}",
        "usemtl steel",
        "f -1 -2 -3 -4 -5",
        "o curtain",
        f"v {0.3 * s} {0.2 * s} {0.05 * s}", f"v {1.3 * s} {0.2 * s} {0.05 * s}",
        f"v {1.3 * s} {2.2 * s} {0.05 * s}", f"v {0.3 * s} {2.2 * s} {0.05 * s}",
        "usemtl voile",
        "s 1",
        "f -4 -3 -2 -1",
        "o vase",
        f"v {3.0 * s} 0 {2.5 * s}", f"v {3.2 * s} 0 {2.5 * s}", f"v {3.1 * s} {0.4 * s} {2.6 * s}",
        "usemtl glaze",
        "f -3 -2 -1",
    ]
    (folder / f"{name}.obj").write_bytes(("\r\n".join(lines) + "\r\n").encode())
    mtl = [
        "# materials",
        "newmtl oak",
        "\tKd 0.8 0.8 0.8",
        "\tKs 0 0 0",
        "\tmap_Kd -s 1 1 1 -o 0 0 textures/oak floor.png",
        "newmtl white",
        "Kd 0.7 0.7 0.7 # plain",
        "illum 1",
        "newmtl Material.003",
        "Kd 0 0 0", "Ks 1 1 1", "Ns 1000", "Ni 1.52", "d 1.0", "illum 7",
        "newmtl emissive",
        "Kd 0.9 0.9 0.9", "Ke 5 4 3", "illum 1",
        "newmtl steel",
        "Kd 0.05 0.05 0.05", "Ks 0.9 0.9 0.9", "Ns 300", "illum 3",
        "newmtl voile",
        "Kd 0.9 0.85 0.8", "d 0.4", "illum 1",
        "newmtl glaze",
        "Kd 0.2 0.3 0.6", "Ks 0.5 0.5 0.5", "Ns 98", "Ni 1.45", "illum 2",
    ]
    (folder / f"{name}.mtl").write_text("\n".join(mtl) + "\n")
    return folder / f"{name}.obj"


def _quad(p0, u, v) -> tuple[np.ndarray, np.ndarray]:
    p0, u, v = (np.asarray(x, np.float64) for x in (p0, u, v))
    verts = np.array([p0, p0 + u, p0 + u + v, p0 + v])
    return verts, np.array([[0, 1, 2], [0, 2, 3]])


def write_glb_room(path: Path) -> Path:
    """A GLB room with PBR materials; extensions trimesh cannot write are patched into its JSON."""
    scene = trimesh.Scene()

    def add(name, verts, faces, material, uv=None, normals=None):
        mesh = trimesh.Trimesh(verts, faces, process=False, vertex_normals=normals)
        mesh.visual = trimesh.visual.TextureVisuals(uv=uv, material=material)
        scene.add_geometry(mesh, geom_name=name, node_name=name)

    pbr = trimesh.visual.material.PBRMaterial
    v, f = _quad((0, 0, D), (W, 0, 0), (0, 0, -D))  # floor, normal +y
    add("floor", v, f, pbr(name="oak", baseColorFactor=[0.5, 0.5, 0.5, 1.0], metallicFactor=0.0,
                           roughnessFactor=0.8, baseColorTexture=Image.fromarray(FLOOR_TEXTURE)),
        uv=np.array([[0, 0], [1, 0], [1, 1], [0, 1]], np.float64), normals=np.tile([0.0, 1.0, 0.0], (4, 1)))
    walls = [((0, 0, 0), (W, 0, 0), (0, H, 0)), ((W, 0, D), (-W, 0, 0), (0, H, 0)),
             ((0, 0, D), (0, 0, -D), (0, H, 0)), ((W, 0, 0), (0, 0, D), (0, H, 0)),
             ((0, H, 0), (0, 0, D), (W, 0, 0))]
    white = pbr(name="plaster", baseColorFactor=[0.7, 0.7, 0.7, 1.0], metallicFactor=0.0, roughnessFactor=1.0)
    for i, (p0, a, b) in enumerate(walls):
        v, f = _quad(p0, a, b)
        add("ceiling" if i == 4 else f"wall_{i}", v, f, white)
    v, f = _quad((1.5, H - 0.01, 1.0), (1.0, 0, 0), (0, 0, 1.0))  # normal -y: into the room
    add("panel", v, f, pbr(name="glow", baseColorFactor=[1, 1, 1, 1], emissiveFactor=[1.0, 0.8, 0.6],
                           metallicFactor=0.0, roughnessFactor=1.0, doubleSided=False))
    v, f = _quad((1.0, 0.75, 1.0), (0.8, 0, 0), (0, 0, 0.6))
    add("shelf", v, f, pbr(name="chrome", baseColorFactor=[0.9, 0.9, 0.9, 1.0], metallicFactor=1.0,
                           roughnessFactor=0.2))
    v, f = _quad((W - 0.02, 0.9, 1.0), (0, 0, 1.0), (0, 1.1, 0))
    add("mesh_12", v, f, pbr(name="glass", baseColorFactor=[1, 1, 1, 1], metallicFactor=0.0, roughnessFactor=0.0))
    data = scene.export(file_type="glb")

    def patch(doc):
        for m in doc["materials"]:
            if m.get("name") == "glow":
                m.setdefault("extensions", {})["KHR_materials_emissive_strength"] = {"emissiveStrength": 4.0}
            if m.get("name") == "glass":
                m.setdefault("extensions", {})["KHR_materials_transmission"] = {"transmissionFactor": 1.0}
                m["extensions"]["KHR_materials_ior"] = {"ior": 1.45}
        doc["extensionsUsed"] = ["KHR_materials_emissive_strength", "KHR_materials_transmission",
                                 "KHR_materials_ior"]

    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(patch_glb_json(data, patch))
    return path


def patch_glb_json(data: bytes, edit) -> bytes:
    """Rewrite a GLB's JSON chunk with ``edit(doc)`` (chunks re-padded to 4 bytes)."""
    length = int.from_bytes(data[12:16], "little")
    doc = json.loads(data[20 : 20 + length])
    rest = data[20 + length :]
    edit(doc)
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    chunk = len(text).to_bytes(4, "little") + b"JSON" + text
    total = 12 + len(chunk) + len(rest)
    return b"glTF" + (2).to_bytes(4, "little") + total.to_bytes(4, "little") + chunk + rest


def write_centimetre_room(folder: Path, with_sidecar: bool = True) -> Path:
    """The OBJ room in centimetres; returns the sidecar (``unit = 0.01``) or the bare OBJ."""
    obj = write_obj_room(folder, scale=100.0, name="kitchen_cm")
    if not with_sidecar:
        return obj
    (folder / "kitchen_cm.toml").write_text('mesh = "kitchen_cm.obj"\nunit = 0.01\n')
    return folder / "kitchen_cm.toml"
