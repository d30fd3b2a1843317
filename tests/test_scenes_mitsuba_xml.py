"""Mitsuba XML houses: a Cornell-like box of rectangle / cube / obj / analytic shapes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba")

from svlight.scenes.mitsuba_xml import load_xml_house  # noqa: E402
from svlight.scenes.record import SceneError  # noqa: E402
from svlight.scenes.validate import validate_record  # noqa: E402
from svlight.scenes.procedural.walls import face_normals, mesh_area  # noqa: E402

TABLE_VERTS = np.array([[0, 0, 0], [0.6, 0, 0], [0.6, 0, 0.4], [0, 0, 0.4]], np.float64)

CORNELL = """<scene version="3.0.0">
  <sensor type="perspective" id="cam">
    <float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0, 1, 3.5" target="0, 1, 0" up="0, 1, 0"/></transform>
  </sensor>
  <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.7, 0.7, 0.65"/></bsdf>
  <bsdf type="twosided" id="red"><bsdf type="diffuse"><rgb name="reflectance" value="0.6, 0.1, 0.1"/></bsdf></bsdf>
  <shape type="rectangle" id="floor">
    <transform name="to_world"><rotate x="1" angle="-90"/><scale value="1.5"/><translate y="0"/></transform>
    <ref id="white"/>
  </shape>
  <shape type="rectangle" id="ceiling">
    <transform name="to_world"><rotate x="1" angle="90"/><scale value="1.5"/><translate y="2"/></transform>
    <ref id="white"/>
  </shape>
  <shape type="rectangle" id="back_wall">
    <transform name="to_world"><scale x="1.5" y="1"/><translate y="1" z="-1.5"/></transform>
    <ref id="white"/>
  </shape>
  <shape type="rectangle" id="left_wall">
    <transform name="to_world">
      <rotate y="1" angle="90"/><scale x="1" y="1" z="1.5"/><translate x="-1.5" y="1"/>
    </transform>
    <ref id="red"/>
  </shape>
  <shape type="cube" id="tall_box">
    <transform name="to_world"><scale x="0.3" y="0.6" z="0.3"/><translate x="0.6" y="0.6" z="-0.5"/></transform>
    <bsdf type="diffuse"><float name="reflectance" value="0.25"/></bsdf>
  </shape>
  <shape type="obj" id="side_table">
    <string name="filename" value="table.obj"/>
    <transform name="to_world"><translate x="-1" y="0.5" z="0.2"/></transform>
    <bsdf type="roughplastic"><rgb name="diffuse_reflectance" value="0.3, 0.2, 0.1"/></bsdf>
  </shape>
  <shape type="sphere" id="ball">
    <point name="center" x="0.2" y="0.3" z="0.4"/><float name="radius" value="0.25"/>
    <bsdf type="conductor"/>
  </shape>
  <shape type="disk" id="ceiling_lamp">
    <transform name="to_world"><scale value="0.2"/><rotate x="1" angle="90"/><translate y="1.99"/></transform>
    <emitter type="area"><rgb name="radiance" value="8, 7, 6"/></emitter>
  </shape>
  <shape type="rectangle" id="panel">
    <transform name="to_world"><rotate x="1" angle="90"/><scale value="0.3"/><translate x="0.8" y="1.98"/></transform>
    <emitter type="area"><rgb name="radiance" value="2"/></emitter>
  </shape>
  EXTRA
</scene>
"""


def _write(tmp_path: Path, extra: str = "", name: str = "cornell.xml") -> Path:
    obj = "o side_table\n" + "".join(f"v {x} {y} {z}\n" for x, y, z in TABLE_VERTS) + "f 1 3 2\nf 1 4 3\n"
    (tmp_path / "table.obj").write_text(obj)
    path = tmp_path / name
    path.write_text(CORNELL.replace("EXTRA", extra))
    return path


@pytest.fixture(scope="module")
def cornell(tmp_path_factory) -> Path:
    sky = '<emitter type="constant"><rgb name="radiance" value="0.1, 0.2, 0.3"/></emitter>'
    return _write(tmp_path_factory.mktemp("xml"), sky)


def test_meshes_materials_emitters_and_camera(cornell: Path) -> None:
    previous = mi.variant()
    mi.set_variant("llvm_ad_rgb")
    try:
        rec = load_xml_house(str(cornell))
        assert mi.variant() == "llvm_ad_rgb"  # the caller's variant is restored
    finally:
        if previous is not None:
            mi.set_variant(previous)
    validate_record(rec, str(cornell))
    s = {x.name: x for x in rec.shapes}
    assert list(s) == ["floor", "ceiling", "back_wall", "left_wall", "tall_box", "side_table", "ball",
                       "ceiling_lamp", "panel"]
    assert rec.house_id == "cornell" and rec.source == "mitsuba_xml"
    assert [s[n].label for n in s] == ["floor", "ceiling", "wall", "wall", "other", "furniture", "other",
                                       "light", "light"]
    # Rectangles: [-1, 1]^2 at z = 0 facing +z, through to_world.
    np.testing.assert_allclose(s["floor"].vertices.min(0), [-1.5, 0, -1.5], atol=1e-6)
    np.testing.assert_allclose(s["floor"].vertices.max(0), [1.5, 0, 1.5], atol=1e-6)
    np.testing.assert_allclose(face_normals(s["floor"].vertices, s["floor"].faces)[0], [0, 1, 0], atol=1e-6)
    np.testing.assert_allclose(face_normals(s["ceiling"].vertices, s["ceiling"].faces)[0], [0, -1, 0], atol=1e-6)
    np.testing.assert_allclose(s["left_wall"].vertices[:, 0], -1.5, atol=1e-6)
    np.testing.assert_allclose(s["tall_box"].vertices.min(0), [0.3, 0.0, -0.8], atol=1e-6)
    np.testing.assert_allclose(s["tall_box"].vertices.max(0), [0.9, 1.2, -0.2], atol=1e-6)
    table = s["side_table"].vertices.astype(np.float64)
    np.testing.assert_allclose(np.sort(table, axis=0), np.sort(TABLE_VERTS + [-1, 0.5, 0.2], axis=0), atol=1e-6)
    # Materials: diffuse, twosided diffuse, float reflectance, plastic diffuse part, unknown BSDF -> grey.
    np.testing.assert_allclose(s["floor"].reflectance, [0.7, 0.7, 0.65], atol=1e-6)
    np.testing.assert_allclose(s["left_wall"].reflectance, [0.6, 0.1, 0.1], atol=1e-6)
    np.testing.assert_allclose(s["tall_box"].reflectance, [0.25] * 3, atol=1e-6)
    np.testing.assert_allclose(s["side_table"].reflectance, [0.3, 0.2, 0.1], atol=1e-6)
    assert s["ball"].material.kind == "conductor" and s["ball"].material.conductor == "none"
    assert s["ball"].material.roughness == 0.0 and s["ball"].reflectance == (1.0, 1.0, 1.0)  # Mitsuba's mirror
    assert s["side_table"].material.kind == "plastic" and s["side_table"].material.distribution == "beckmann"
    assert s["side_table"].material.roughness == pytest.approx(0.1**0.5)  # Mitsuba's default alpha 0.1
    assert s["left_wall"].material.two_sided and not s["floor"].material.two_sided
    assert "approximated" not in rec.meta
    np.testing.assert_allclose(s["ceiling_lamp"].emission, [8, 7, 6])
    np.testing.assert_allclose(s["panel"].emission, [2, 2, 2])
    assert not s["floor"].is_emitter
    # Analytic shapes are tessellated where they are.
    d = np.linalg.norm(s["ball"].vertices - np.array([0.2, 0.3, 0.4]), axis=1)
    np.testing.assert_allclose(d, 0.25, atol=1e-6)
    assert mesh_area(s["ball"].vertices, s["ball"].faces) == pytest.approx(4 * np.pi * 0.25**2, rel=0.01)
    centroids = s["ball"].vertices[s["ball"].faces].mean(axis=1) - [0.2, 0.3, 0.4]
    assert np.all(np.einsum("ij,ij->i", centroids, face_normals(s["ball"].vertices, s["ball"].faces)) > 0)
    lamp = s["ceiling_lamp"]
    assert mesh_area(lamp.vertices, lamp.faces) == pytest.approx(np.pi * 0.2**2, rel=0.01)
    np.testing.assert_allclose(lamp.vertices[:, 1], 1.99, atol=1e-6)
    np.testing.assert_allclose(face_normals(lamp.vertices, lamp.faces), [[0, -1, 0]] * len(lamp.faces), atol=1e-6)
    # Environment and camera.
    assert rec.environment["type"] == "constant"
    np.testing.assert_allclose(rec.environment["params"]["radiance.value"], [0.1, 0.2, 0.3], atol=1e-6)
    np.testing.assert_allclose(rec.environment["radiance"], [0.1, 0.2, 0.3], atol=1e-6)
    (vp,) = rec.viewpoints
    np.testing.assert_allclose(vp.origin, [0, 1, 3.5], atol=1e-6)
    np.testing.assert_allclose(vp.target, [0, 1, 2.5], atol=1e-6)
    np.testing.assert_allclose(vp.up, [0, 1, 0], atol=1e-6)
    assert vp.fov_deg == pytest.approx(40.0)


def test_z_up_scene_is_turned_to_y_up(cornell: Path) -> None:
    y_up, z_up = load_xml_house(str(cornell)), load_xml_house(str(cornell), house_id="turned", up="z")
    assert z_up.house_id == "turned"
    for a, b in zip(y_up.shapes, z_up.shapes):
        x, y, z = a.vertices.T
        np.testing.assert_allclose(b.vertices, np.stack([x, z, -y], axis=1), atol=1e-6)
    np.testing.assert_allclose(z_up.viewpoints[0].origin, [0, 3.5, -1], atol=1e-6)
    np.testing.assert_allclose(z_up.viewpoints[0].up, [0, 0, -1], atol=1e-6)
    np.testing.assert_allclose(np.array(z_up.environment["to_world"])[:3, :3], [[1, 0, 0], [0, 0, 1], [0, -1, 0]],
                               atol=1e-6)


def test_envmap_environment_records_its_file(tmp_path: Path) -> None:
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {"RGB": np.full((4, 8, 3), 0.5, np.float32)}) as exr:
        exr.write(str(tmp_path / "sky.exr"))
    xml = _write(tmp_path, '<emitter type="envmap"><string name="filename" value="sky.exr"/>'
                           '<float name="scale" value="3"/></emitter>')
    env = load_xml_house(str(xml)).environment
    assert env["type"] == "envmap" and env["scale"] == pytest.approx(3.0)
    assert env["filename"] == str((tmp_path / "sky.exr").resolve())


@pytest.mark.parametrize(
    "extra, fragment",
    [
        ('<shape type="shapegroup" id="grp"><shape type="sphere"/></shape>'
         '<shape type="instance" id="copy_1"><ref id="grp"/></shape>', "shape 'copy_1' (Instance) is not a mesh"),
        ('<emitter type="point" id="bulb"><point name="position" x="0" y="1" z="0"/></emitter>',
         "emitter 'bulb' (PointLight)"),
        ("<shape type=", "not well-formed XML"),
        ('<shape type="no_such_plugin" id="odd"/>', "Mitsuba could not load it"),
    ],
)
def test_unsupported_content_raises_scene_error_naming_file(tmp_path: Path, extra: str, fragment: str) -> None:
    path = _write(tmp_path, extra, name="odd_scene.xml")
    with pytest.raises(SceneError) as err:
        load_xml_house(str(path))
    message = str(err.value)
    assert message.startswith(str(path)) and fragment in message and "\n" not in message


def test_missing_xml(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match="absent.xml: file not found"):
        load_xml_house(str(tmp_path / "absent.xml"))


def test_unusual_bsdfs_map_to_the_nearest_material_with_a_note(tmp_path: Path) -> None:
    if mi.variant() is None:  # mi.Bitmap needs one
        mi.set_variant("scalar_rgb")
    mi.Bitmap(np.full((4, 4, 3), 200, np.uint8)).write(str(tmp_path / "tile.png"))
    extra = """
  <shape type="cube" id="bumpy"><bsdf type="bumpmap"><texture type="checkerboard"/>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.4, 0.6"/></bsdf></bsdf></shape>
  <shape type="cube" id="blend"><bsdf type="blendbsdf"><float name="weight" value="0.8"/>
    <bsdf type="diffuse"/><bsdf type="roughconductor"><string name="material" value="Au"/></bsdf></bsdf></shape>
  <shape type="cube" id="numeric_metal"><bsdf type="conductor">
    <rgb name="eta" value="0.2, 0.9, 1.1"/><rgb name="k" value="3.9, 2.4, 2.2"/></bsdf></shape>
  <shape type="cube" id="checker"><bsdf type="diffuse"><texture type="checkerboard" name="reflectance">
    <rgb name="color0" value="0.1"/><rgb name="color1" value="0.5"/></texture></bsdf></shape>
  <shape type="cube" id="ghost"><bsdf type="null"/></shape>
  <shape type="cube" id="raw_tile"><bsdf type="diffuse"><texture type="bitmap" name="reflectance">
    <string name="filename" value="tile.png"/><boolean name="raw" value="true"/></texture></bsdf></shape>
  <shape type="sphere" id="textured_ball"><float name="radius" value="0.1"/>
    <bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="tile.png"/>
    </texture></bsdf></shape>
  <shape type="cube" id="curtain"><bsdf type="mask"><float name="opacity" value="0.25"/>
    <bsdf type="roughdielectric"><float name="alpha" value="0.09"/></bsdf></bsdf></shape>
"""
    rec = load_xml_house(str(_write(tmp_path, extra, name="odd.xml")))
    s = {x.name: x for x in rec.shapes}
    m = {n: s[n].material for n in s}
    assert m["bumpy"].kind == "diffuse" and m["bumpy"].base_color == pytest.approx((0.2, 0.4, 0.6))
    assert m["blend"].kind == "conductor" and m["blend"].conductor == "Au"
    assert m["numeric_metal"].kind == "conductor" and m["numeric_metal"].conductor == "none"
    n, k = np.array([0.2, 0.9, 1.1]), np.array([3.9, 2.4, 2.2])
    np.testing.assert_allclose(m["numeric_metal"].base_color, ((n - 1) ** 2 + k**2) / ((n + 1) ** 2 + k**2), rtol=1e-5)
    assert m["checker"].base_color == pytest.approx((0.3, 0.3, 0.3))
    assert m["ghost"].opacity == 0.0
    raw = rec.textures[m["raw_tile"].base_color_texture]
    assert not raw.srgb and s["raw_tile"].reflectance == pytest.approx((200 / 255,) * 3, rel=1e-6)
    assert m["textured_ball"].base_color_texture is None  # no UVs on a tessellated sphere: the mean colour
    assert s["textured_ball"].reflectance == pytest.approx((0.57758,) * 3, abs=1e-4)  # sRGB 200 decoded
    assert m["curtain"].opacity == pytest.approx(0.25) and m["curtain"].kind == "dielectric"
    assert m["curtain"].roughness == pytest.approx(0.3) and m["curtain"].distribution == "beckmann"
    # Mitsuba renders the file's own BSDFs (source_bsdf); svlight's Material of them is noted where it
    # leaves something out. Only the textured sphere (no UVs once tessellated) is rendered from that Material.
    assert s["bumpy"].source_bsdf["type"] == "bumpmap" and s["blend"].source_bsdf["type"] == "blendbsdf"
    assert s["textured_ball"].source_bsdf is None
    assert [(r["shape"], r["replacement"]) for r in rec.meta["replaced_bsdfs"]] == [("textured_ball", "diffuse")]
    notes = rec.meta.get("approximated", []) + rec.meta.get("material_notes", [])
    noted = {(a["shape"], a["note"].split(":")[0].split(" (")[0]) for a in notes}
    assert noted >= {("bumpy", "bumpmap dropped"), ("blend", "blendbsdf"),
                     ("numeric_metal", "conductor with numeric eta/k"),
                     ("checker", "procedural texture 'reflectance' replaced by its mean colour"),
                     ("textured_ball", "textured shape without UVs")}


def test_a_shape_of_zero_area_is_left_out_and_listed(tmp_path: Path) -> None:
    """Public scenes carry leftovers whose every triangle is a sliver; Mitsuba renders nothing of them."""
    (tmp_path / "sliver.obj").write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 2 3 4\n")
    extra = '<shape type="obj" id="Mesh432"><string name="filename" value="sliver.obj"/></shape>'
    path = _write(tmp_path, extra)
    rec = load_xml_house(str(path))
    validate_record(rec, str(path))  # the house is usable
    assert "Mesh432" not in {s.name for s in rec.shapes}
    assert rec.meta["dropped_shapes"] == [{"shape": "Mesh432", "reason": "all 2 faces have zero area"}]
