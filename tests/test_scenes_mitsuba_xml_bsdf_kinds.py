"""Each BSDF kind an XML scene may use renders as Mitsuba renders the file (issue 18, item 3).

For every kind a tiny scene (``xml_scenes.write_kind_scene``: the BSDF on a cube, a panel and a
panel seen from its back, in a lit room with a sky) is ingested and rendered by svlight from the
file's camera, and rendered by ``mi.load_file`` twice with other seeds. Must hold: mean and
median pixel ratio within 2 %, per-pixel relative RMSE within 1.2x that of the two Mitsuba
renders (the noise). A plugin without such a test is refused, rendered from svlight's own
material and listed (``meta["replaced_bsdfs"]``); the guard itself fails on the translated
materials the source BSDFs replace.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba")

from render_scenes import use_render_variant  # noqa: E402
from xml_scenes import KIND_HEIGHT, KIND_WIDTH, sky_pixels, write_kind_scene  # noqa: E402

from svlight.lighting.value import Lighting, own_sky
from svlight.mitsuba.camera_render import render_camera  # noqa: E402
from svlight.mitsuba.envmap import environment_emitter_dict  # noqa: E402
from svlight.mitsuba.variant import is_jit_variant  # noqa: E402
from svlight.scenes.mitsuba_xml import load_xml_house  # noqa: E402
from svlight.scenes.mitsuba_xml.plugin_description import DESCRIBED_BSDFS, plugin_types  # noqa: E402

SPP = 256
MEAN_TOL = 0.02
NOISE_FACTOR = 1.2
_COLOUR = '<texture type="bitmap" name="{name}"><string name="filename" value="colour.png"/>{extra}</texture>'
_GREY = '<texture type="bitmap" name="{name}"><string name="filename" value="grey.png"/>{extra}</texture>'

KINDS = {
    "diffuse": '<bsdf type="diffuse" id="under_test"><rgb name="reflectance" value="0.6, 0.4, 0.2"/></bsdf>',
    "diffuse_spectrum": ('<bsdf type="twosided" id="under_test"><bsdf type="diffuse">'
                         '<spectrum name="reflectance" value="400:0.1, 500:0.4, 600:0.7, 700:0.6"/></bsdf></bsdf>'),
    "roughplastic": ('<bsdf type="roughplastic" id="under_test"><float name="alpha" value="0.15"/>'
                     '<string name="distribution" value="ggx"/><rgb name="diffuse_reflectance" value="0.5, 0.3, 0.2"/>'
                     '<float name="int_ior" value="1.5"/><boolean name="nonlinear" value="true"/></bsdf>'),
    "plastic": ('<bsdf type="plastic" id="under_test"><rgb name="diffuse_reflectance" value="0.2, 0.3, 0.5"/>'
                '<float name="int_ior" value="1.6"/></bsdf>'),
    "conductor_named": '<bsdf type="conductor" id="under_test"><string name="material" value="Au"/></bsdf>',
    "conductor_eta_k": ('<bsdf type="conductor" id="under_test"><rgb name="eta" value="0.2, 0.9, 1.1"/>'
                        '<rgb name="k" value="3.9, 2.4, 2.2"/></bsdf>'),
    "roughconductor": ('<bsdf type="roughconductor" id="under_test"><string name="material" value="Cu"/>'
                       '<float name="alpha_u" value="0.05"/><float name="alpha_v" value="0.3"/></bsdf>'),
    "dielectric": '<bsdf type="dielectric" id="under_test"><string name="int_ior" value="bk7"/></bsdf>',
    "roughdielectric": ('<bsdf type="roughdielectric" id="under_test"><float name="alpha" value="0.2"/>'
                        '<string name="distribution" value="beckmann"/></bsdf>'),
    "thindielectric": '<bsdf type="thindielectric" id="under_test"><float name="int_ior" value="1.52"/></bsdf>',
    "principled": ('<bsdf type="principled" id="under_test"><rgb name="base_color" value="0.7, 0.3, 0.2"/>'
                   '<float name="metallic" value="0.3"/><float name="roughness" value="0.35"/>'
                   '<float name="clearcoat" value="0.6"/><float name="sheen" value="0.4"/>'
                   '<float name="anisotropic" value="0.3"/></bsdf>'),
    "twosided": ('<bsdf type="twosided" id="under_test"><bsdf type="diffuse"><rgb name="reflectance" '
                 'value="0.8, 0.2, 0.1"/></bsdf><bsdf type="roughplastic"><rgb name="diffuse_reflectance" '
                 'value="0.1, 0.2, 0.8"/></bsdf></bsdf>'),
    "mask": ('<bsdf type="mask" id="under_test"><float name="opacity" value="0.4"/><bsdf type="twosided">'
             '<bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.7, 0.3"/></bsdf></bsdf></bsdf>'),
    "mask_textured": ('<bsdf type="mask" id="under_test">' + _GREY.format(name="opacity", extra="")
                      + '<bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.7, 0.3"/></bsdf></bsdf>'),
    "blendbsdf": ('<bsdf type="blendbsdf" id="under_test"><float name="weight" value="0.3"/>'
                  '<bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.6, 0.2"/></bsdf>'
                  '<bsdf type="roughconductor"><string name="material" value="Al"/><float name="alpha" value="0.1"/>'
                  '</bsdf></bsdf>'),
    "blendbsdf_textured": ('<bsdf type="blendbsdf" id="under_test">'
                           + _GREY.format(name="weight", extra='<boolean name="raw" value="true"/>')
                           + '<bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.3, 0.7"/></bsdf>'
                           '<bsdf type="conductor"/></bsdf>'),
    "diffuse_textured": ('<bsdf type="twosided" id="under_test"><bsdf type="diffuse">'
                         + _COLOUR.format(name="reflectance", extra='<string name="filter_type" value="nearest"/>'
                                          '<transform name="to_uv"><scale x="2" y="3"/><translate x="0.25"/>'
                                          '</transform>')
                         + '</bsdf></bsdf>'),
    "roughplastic_textured": ('<bsdf type="twosided" id="under_test"><bsdf type="roughplastic">'
                              + _COLOUR.format(name="diffuse_reflectance",
                                               extra='<transform name="to_uv"><scale value="2"/></transform>')
                              + _GREY.format(name="specular_reflectance", extra='<transform name="to_uv">'
                                             '<rotate z="1" angle="30"/></transform>')
                              + '<float name="alpha" value="0.2"/></bsdf></bsdf>'),
    "checkerboard": ('<bsdf type="diffuse" id="under_test"><texture type="checkerboard" name="reflectance">'
                     '<rgb name="color0" value="0.1, 0.2, 0.6"/><rgb name="color1" value="0.8, 0.7, 0.2"/>'
                     '<transform name="to_uv"><scale value="4"/></transform></texture></bsdf>'),
    "bumpmap": ('<bsdf type="bumpmap" id="under_test">' + _GREY.format(name="arbitrary", extra='<boolean name="raw" '
                'value="true"/>') + '<float name="scale" value="0.5"/><bsdf type="roughplastic">'
                '<rgb name="diffuse_reflectance" value="0.6, 0.5, 0.3"/></bsdf></bsdf>'),
    "normalmap": ('<bsdf type="normalmap" id="under_test">' + _COLOUR.format(name="normalmap", extra='<boolean '
                  'name="raw" value="true"/>') + '<bsdf type="diffuse"><rgb name="reflectance" value="0.6"/></bsdf>'
                  '</bsdf>'),
    "null": '<bsdf type="null" id="under_test"/>',
}
UNDER_TEST = ("block", "panel", "panel_away")


@pytest.fixture(scope="module", autouse=True)
def render_variant():
    use_render_variant()
    if not is_jit_variant():
        pytest.skip("renders need a JIT variant")


def _renders(path: Path, record) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    scene = mi.load_file(str(path), optimize=False)
    ref_a, ref_b = (np.asarray(mi.render(scene, spp=SPP, seed=s), np.float64)[..., :3] for s in (1, 2))
    vp = record.viewpoints[0]
    pose = {"origin": list(vp.origin), "target": list(vp.target), "up": list(vp.up), "fov_deg": vp.fov_deg}
    ours = render_camera(record, pose, width=KIND_WIDTH, height=KIND_HEIGHT, spp=SPP, seed=3, aov_spp=1,
                         lighting=Lighting(environment=own_sky(record)))["rgb"].astype(np.float64)
    return ours, ref_a, ref_b


def _figures(ours: np.ndarray, ref_a: np.ndarray, ref_b: np.ndarray) -> dict[str, float]:
    lum = lambda x: x.mean(axis=-1)  # noqa: E731
    # Pixels the two seeds agree on exactly (the sky, the lamp seen directly) say nothing of the BSDF.
    lit = (lum(ref_a) > 1e-3) & np.any(ref_a != ref_b, axis=-1)
    mean = ref_a.mean()
    return {"mean_ratio": float(ours.mean() / mean),
            "median_ratio": float(np.median(lum(ours)[lit] / lum(ref_a)[lit])),
            "error": float(np.sqrt(np.mean((ours - ref_a) ** 2)) / mean),
            "noise": float(np.sqrt(np.mean((ref_b - ref_a) ** 2)) / mean)}


def _within(f: dict[str, float]) -> bool:
    return (abs(f["mean_ratio"] - 1) < MEAN_TOL and abs(f["median_ratio"] - 1) < MEAN_TOL
            and f["error"] < NOISE_FACTOR * f["noise"])


def test_every_described_bsdf_plugin_has_a_fixture_here() -> None:
    covered = {t for xml in KINDS.values() for t in _types_in(xml)}
    assert set(DESCRIBED_BSDFS) <= covered, set(DESCRIBED_BSDFS) - covered


def _types_in(xml: str) -> set[str]:
    import re

    return set(re.findall(r'<bsdf type="(\w+)"', xml))


@pytest.mark.parametrize("kind", list(KINDS))
def test_kind_renders_as_mitsuba_renders_the_file(kind: str, tmp_path: Path) -> None:
    path = write_kind_scene(tmp_path, KINDS[kind])
    record = load_xml_house(str(path))
    shapes = {s.name: s for s in record.shapes}
    assert not record.meta.get("replaced_bsdfs"), record.meta.get("replaced_bsdfs")
    for name in UNDER_TEST:
        assert set(plugin_types(shapes[name].source_bsdf)) >= _types_in(KINDS[kind])
    f = _figures(*_renders(path, record))
    assert f["noise"] > 0
    assert _within(f), (kind, f)


@pytest.mark.parametrize("kind", ["roughplastic", "roughplastic_textured", "twosided", "blendbsdf", "bumpmap"])
def test_the_guard_fails_on_svlights_translated_material(kind: str, tmp_path: Path) -> None:
    """What rendered before the source BSDFs were kept (issue 18's table) does not pass the same check."""
    path = write_kind_scene(tmp_path, KINDS[kind])
    record = load_xml_house(str(path))
    for s in record.shapes:
        s.source_bsdf = None
    f = _figures(*_renders(path, record))
    assert not _within(f), (kind, f)


def test_a_plugin_without_fixture_is_replaced_and_listed(tmp_path: Path) -> None:
    bsdf = '<bsdf type="principledthin" id="under_test"><rgb name="base_color" value="0.5, 0.4, 0.3"/></bsdf>'
    record = load_xml_house(str(write_kind_scene(tmp_path, bsdf)))
    replaced = {r["shape"]: r for r in record.meta["replaced_bsdfs"]}
    assert set(replaced) == set(UNDER_TEST)
    assert replaced["block"]["reason"] == "bsdf plugin 'principledthin' has no fixture test"
    assert replaced["block"]["replacement"] == "principled"
    shapes = {s.name: s for s in record.shapes}
    assert shapes["block"].source_bsdf is None and shapes["floor"].source_bsdf == {
        "type": "diffuse", "reflectance": {"type": "rgb", "value": [0.5, 0.45, 0.4]}}


def test_envmap_with_its_own_to_world_and_scale_renders_as_mitsuba(tmp_path: Path) -> None:
    sky = ('<emitter type="envmap"><string name="filename" value="sky.exr"/><float name="scale" value="1.5"/>'
           '<transform name="to_world"><rotate y="1" angle="70"/><rotate x="1" angle="10"/></transform></emitter>')
    path = write_kind_scene(tmp_path, KINDS["roughplastic"], sky=sky)
    record = load_xml_house(str(path))
    assert record.environment["rows"] == "mitsuba" and record.environment["scale"] == 1.5
    f = _figures(*_renders(path, record))
    assert _within(f), f
    # The file's pixels as they are (Mitsuba's pole-pinned rows), not re-gridded as svlight's own panoramas.
    emitter = environment_emitter_dict(own_sky(record))
    np.testing.assert_array_equal(np.asarray(emitter["bitmap"]), sky_pixels())
