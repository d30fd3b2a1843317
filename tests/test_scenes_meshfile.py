"""Mesh-file houses: write/load round trips, sidecar conversions, scene-graph transforms."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from svlight.scenes.meshfile import load_mesh_house, read_sidecar, write_mesh_house
from svlight.scenes.procedural import ProceduralParams, generate_house
from svlight.scenes.record import SceneError, SceneRecord, Shape, Viewpoint
from svlight.scenes.procedural.walls import box_mesh, face_normals


@pytest.fixture(scope="module")
def house() -> SceneRecord:
    record = generate_house("rt_house", 5, ProceduralParams(n_rooms=2, lamp_probability=1.0))
    record.viewpoints.append(Viewpoint((1.0, 1.5, 1.0), (2.0, 1.4, 2.5), (0.0, 1.0, 0.0), 55.0))
    return record


def _assert_same(a: SceneRecord, b: SceneRecord, atol: float = 1e-6) -> None:
    assert b.house_id == a.house_id
    assert [s.name for s in b.shapes] == [s.name for s in a.shapes]
    for x, y in zip(a.shapes, b.shapes):
        assert (y.label, y.room) == (x.label, x.room), x.name
        np.testing.assert_allclose(y.vertices, x.vertices, atol=atol, err_msg=x.name)
        np.testing.assert_array_equal(y.faces, x.faces, err_msg=x.name)
        np.testing.assert_allclose(y.reflectance, x.reflectance, atol=1e-6, err_msg=x.name)
        np.testing.assert_allclose(y.emission, x.emission, rtol=1e-9, err_msg=x.name)
    assert [r.name for r in b.rooms] == [r.name for r in a.rooms]
    for r, q in zip(a.rooms, b.rooms):
        np.testing.assert_allclose(q.bbox_min, r.bbox_min, atol=atol)
        np.testing.assert_allclose(q.bbox_max, r.bbox_max, atol=atol)
    assert len(b.viewpoints) == len(a.viewpoints)
    for v, w in zip(a.viewpoints, b.viewpoints):
        np.testing.assert_allclose(w.origin, v.origin, atol=atol)
        np.testing.assert_allclose(w.target, v.target, atol=atol)
        np.testing.assert_allclose(w.up, v.up, atol=1e-9)
        assert w.fov_deg == pytest.approx(v.fov_deg)


@pytest.mark.parametrize("ext", ["glb", "obj"])
def test_round_trip_keeps_shapes_names_labels_emission_reflectance(house, tmp_path: Path, ext: str) -> None:
    sidecar = write_mesh_house(house, str(tmp_path / f"rt_house.{ext}"))
    assert Path(sidecar) == tmp_path / "rt_house.toml"
    loaded = load_mesh_house(sidecar)
    assert loaded.source == "mesh"
    _assert_same(house, loaded)
    assert sum(s.is_window for s in loaded.shapes) == sum(s.is_window for s in house.shapes) > 0
    assert sum(s.is_emitter for s in loaded.shapes) == sum(s.is_emitter for s in house.shapes) > 0


def test_writer_refuses_formats_without_named_geometries(house, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="can only write"):
        write_mesh_house(house, str(tmp_path / "h.ply"))


def _file_frame(record: SceneRecord, unit: float) -> SceneRecord:
    """The record as a z-up file in ``unit`` metres would store it: world (x, y, z) -> file (x, -z, y) / unit."""

    def conv(p):
        p = np.asarray(p, np.float64).reshape(-1, 3)
        return np.stack([p[:, 0], -p[:, 2], p[:, 1]], axis=1) / unit

    shapes = [
        Shape(s.name, s.label, conv(s.vertices).astype(np.float32), s.faces, s.reflectance, s.emission, s.room)
        for s in record.shapes
    ]
    rooms = []
    for r in record.rooms:
        c = conv([r.bbox_min, r.bbox_max])
        rooms.append(type(r)(r.index, r.name, tuple(c.min(0)), tuple(c.max(0))))
    vps = [Viewpoint(tuple(conv(v.origin)[0]), tuple(conv(v.target)[0]), tuple(conv(v.up)[0] * unit), v.fov_deg)
           for v in record.viewpoints]
    return SceneRecord(record.house_id, record.source, shapes, rooms, vps)


def test_z_up_centimetre_sidecar_converts_to_y_up_metres(house, tmp_path: Path) -> None:
    sidecar = Path(write_mesh_house(_file_frame(house, 0.01), str(tmp_path / "zup.glb")))
    text = sidecar.read_text().replace('up = "y"', 'up = "z"').replace("unit = 1.0", "unit = 0.01")
    sidecar.write_text(text)
    loaded = load_mesh_house(str(sidecar))
    _assert_same(house, loaded, atol=2e-5)
    floor = next(s for s in loaded.shapes if s.label == "floor")
    np.testing.assert_allclose(face_normals(floor.vertices, floor.faces)[0], [0, 1, 0], atol=1e-6)
    assert loaded.meta["up"] == "z" and loaded.meta["unit"] == 0.01


def test_scene_graph_transforms_instances_and_material_colours(tmp_path: Path) -> None:
    box = trimesh.Trimesh(*box_mesh((0, 0, 0), (1, 1, 1)), process=False)
    box.visual = trimesh.visual.TextureVisuals(
        material=trimesh.visual.material.PBRMaterial(name="oak", baseColorFactor=[0.2, 0.4, 0.6, 1.0])
    )
    scene = trimesh.Scene()
    move = trimesh.transformations.translation_matrix([3.0, 0.0, 1.0])
    turn = trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0])
    scene.add_geometry(box, geom_name="box", node_name="crate_a", transform=move)
    scene.add_geometry(box, geom_name="box", node_name="crate_b", transform=move @ turn)
    plain = trimesh.Trimesh(*box_mesh((-2, 0, -2), (6, 3, 6)), process=False)
    scene.add_geometry(plain, geom_name="shell", node_name="CeilingLight")
    (tmp_path / "graph.glb").write_bytes(scene.export(file_type="glb"))
    (tmp_path / "graph.toml").write_text(
        'mesh = "graph.glb"\ndefault_reflectance = [0.3, 0.3, 0.3]\n'
        '[[emitters]]\nmatch = "*light*"\nradiance = 2.5\n'
        '[labels]\n"crate_*" = "furniture"\n'
    )
    rec = load_mesh_house(str(tmp_path / "graph.toml"))
    by_name = {s.name: s for s in rec.shapes}
    assert set(by_name) == {"crate_a", "crate_b", "CeilingLight"} and rec.house_id == "graph"
    np.testing.assert_allclose(by_name["crate_a"].vertices.min(0), [3, 0, 1], atol=1e-6)
    # +90° about +Y maps the unit box [0,1]^3 to x in [0,1], z in [-1,0], then the move.
    np.testing.assert_allclose(by_name["crate_b"].vertices.min(0), [3, 0, 0], atol=1e-6)
    np.testing.assert_allclose(by_name["crate_b"].vertices.max(0), [4, 1, 1], atol=1e-6)
    np.testing.assert_allclose(by_name["crate_a"].reflectance, [0.2, 0.4, 0.6], atol=1 / 255)
    assert by_name["crate_a"].label == "furniture"
    light = by_name["CeilingLight"]
    assert light.label == "light" and light.emission == (2.5, 2.5, 2.5) and light.reflectance == (0.3, 0.3, 0.3)


def test_single_mesh_ply_is_named_after_the_file(tmp_path: Path) -> None:
    room = trimesh.Trimesh(*box_mesh((0, 0, 0), (4, 2.5, 3)), process=False)
    room.export(tmp_path / "scan.ply")
    (tmp_path / "scan.toml").write_text(
        'house_id = "scan_1"\nmesh = "scan.ply"\n[[emitters]]\nmatch = "scan"\nradiance = [1.0, 0.9, 0.8]\n'
    )
    rec = load_mesh_house(str(tmp_path / "scan.toml"))
    assert [s.name for s in rec.shapes] == ["scan"] and rec.house_id == "scan_1"
    assert rec.shapes[0].emission == (1.0, 0.9, 0.8) and rec.shapes[0].label == "light"
    np.testing.assert_allclose(rec.shapes[0].vertices.max(0), [4, 2.5, 3], atol=1e-6)


@pytest.mark.parametrize(
    "text, message",
    [
        ('house_id = "x"\n', "no 'mesh' key"),
        ('mesh = "a.glb"\nup = "x"\n', "up = 'x'"),
        ('mesh = "a.glb"\nunit = -1\n', "unit = -1"),
        ('mesh = "a.glb"\n[labels]\n"*" = "sofa"\n', "unknown label"),
        ('mesh = "a.glb"\n[[emitters]]\nmatch = "*"\n', "malformed sidecar entry"),
        ("mesh = [unclosed\n", "invalid TOML"),
    ],
)
def test_bad_sidecars_raise_one_line_scene_errors(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad_sidecar.toml"
    path.write_text(text)
    with pytest.raises(SceneError) as err:
        read_sidecar(path)
    assert str(err.value).startswith(str(path)) and message in str(err.value) and "\n" not in str(err.value)
