"""GLB with metallic-roughness PBR, base-colour textures, emissive strength, transmission glass."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mesh_fixtures import FLOOR_TEXTURE, patch_glb_json, srgb_mean, write_glb_room
from svlight.scenes.meshfile import load_mesh_house
from svlight.scenes.meshfile.sidecar import gltf_json
from svlight.scenes.record import SceneError, SceneRecord
from svlight.scenes.validate import validate_record


@pytest.fixture(scope="module")
def glb(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_glb_room(tmp_path_factory.mktemp("glb") / "showroom.glb")


@pytest.fixture(scope="module")
def room(glb: Path) -> SceneRecord:
    record = load_mesh_house(glb)
    validate_record(record, str(glb))
    return record


def _materials(glb: Path) -> dict:
    return {m["name"]: m for m in gltf_json(glb)["materials"]}


def test_base_colour_texture_factor_uvs_and_normals(glb: Path, room: SceneRecord) -> None:
    floor = room.shapes[0]
    assert floor.name == "floor" and floor.label == "floor"
    m = floor.material
    factor = _materials(glb)["oak"]["pbrMetallicRoughness"]["baseColorFactor"][:3]
    assert m.kind == "principled" and m.base_color == pytest.approx(tuple(factor))  # the file's exact factor
    assert m.metallic == 0.0 and m.roughness == pytest.approx(0.8)
    np.testing.assert_array_equal(room.textures[m.base_color_texture].pixels, FLOOR_TEXTURE)
    np.testing.assert_allclose(floor.reflectance, np.asarray(factor) * srgb_mean(FLOOR_TEXTURE), rtol=1e-6)
    # UVs come back v-up (glTF stores v down): the corner written at v = 1 is the image's top row.
    np.testing.assert_allclose(floor.uvs, [[0, 0], [1, 0], [1, 1], [0, 1]], atol=1e-7)
    np.testing.assert_allclose(floor.normals, np.tile([0, 1, 0], (4, 1)), atol=1e-7)
    assert room.shapes[1].normals is None  # no normals in the file: none invented


def test_emissive_strength_metal_glass_and_sidedness(room: SceneRecord) -> None:
    s = {x.name: x for x in room.shapes}
    panel = s["panel"]
    np.testing.assert_allclose(panel.emission, [4.0, 3.2, 2.4], rtol=1e-6)  # factor x emissiveStrength 4
    assert panel.label == "light" and not panel.emitter_two_sided and not panel.material.two_sided
    assert s["shelf"].material.metallic == 1.0 and s["shelf"].material.roughness == pytest.approx(0.2)
    glass = s["mesh_12"]
    assert glass.material.kind == "thin_dielectric" and glass.material.ior == pytest.approx(1.45)
    assert glass.label == "window"  # an upright glass sheet in a wall


def test_gltf_defaults_double_sided_emitters_and_blend_opacity(tmp_path: Path, glb: Path) -> None:
    def edit(doc):
        for m in doc["materials"]:
            if m["name"] == "glow":
                m["doubleSided"] = True
            if m["name"] == "chrome":
                m["pbrMetallicRoughness"].pop("metallicFactor", None)  # glTF default: 1
                m["pbrMetallicRoughness"].pop("roughnessFactor", None)
                m["pbrMetallicRoughness"]["baseColorFactor"] = [0.9, 0.9, 0.9, 0.25]
                m["alphaMode"] = "BLEND"

    path = tmp_path / "edited.glb"
    path.write_bytes(patch_glb_json(glb.read_bytes(), edit))
    s = {x.name: x for x in load_mesh_house(path).shapes}
    assert s["panel"].emitter_two_sided
    chrome = s["shelf"].material
    assert (chrome.metallic, chrome.roughness, chrome.opacity) == (1.0, 1.0, pytest.approx(0.25))


def test_truncated_glb_is_a_one_line_corrupt_mesh(tmp_path: Path, glb: Path) -> None:
    path = tmp_path / "cut.glb"
    path.write_bytes(glb.read_bytes()[:200])
    with pytest.raises(SceneError) as err:
        load_mesh_house(path)
    assert str(err.value).startswith(str(path)) and "corrupt mesh" in str(err.value)
    assert "\n" not in str(err.value)


def test_gltf_buffers_outside_the_scene_folder_are_refused(tmp_path: Path, glb: Path) -> None:
    import json

    import trimesh

    scene = trimesh.load(str(glb), force="scene", process=False)
    files = scene.export(file_type="gltf")
    folder = tmp_path / "hall"
    folder.mkdir()
    doc = json.loads(files.pop("model.gltf"))
    for name, data in files.items():  # buffers one folder up, where a scene must not reach
        (tmp_path / name).write_bytes(data)
    for buffer in doc["buffers"]:
        buffer["uri"] = "../" + buffer["uri"]
    (folder / "hall.gltf").write_text(json.dumps(doc))
    with pytest.raises(SceneError, match=r"hall\.gltf: '.*gltf_buffer_0\.bin' is outside the scene folder"):
        load_mesh_house(folder / "hall.gltf")
    assert len(load_mesh_house(folder / "hall.gltf", allow_outside=True).shapes) == len(scene.graph.nodes_geometry)


def test_texture_image_names_label_generic_meshes(tmp_path: Path, glb: Path) -> None:
    def edit(doc):
        for node in doc["nodes"]:
            if node.get("name") == "floor":
                node["name"] = "Mesh.004"
        for mesh in doc["meshes"]:
            mesh["name"] = "Mesh.004" if mesh.get("name") == "floor" else mesh.get("name")
        for m in doc["materials"]:
            if m["name"] == "oak":
                m["name"] = "Material.002"
        doc["images"][0]["name"] = "Planks_Floor_basecolor"

    path = tmp_path / "generic.glb"
    path.write_bytes(patch_glb_json(glb.read_bytes(), edit))
    shape = load_mesh_house(path).shapes[0]
    assert shape.name == "Mesh.004" and shape.material.name == "Material.002" and shape.label == "floor"
