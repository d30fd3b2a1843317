"""OBJ + MTL as third-party exporters write them: parsing, materials, labels, clear rejections."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mesh_fixtures import D, FLOOR_TEXTURE, H, W, srgb_mean, write_centimetre_room, write_obj_room
from svlight.scenes.meshfile import load_mesh_house
from svlight.scenes.meshfile.source_materials import roughness_from_phong
from svlight.scenes.meshfile.mtl import map_file_name
from svlight.scenes.record import SceneError, SceneRecord
from svlight.scenes.validate import validate_record


@pytest.fixture(scope="module")
def room(tmp_path_factory: pytest.TempPathFactory) -> SceneRecord:
    record = load_mesh_house(write_obj_room(tmp_path_factory.mktemp("obj") / "loft", name="model"))
    validate_record(record, "room")
    return record


def _by_name(record: SceneRecord) -> dict:
    return {s.name: s for s in record.shapes}


def test_groups_objects_and_materials_become_named_shapes_in_file_order(room) -> None:
    assert room.house_id == "loft"  # generic stem "model": the folder names the house
    assert [s.name for s in room.shapes] == ["Floor_01", "ceiling", "walls", "Object_7", "ceiling_lamp",
                                            "SteelTable", "curtain", "vase"]
    faces = {s.name: len(s.faces) for s in room.shapes}
    assert faces["walls"] == 8 and faces["SteelTable"] == 3  # four quads; a pentagon fanned into three


def test_negative_indices_tabs_and_uvs_resolve_to_the_written_corners(room) -> None:
    floor = _by_name(room)["Floor_01"]
    # Each vertex keeps its texture coordinate: u = x / W, v = z / D for this floor.
    np.testing.assert_allclose(floor.uvs, np.stack([floor.vertices[:, 0] / W, floor.vertices[:, 2] / D], 1),
                               atol=1e-7)
    np.testing.assert_allclose(floor.normals, np.tile([0, 1, 0], (4, 1)))
    tri = floor.vertices[floor.faces].astype(np.float64)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert np.all(normal[:, 1] > 0)  # winding as written (faces up into the room)
    walls = _by_name(room)["walls"]
    np.testing.assert_allclose(walls.vertices.min(0), [0, 0, 0]) and np.testing.assert_allclose(
        walls.vertices.max(0), [W, H, D])
    assert walls.normals is None  # one face had normals, three had none: neither kept


def test_kd_multiplies_map_kd_and_the_texture_is_stored_once(room) -> None:
    floor = _by_name(room)["Floor_01"]
    m = floor.material
    assert m.kind == "diffuse" and m.base_color == (0.8, 0.8, 0.8) and m.name == "oak"
    texture = room.textures[m.base_color_texture]
    np.testing.assert_array_equal(texture.pixels, FLOOR_TEXTURE)  # row 0 = top of the image
    np.testing.assert_allclose(floor.reflectance, 0.8 * srgb_mean(FLOOR_TEXTURE), rtol=1e-6)
    assert list(room.textures) == [m.base_color_texture]


def test_ke_glass_metal_plastic_and_opacity(room) -> None:
    s = _by_name(room)
    lamp = s["ceiling_lamp"]
    assert lamp.emission == (5.0, 4.0, 3.0) and lamp.label == "light" and not lamp.emitter_two_sided
    tri = lamp.vertices[lamp.faces].astype(np.float64)
    assert np.cross(tri[0, 1] - tri[0, 0], tri[0, 2] - tri[0, 0])[1] < 0  # emits down, into the room
    glass = s["Object_7"].material
    assert glass.kind == "thin_dielectric" and glass.ior == pytest.approx(1.52)  # one sheet: thin glass
    steel = s["SteelTable"].material
    assert steel.kind == "conductor" and steel.base_color == (0.9, 0.9, 0.9)
    assert steel.roughness == pytest.approx(roughness_from_phong(300)) == pytest.approx((2 / 302) ** 0.25)
    vase = s["vase"].material
    assert vase.kind == "plastic" and vase.specular == 0.5 and vase.ior == pytest.approx(1.45)
    assert s["curtain"].material.opacity == pytest.approx(0.4) and s["curtain"].material.kind == "diffuse"
    assert s["ceiling"].material.base_color == (0.7, 0.7, 0.7)


def test_labels_from_names_and_glass_in_a_wall_is_a_window(room) -> None:
    labels = {s.name: s.label for s in room.shapes}
    assert labels == {"Floor_01": "floor", "ceiling": "ceiling", "walls": "wall", "Object_7": "window",
                      "ceiling_lamp": "light", "SteelTable": "furniture", "curtain": "furniture",
                      "vase": "furniture"}
    assert room.meta["windows_from_glass"] == ["Object_7"]


def test_record_round_trips_through_arrays(room) -> None:
    arrays, attrs = room.to_arrays()
    back = SceneRecord.from_arrays(arrays, attrs)
    assert [s.material for s in back.shapes] == [s.material for s in room.shapes]
    np.testing.assert_array_equal(back.textures[room.shapes[0].material.base_color_texture].pixels, FLOOR_TEXTURE)


def test_centimetre_scene_with_unit_is_metres_and_without_is_refused_naming_unit(tmp_path: Path) -> None:
    record = load_mesh_house(write_centimetre_room(tmp_path / "cm"))
    validate_record(record, "cm")
    lo, hi = record.bbox()
    np.testing.assert_allclose(hi - lo, [W, H, D], atol=1e-5)
    bare = write_centimetre_room(tmp_path / "cm_bare", with_sidecar=False)
    with pytest.raises(SceneError, match="set unit in the sidecar"):
        validate_record(load_mesh_house(bare), str(bare))


def _obj(tmp_path: Path, body: str, mtl: str | None = None) -> Path:
    path = tmp_path / "bad.obj"
    path.write_text(body)
    if mtl is not None:
        (tmp_path / "bad.mtl").write_text(mtl)
    return path


@pytest.mark.parametrize("body, fragment", [
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", "line 4: vertex index 0 (OBJ indices start at 1"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", "line 4: vertex index -4 is out of range: 3 vertexs"),
    ("v 0 0 0\nv 1 0\n", "line 2: 'v' line needs 3 numbers"),
    ("v 0 0 0\nv 1 zero 0\n", "line 2: 'v' line with a non-number"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n", "texture coordinate index 1 is out of range"),
    ("v 0 0 0\nv 1 0 0\nf 1 2\n", "face with 2 vertices"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no 'f' faces"),
    ("mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "material library 'bad.mtl' (mtllib) not found"),
])
def test_bad_obj_fails_with_one_line_naming_file_and_cause(tmp_path: Path, body: str, fragment: str) -> None:
    path = _obj(tmp_path, body)
    with pytest.raises(SceneError) as err:
        load_mesh_house(path)
    message = str(err.value)
    assert message.startswith(str(path)) and fragment in message and "\n" not in message, message


def test_bad_mtl_and_missing_texture_name_their_file(tmp_path: Path) -> None:
    body = "mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n"
    _obj(tmp_path, body, "newmtl m\nKd 0.5 oops 0.5\n")
    with pytest.raises(SceneError, match=r"bad\.mtl: line 2: malformed 'Kd' in material 'm'"):
        load_mesh_house(tmp_path / "bad.obj")
    _obj(tmp_path, body, "newmtl m\nmap_Kd missing.png\n")
    with pytest.raises(SceneError, match=r"missing\.png: texture file not found"):
        load_mesh_house(tmp_path / "bad.obj")
    (tmp_path / "notimage.png").write_text("text")
    _obj(tmp_path, body, "newmtl m\nmap_Kd notimage.png\n")
    with pytest.raises(SceneError, match=r"notimage\.png: unreadable texture image"):
        load_mesh_house(tmp_path / "bad.obj")


def test_ambient_marked_light_is_rejected_with_the_fix(tmp_path: Path) -> None:
    body = ("mtllib bad.mtl\nv 0 0 0\nv 4 0 0\nv 4 0 3\nv 0 0 3\nusemtl floor\nf 1 2 3 4\n"
            "v 1 2 1\nv 2 2 1\nv 2 2 2\nusemtl light\nf 5 6 7\n")
    _obj(tmp_path, body, "newmtl floor\nKd 0.5 0.5 0.5\nnewmtl light\nKa 20 20 20\nKd 1 1 1\n")
    with pytest.raises(SceneError, match="material 'light' has Ka 20 20 20 .* add 'Ke 20 20 20'"):
        load_mesh_house(tmp_path / "bad.obj")


def test_map_options_are_skipped_and_names_keep_spaces() -> None:
    assert map_file_name("-s 1 1 1 -o 0 0 textures/oak floor.png".split()) == "textures/oak floor.png"
    assert map_file_name("-bm 0.5 -clamp on tex\\wood.jpg".split()) == "tex/wood.jpg"
    assert map_file_name(["-s", "2", "a.png"]) == "a.png"


def test_names_with_spaces_unicode_and_shell_characters(tmp_path: Path) -> None:
    folder = tmp_path / "maison d'été $(x) & co"
    obj = write_obj_room(folder, name="salon ü;rm -rf")
    (folder / "salon ü;rm -rf.mtl").rename(folder / "mat lib é.mtl")
    obj.write_text(obj.read_text().replace("mtllib salon ü;rm -rf.mtl", "mtllib mat lib é.mtl"))
    record = load_mesh_house(obj)
    assert record.house_id == "salon ü;rm -rf" and record.shapes[0].material.base_color_texture in record.textures
