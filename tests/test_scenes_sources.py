"""The ingest-facing API: listing houses (ids, digests) and loading them; the committed smoke house."""

from __future__ import annotations

import shutil
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from svlight.scenes.meshfile import write_mesh_house
from svlight.scenes.procedural import ProceduralParams, generate_house
from svlight.scenes.record import SceneError
from svlight.scenes.smoke_house import make_two_room_house
from svlight.scenes.sources import HouseRef, house_seed, list_houses, load_house, procedural_params

DATA = Path(__file__).parent / "data"


def _cfg(**kw) -> SimpleNamespace:
    base = dict(source="procedural", n_houses=3, seed=7, paths=[], procedural=ProceduralParams(max_rooms=2))
    return SimpleNamespace(**{**base, **kw})


def test_procedural_listing_is_stable_and_content_keyed() -> None:
    refs = list_houses(_cfg())
    assert [r.house_id for r in refs] == ["proc0007-00000", "proc0007-00001", "proc0007-00002"]
    assert refs == list_houses(_cfg())
    assert all(r.source == "procedural" and r.location == f"seed={house_seed(7, i)}" for i, r in enumerate(refs))
    assert len({r.location for r in refs}) == 3 and len({r.digest for r in refs}) == 3
    assert list_houses(_cfg(seed=8))[0].digest != refs[0].digest
    changed = list_houses(_cfg(procedural=ProceduralParams(max_rooms=3)))
    assert [r.location for r in changed] == [r.location for r in refs]  # same seeds ...
    assert all(a.digest != b.digest for a, b in zip(changed, refs))  # ... other content


def test_procedural_load_matches_the_generator_and_guards_params() -> None:
    cfg = _cfg(n_houses=1)
    (ref,) = list_houses(cfg)
    record = load_house(ref, cfg)
    fresh = generate_house(ref.house_id, house_seed(7, 0), ProceduralParams(max_rooms=2))
    assert record.house_id == "proc0007-00000"
    assert [s.name for s in record.shapes] == [s.name for s in fresh.shapes]
    assert all(np.array_equal(a.vertices, b.vertices) for a, b in zip(record.shapes, fresh.shapes))
    with pytest.raises(SceneError, match="proc0007-00000.*params differ"):
        load_house(ref, _cfg(procedural=ProceduralParams(max_rooms=3)))


def test_config_section_objects_and_mappings_become_params() -> None:
    section = SimpleNamespace(n_rooms=0, min_rooms=2, max_rooms=3, room_size=[3.5, 4.0], room_height=(2.6, 2.7),
                              furniture_per_room=[1, 1], window_probability=1.0, lamp_probability=0.0,
                              lights_per_room=[1, 1], light_base_radiance=0.1)
    params = procedural_params(section)
    assert params.n_rooms is None and params.room_size == (3.5, 4.0) and params.light_base_radiance == 0.1
    assert procedural_params({"n_rooms": 2, "max_rooms": 5}) == ProceduralParams(n_rooms=2, max_rooms=5)


def test_mesh_folder_scan_ids_digests_and_stale_files(tmp_path: Path) -> None:
    for i in (1, 0):
        record = generate_house(f"house_{i}", i, ProceduralParams(n_rooms=1))
        write_mesh_house(record, str(tmp_path / f"h{i}.glb"))
    (tmp_path / "notes.txt").write_text("ignored")
    cfg = _cfg(source="mesh", n_houses=0, paths=[str(tmp_path)])
    refs = list_houses(cfg)
    assert [r.house_id for r in refs] == ["house_0", "house_1"]
    assert [Path(r.location).name for r in refs] == ["h0.toml", "h1.toml"]
    assert len(list_houses(_cfg(source="mesh", max_files=1, paths=[str(tmp_path)]))) == 1
    assert len(list_houses(_cfg(source="mesh", n_houses=1, paths=[str(tmp_path)]))) == 2  # procedural count only
    assert load_house(refs[1], cfg).house_id == "house_1"
    # Editing the mesh changes the digest; a ref listed before the edit fails clearly.
    glb = tmp_path / "h1.glb"
    glb.write_bytes(glb.read_bytes() + b"\0\0\0\0")
    assert list_houses(cfg)[1].digest != refs[1].digest
    with pytest.raises(SceneError, match="h1.toml: changed since it was listed"):
        load_house(refs[1], cfg)
    # Two sidecars with one house_id are both listed: ingest fails each as its own unit.
    shutil.copy(tmp_path / "h0.toml", tmp_path / "h0_copy.toml")
    assert [r.house_id for r in list_houses(cfg)] == ["house_0", "house_0", "house_1"]


def test_missing_mesh_keeps_a_failing_unit(tmp_path: Path) -> None:
    write_mesh_house(generate_house("gone", 0, ProceduralParams(n_rooms=1)), str(tmp_path / "gone.glb"))
    (tmp_path / "gone.glb").unlink()
    cfg = _cfg(source="mesh", paths=[str(tmp_path / "gone.toml")])
    (ref,) = list_houses(cfg)
    assert ref == HouseRef("gone", "mesh", str(tmp_path / "gone.toml"), f"missing:{tmp_path / 'gone.glb'}")
    with pytest.raises(SceneError, match="gone.glb: file not found"):
        load_house(ref, cfg)


def test_xml_source_lists_and_loads(tmp_path: Path) -> None:
    pytest.importorskip("mitsuba")
    (tmp_path / "tiny_box.xml").write_text(
        '<scene version="3.0.0"><shape type="cube" id="room_shell"><transform name="to_world">'
        '<scale x="2" y="1.3" z="1.5"/></transform></shape>'
        '<shape type="rectangle" id="light"><transform name="to_world"><rotate x="1" angle="90"/>'
        '<scale value="0.2"/><translate y="1.2"/></transform><emitter type="area"><rgb name="radiance" value="3"/>'
        "</emitter></shape></scene>"
    )
    cfg = _cfg(source="mitsuba_xml", paths=[str(tmp_path)])
    (ref,) = list_houses(cfg)
    assert ref.house_id == "tiny_box" and len(ref.digest) == 64
    record = load_house(ref, cfg)
    assert [s.name for s in record.shapes] == ["room_shell", "light"] and record.shapes[1].is_emitter


def test_committed_smoke_house_loads_validates_and_matches_the_generator() -> None:
    cfg = _cfg(source="mesh", n_houses=1, paths=[str(DATA / "two_room_house.toml")])
    (ref,) = list_houses(cfg)
    assert ref.house_id == "two_room_house"
    assert (DATA / "two_room_house.glb").stat().st_size < 300_000
    loaded = load_house(ref, cfg)
    fresh = make_two_room_house()
    assert len(fresh.rooms) == len(loaded.rooms) == 2
    assert [s.name for s in loaded.shapes] == [s.name for s in fresh.shapes]
    for a, b in zip(fresh.shapes, loaded.shapes):
        assert (a.label, a.room) == (b.label, b.room), a.name
        np.testing.assert_allclose(b.vertices, a.vertices, atol=1e-5, err_msg=a.name)
        np.testing.assert_array_equal(b.faces, a.faces)
        np.testing.assert_allclose(b.emission, a.emission, rtol=1e-6)
        np.testing.assert_allclose(b.reflectance, a.reflectance, atol=1e-6)
    names = [s.name for s in loaded.shapes]
    assert any(s.is_window for s in loaded.shapes)
    for room in (0, 1):
        assert sum(n.startswith(f"room{room}_light_") for n in names) == 1
        assert any(n.startswith(f"room{room}_table_") for n in names)


def test_folder_per_scene_layouts_get_folder_ids_and_sidecar_meshes_are_not_listed_twice(tmp_path: Path) -> None:
    from mesh_fixtures import write_obj_room

    for folder in ("kitchen", "bedroom"):
        write_obj_room(tmp_path / folder, name="model")  # <dir>/model.obj, no sidecar
    write_obj_room(tmp_path, name="loft")  # a bare OBJ at the top level
    (tmp_path / "loft.svlight.toml").write_text("unit = 1.0\n")  # an XML override file: not a sidecar
    write_mesh_house(generate_house("attic_house", 3, ProceduralParams(n_rooms=1)), str(tmp_path / "attic" / "a.glb"))
    refs = list_houses(_cfg(source="mesh", paths=[str(tmp_path)]))
    assert sorted((r.house_id, Path(r.location).name) for r in refs) == [
        ("attic_house", "a.toml"), ("bedroom", "model.obj"), ("kitchen", "model.obj"), ("loft", "loft.obj")]
    kitchen = next(r for r in refs if r.house_id == "kitchen")
    record = load_house(kitchen, _cfg(source="mesh", paths=[str(tmp_path)]))
    assert record.house_id == "kitchen" and record.textures
    # The texture is part of the content digest.
    png = tmp_path / "kitchen" / "textures" / "oak floor.png"
    png.write_bytes(png.read_bytes() + b"\0")
    assert next(r for r in list_houses(_cfg(source="mesh", paths=[str(tmp_path)]))
                if r.house_id == "kitchen").digest != kitchen.digest


@pytest.mark.parametrize("source", ["mesh", "mitsuba_xml"])
def test_a_folder_without_houses_or_no_paths_is_a_config_error_naming_it(tmp_path: Path, source: str) -> None:
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "readme.txt").write_text("no scenes here")
    with pytest.raises(SceneError, match=f"scenes.paths: folder {tmp_path / 'empty'} holds no"):
        list_houses(_cfg(source=source, paths=[str(tmp_path / "empty")]))
    with pytest.raises(SceneError, match="scenes.paths is empty"):
        list_houses(_cfg(source=source, paths=[]))
    with pytest.raises(SceneError, match=f"scenes.paths: {tmp_path / 'typo'} does not exist"):
        list_houses(_cfg(source=source, paths=[str(tmp_path / "typo")]))


def test_sidecar_paths_outside_the_scene_folder_are_refused_unless_allowed(tmp_path: Path) -> None:
    from mesh_fixtures import write_obj_room

    secret = tmp_path / "secret"
    secret.mkdir()
    (secret / "passwd.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene = tmp_path / "scene"
    scene.mkdir()
    (scene / "evil.toml").write_text(f'mesh = "{secret / "passwd.obj"}"\n')
    cfg = _cfg(source="mesh", paths=[str(scene / "evil.toml")])
    (ref,) = list_houses(cfg)
    with pytest.raises(SceneError, match=r"evil\.toml: '.*passwd\.obj' is outside the scene folder .*: "
                                         r"refused \(set scenes\.allow_outside_files = true"):
        load_house(ref, cfg)
    # The outside file is not read into the digest either.
    before = ref.digest
    (secret / "passwd.obj").write_text("v 0 0 0\nv 2 0 0\nv 0 2 0\nf 1 2 3\n")
    assert list_houses(cfg)[0].digest == before
    allowed = _cfg(source="mesh", paths=[str(scene / "evil.toml")], allow_outside_files=True)
    (ref,) = list_houses(allowed)
    with pytest.raises(SceneError, match="no light"):  # read this time: it fails on its content
        load_house(ref, allowed)
    # An MTL reached through ../ is refused the same way.
    obj = write_obj_room(tmp_path / "room2", name="model")
    obj.write_text(obj.read_text().replace("mtllib model.mtl", "mtllib ../room2_shared.mtl"))
    (tmp_path / "room2_shared.mtl").write_text((tmp_path / "room2" / "model.mtl").read_text())
    cfg = _cfg(source="mesh", paths=[str(obj)])
    with pytest.raises(SceneError, match=r"room2_shared\.mtl' is outside the scene folder"):
        load_house(list_houses(cfg)[0], cfg)
