"""XML reduction and the override file: defaults, includes, files outside the folder, house ids, per-unit duplicates."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba")

from svlight.scenes.mitsuba_xml import load_xml_house, referenced_files, xml_house_id  # noqa: E402
from svlight.scenes.record import SceneError  # noqa: E402
from svlight.scenes.sources import list_houses, load_house  # noqa: E402
from svlight.scenes.validate import validate_record  # noqa: E402

BOX = """<scene version="3.0.0">
  <default name="size" value="2"/>
  BODY
  <shape type="cube" id="room_walls">
    <boolean name="flip_normals" value="true"/>
    <transform name="to_world"><scale value="$size"/><translate y="$size"/></transform>
  </shape>
  <shape type="rectangle" id="Mesh042">
    <transform name="to_world"><rotate x="1" angle="90"/><scale value="0.3"/><translate y="3.9"/></transform>
    <emitter type="area"><rgb name="radiance" value="4"/></emitter>
  </shape>
</scene>
"""


def _write(folder: Path, body: str = "", name: str = "scene.xml", overrides: str | None = None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(BOX.replace("BODY", body))
    if overrides is not None:
        (folder / (path.stem + ".svlight.toml")).write_text(overrides)
    return path


def _error(path: Path, **kw) -> str:
    with pytest.raises(SceneError) as err:
        load_xml_house(str(path), **kw)
    message = str(err.value)
    assert "\n" not in message
    return message


def test_defaults_settings_and_sensors_are_reduced(tmp_path: Path) -> None:
    body = ('<integrator type="no_such_integrator"/><sampler type="no_such_sampler"/>'
            '<sensor type="radiancemeter"/>'
            '<sensor type="thinlens"><float name="aperture_radius" value="$aperture"/><float name="fov" value="50"/>'
            '<film type="hdrfilm"><boolean name="high_quality_edges" value="true"/>'
            '<integer name="width" value="80"/><integer name="height" value="40"/></film></sensor>')
    rec = load_xml_house(str(_write(tmp_path, body.replace("$aperture", "0.1"))))
    assert rec.meta["ignored_settings"] == ["integrator no_such_integrator", "sampler no_such_sampler",
                                            "sensor radiancemeter (not a perspective camera)"]
    assert len(rec.viewpoints) == 1 and rec.viewpoints[0].fov_deg == pytest.approx(50.0)
    walls = rec.shapes[0]
    assert walls.vertices.max(axis=0)[1] == pytest.approx(4.0)  # $size substituted
    # flip_normals on a closed cube: the record's winding faces inwards, as Mitsuba shades it.
    centroids = walls.vertices[walls.faces].mean(axis=1) - [0.0, 2.0, 0.0]
    v = walls.vertices.astype(np.float64)[walls.faces]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    assert np.all(np.einsum("ij,ij->i", n, centroids) < 0)
    assert np.all(np.einsum("ij,ij->i", walls.normals[walls.faces[:, 0]], centroids) < 0)
    # An unknown parameter is named.
    assert "parameter $aperture has no <default name='aperture'>" in _error(_write(tmp_path / "b", body))


def test_includes_inside_are_spliced_and_files_outside_refused(tmp_path: Path) -> None:
    scene_dir = tmp_path / "house"
    (scene_dir / "parts").mkdir(parents=True)
    (scene_dir / "parts" / "table.xml").write_text(
        '<scene version="3.0.0"><shape type="cube" id="table"><transform name="to_world">'
        '<scale value="0.4"/><translate y="0.4"/></transform></shape></scene>')
    (tmp_path / "shared.xml").write_text('<scene version="3.0.0"><shape type="cube" id="chair"/></scene>')
    rec = load_xml_house(str(_write(scene_dir, '<include filename="parts/table.xml"/>')))
    assert [s.name for s in rec.shapes] == ["table", "room_walls", "Mesh042"]
    assert rec.shapes[0].label == "furniture"
    outside = _write(tmp_path / "other", '<include filename="../shared.xml"/>')
    message = _error(outside)
    assert message.startswith(str(outside)) and "file '../shared.xml' is outside the scene's folder" in message
    assert "scenes.allow_outside_files" in message
    assert [s.name for s in load_xml_house(str(outside), allow_outside=True).shapes][0] == "chair"
    mesh_out = _write(tmp_path / "third", f'<shape type="obj"><string name="filename" value="{tmp_path}/x.obj"/>'
                                          '</shape>')
    assert "is outside the scene's folder" in _error(mesh_out)
    # <path> folders are searched first, as Mitsuba's file resolver does; one outside is refused too.
    (scene_dir / "assets").mkdir()
    (scene_dir / "assets" / "shelf.obj").write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 3\n")
    searched = _write(scene_dir, '<path value="assets"/><shape type="obj"><string name="filename" value="shelf.obj"/>'
                                 '</shape>', name="searched.xml")
    assert "shelf" in [s.name for s in load_xml_house(str(searched)).shapes]
    assert "search path '../..' is outside" in _error(_write(tmp_path / "p", '<path value="../.."/>'))
    # The digest covers included files.
    assert scene_dir.joinpath("parts", "table.xml").resolve() in referenced_files(scene_dir / "scene.xml")


def test_override_file_sets_id_unit_up_labels_windows_emitters(tmp_path: Path) -> None:
    overrides = """
house_id = "loft"
unit = 0.5
up = "z"
windows = ["room_*"]
[labels]
"Mesh0*" = "furniture"
[emitters]
Mesh042 = [7.0, 7.0, 7.0]
"""
    path = _write(tmp_path / "loft_src", overrides=overrides)
    assert xml_house_id(path) == "loft"
    assert path.with_name("scene.svlight.toml") in referenced_files(path)
    rec = load_xml_house(str(path))
    s = {x.name: x for x in rec.shapes}
    assert rec.house_id == "loft" and rec.meta["up"] == "z" and rec.meta["unit"] == 0.5
    assert s["room_walls"].label == "window" and s["Mesh042"].label == "furniture"
    assert s["Mesh042"].emission == (7.0, 7.0, 7.0)
    # Z-up turned to Y-up and scaled: the file's y in [0, 4] becomes -z in [-2, 0].
    lo, hi = rec.bbox()
    np.testing.assert_allclose([lo[2], hi[2]], [-2.0, 0.0], atol=1e-5)
    bad = _write(tmp_path / "bad", overrides='unti = 0.01\n')
    assert "scene.svlight.toml: unknown key 'unti'" in _error(bad)
    bad_label = _write(tmp_path / "bad2", overrides='[labels]\nx = "sofa"\n')
    assert "labels.x = 'sofa' is not one of" in _error(bad_label)


def test_centimetre_scene_names_the_override_file(tmp_path: Path) -> None:
    path = _write(tmp_path / "cm", '<default name="unused" value="1"/>').with_name("scene.xml")
    path.write_text(path.read_text().replace('value="2"', 'value="200"'))
    with pytest.raises(SceneError, match="set unit in scene.svlight.toml beside the XML"):
        validate_record(load_xml_house(str(path)), str(path))
    (tmp_path / "cm" / "scene.svlight.toml").write_text("unit = 0.01\n")
    validate_record(load_xml_house(str(path)), str(path))


def test_scene_xml_folders_get_unique_ids_and_a_duplicate_fails_its_own_unit(tmp_path: Path) -> None:
    from svlight.stages import ingest

    a = _write(tmp_path / "kitchen")
    b = _write(tmp_path / "bedroom")
    c = _write(tmp_path / "more", name="kitchen.xml")  # claims 'kitchen' too
    cfg = SimpleNamespace(source="mitsuba_xml", paths=[str(a), str(b), str(c)], max_files=0)
    refs = list_houses(cfg)
    assert sorted(r.house_id for r in refs) == ["bedroom", "kitchen", "kitchen"]
    assert load_house(next(r for r in refs if r.house_id == "bedroom"), cfg).house_id == "bedroom"
    units = list(ingest.plan(SimpleNamespace(config=SimpleNamespace(scenes=cfg))))
    assert sorted(u.unit_id for u in units) == sorted(["bedroom", f"kitchen@{a}", f"kitchen@{c}"])
    dup = next(u for u in units if u.unit_id == f"kitchen@{c}")
    with pytest.raises(SceneError, match="house id 'kitchen' is used by more than one source file"):
        ingest.run(SimpleNamespace(params=dup.params, config=SimpleNamespace(scenes=cfg)))


def test_mitsuba_06_files_are_upgraded_as_mitsuba_3_reads_them(tmp_path: Path) -> None:
    old = """<scene version="0.5.0">
  <sensor type="perspective"><float name="fov" value="45"/><string name="fovAxis" value="x"/>
    <transform name="toWorld"><lookat origin="0, 1, 3" target="0, 1, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm"><boolean name="highQualityEdges" value="true"/></film></sensor>
  <shape type="cube" id="walls"><boolean name="flipNormals" value="true"/>
    <transform name="toWorld"><scale value="2"/><translate y="2"/></transform>
    <bsdf type="roughplastic"><spectrum name="diffuseReflectance" value="0.7"/>
      <spectrum name="specularReflectance" value="0.2, 0.3, 0.4"/><string name="distribution" value="as"/></bsdf>
  </shape>
  <shape type="sphere" id="lamp"><point name="center" x="0" y="3" z="0"/><float name="radius" value="0.1"/>
    <emitter type="area"><spectrum name="radiance" value="5"/></emitter></shape>
</scene>"""
    path = tmp_path / "old.xml"
    path.write_text(old)
    rec = load_xml_house(str(path))
    np.testing.assert_allclose(rec.viewpoints[0].origin, [0, 1, 3], atol=1e-6)  # toWorld read as to_world
    walls = rec.shapes[0]
    assert walls.material.kind == "plastic" and walls.material.base_color == pytest.approx((0.7, 0.7, 0.7))
    assert walls.material.distribution == "ggx" and rec.shapes[1].emission == pytest.approx((5.0, 5.0, 5.0))
    assert "microfacet distribution 'as' replaced by ggx" in rec.meta["upgraded"]


def test_a_ref_to_a_nested_bsdf_finds_it(tmp_path: Path) -> None:
    body = ('<bsdf type="twosided"><bsdf type="diffuse" id="white_paint">'
            '<rgb name="reflectance" value="0.73, 0.71, 0.68"/></bsdf></bsdf>'
            '<shape type="rectangle" id="panel"><ref id="white_paint"/></shape>')
    rec = load_xml_house(str(_write(tmp_path, body)))
    panel = next(s for s in rec.shapes if s.name == "panel")
    assert panel.material.base_color == pytest.approx((0.73, 0.71, 0.68))
    assert not panel.material.two_sided  # the ref names the inner, one-sided BSDF


def test_bsdf_plugins_mitsuba_lacks_become_the_nearest_it_has(tmp_path: Path) -> None:
    body = """
  <shape type="rectangle" id="mixed"><bsdf type="mixturebsdf"><string name="weights" value="0.3, 0.7"/>
    <bsdf type="diffuse"/><bsdf type="roughconductor"><string name="material" value="Al"/></bsdf></bsdf></shape>
  <shape type="rectangle" id="acrylic"><bsdf type="roughdielectricGGX"><float name="alpha_u" value="0.09"/>
    <float name="alpha_v" value="0.09"/><integer name="scattering_order_max" value="20"/>
    <string name="int_ior" value="acrylic glass"/></bsdf></shape>
  <shape type="rectangle" id="velvet"><bsdf type="velvetbsdf"><rgb name="diffuse_reflectance" value="0.4, 0.1, 0.1"/>
    <float name="sheen" value="0.5"/></bsdf></shape>
"""
    rec = load_xml_house(str(_write(tmp_path, body)))
    m = {s.name: s.material for s in rec.shapes}
    assert m["mixed"].kind == "conductor" and m["mixed"].conductor == "Al"  # the heavier component
    assert m["acrylic"].kind == "dielectric" and m["acrylic"].roughness == pytest.approx(0.3)
    assert m["acrylic"].ior == pytest.approx(1.49, abs=0.01)  # Mitsuba's "acrylic glass"
    assert m["velvet"].kind == "diffuse" and m["velvet"].base_color == pytest.approx((0.4, 0.1, 0.1))
    assert {"unknown BSDF 'mixturebsdf' replaced by 'roughconductor'",
            "unknown BSDF 'roughdielectricGGX' replaced by 'roughdielectric'",
            "unknown BSDF 'velvetbsdf' replaced by 'diffuse'"} <= set(rec.meta["upgraded"])
