"""Bad scene inputs fail with one-line SceneErrors that name the file and the mesh."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from svlight.scenes.meshfile import write_mesh_house
from svlight.scenes.procedural import ProceduralParams
from svlight.scenes.record import SceneError, SceneRecord, Shape
from svlight.scenes.sources import list_houses, load_house
from svlight.scenes.validate import validate_record
from svlight.scenes.procedural.walls import box_mesh, rectangle


def _room(scale: float = 1.0, light: bool = True) -> list[Shape]:
    v, f = box_mesh((0, 0, 0), (4 * scale, 2.5 * scale, 3 * scale))
    shapes = [Shape("room0_shell", "wall", v, f, (0.6, 0.6, 0.6))]
    if light:
        lv, lf = rectangle((1.5 * scale, 2.49 * scale, 1 * scale), (0.5 * scale, 0, 0), (0, 0, 0.5 * scale))
        shapes.append(Shape("room0_light_0", "light", lv, lf, emission=(0.05, 0.05, 0.05)))
    return shapes


def _load_via_sources(tmp_path: Path, shapes: list[Shape], name: str = "bad_house") -> SceneRecord:
    write_mesh_house(SceneRecord(name, "mesh", shapes), str(tmp_path / f"{name}.glb"))
    cfg = SimpleNamespace(source="mesh", n_houses=0, seed=0, paths=[str(tmp_path)], procedural=ProceduralParams())
    (ref,) = list_houses(cfg)
    return load_house(ref, cfg)


def _check(err: pytest.ExceptionInfo, filename: str, *fragments: str) -> None:
    message = str(err.value)
    assert "\n" not in message, message
    assert message.split(":")[0].endswith(filename), message
    for fragment in fragments:
        assert fragment in message, message


def test_a_good_house_passes(tmp_path: Path) -> None:
    _load_via_sources(tmp_path, _room())


def test_nan_vertex(tmp_path: Path) -> None:
    shapes = _room()
    shapes[0].vertices = shapes[0].vertices.copy()
    shapes[0].vertices[3, 1] = np.nan
    with pytest.raises(SceneError) as err:
        _load_via_sources(tmp_path, shapes)
    _check(err, "bad_house.toml", "mesh 'room0_shell'", "NaN/Inf")


def test_zero_area_mesh(tmp_path: Path) -> None:
    flat = np.array([[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3]], np.float32)  # collinear
    shapes = [*_room(), Shape("sliver", "other", flat, np.array([[0, 1, 2], [1, 2, 3]], np.int32))]
    with pytest.raises(SceneError) as err:
        _load_via_sources(tmp_path, shapes)
    _check(err, "bad_house.toml", "mesh 'sliver'", "degenerate", "zero area")


def test_no_emitter_no_window(tmp_path: Path) -> None:
    with pytest.raises(SceneError) as err:
        _load_via_sources(tmp_path, _room(light=False))
    _check(err, "bad_house.toml", "no emitter, no window")


def test_centimetre_house_without_unit_is_guessed_and_an_absurd_one_refused(tmp_path: Path) -> None:
    record = _load_via_sources(tmp_path / "cm", _room(scale=100.0))  # svlight.scenes.units
    lo, hi = record.bbox()
    np.testing.assert_allclose(np.asarray(hi) - np.asarray(lo), [4.0, 2.5, 3.0], rtol=1e-5)
    assert record.meta["unit_guessed"] and record.meta["unit"] == pytest.approx(0.01)
    with pytest.raises(SceneError) as err:
        _load_via_sources(tmp_path / "huge", _room(scale=1e8))  # no power of ten makes it a house
    _check(err, "bad_house.toml", "largest extent is 4e+08 m", "looks like centimetres/millimetres",
           "set unit in the sidecar")


def test_missing_sidecar_and_missing_mesh(tmp_path: Path) -> None:
    cfg = SimpleNamespace(source="mesh", n_houses=0, seed=0, paths=[str(tmp_path / "nowhere.toml")],
                          procedural=ProceduralParams())
    (ref,) = list_houses(cfg)
    assert ref.digest == f"missing:{tmp_path / 'nowhere.toml'}"
    with pytest.raises(SceneError) as err:
        load_house(ref, cfg)
    _check(err, "nowhere.toml", "file not found")

    (tmp_path / "lonely.toml").write_text('mesh = "lonely.glb"\n')
    cfg.paths = [str(tmp_path / "lonely.toml")]
    (ref,) = list_houses(cfg)
    with pytest.raises(SceneError) as err:
        load_house(ref, cfg)
    _check(err, "lonely.glb", "file not found")


@pytest.mark.parametrize("ext, data", [("glb", b"\x00garbage" * 40), ("obj", b"hello\nnot an obj\n"),
                                       ("ply", b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n1 2\n")])
def test_corrupt_mesh_bytes(tmp_path: Path, ext: str, data: bytes) -> None:
    (tmp_path / f"broken.{ext}").write_bytes(data)
    (tmp_path / "broken.toml").write_text(f'mesh = "broken.{ext}"\n')
    cfg = SimpleNamespace(source="mesh", n_houses=0, seed=0, paths=[str(tmp_path)], procedural=ProceduralParams())
    (ref,) = list_houses(cfg)
    with pytest.raises(SceneError) as err:
        load_house(ref, cfg)
    _check(err, f"broken.{ext}", "corrupt mesh")


def _record(shapes, environment=None) -> SceneRecord:
    return SceneRecord("h", "procedural", shapes, environment=environment)


@pytest.mark.parametrize(
    "mutate, fragment",
    [
        (lambda s: s.clear(), "empty scene"),
        (lambda s: setattr(s[0], "faces", np.zeros((0, 3), np.int32)), "mesh 'room0_shell' has no faces"),
        (lambda s: setattr(s[0], "faces", s[0].faces + 20), "mesh 'room0_shell' has face indices out of range"),
        (lambda s: setattr(s[1], "name", "room0_shell"), "appears twice"),
        (lambda s: setattr(s[0], "label", "sofa"), "unknown label 'sofa'"),
        (lambda s: setattr(s[0], "reflectance", (1.5, 0.2, 0.2)), "outside [0, 1]"),
        (lambda s: setattr(s[1], "emission", (-1.0, 0.0, 0.0)), "invalid emission"),
    ],
)
def test_record_level_checks(mutate, fragment: str) -> None:
    shapes = _room()
    mutate(shapes)
    with pytest.raises(SceneError) as err:
        validate_record(_record(shapes), "houses/h.glb")
    assert str(err.value).startswith("houses/h.glb: ") and fragment in str(err.value)


def test_too_large_too_small_and_environment_only() -> None:
    flat = [Shape("plaza_floor", "floor", *rectangle((0, 0, 0), (0, 0, 800), (600, 0, 0)), emission=(1, 1, 1))]
    with pytest.raises(SceneError, match="largest extent is 800 m: looks like centimetres"):
        validate_record(_record(flat), "plaza.glb")
    with pytest.raises(SceneError, match="too small for a house"):
        validate_record(_record(_room(scale=0.01)), "tiny.obj")
    # An environment emitter is light enough on its own.
    validate_record(_record(_room(light=False), {"type": "constant", "params": {}}), "env.xml")
