"""The lights stage records its normalisation: procedural houses are the reference, foreign ones are scaled."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from test_stages_cameras import foreign_house

from svlight.cli import smoke_config
from svlight.lighting.value import lighting_from_unit, window_sky_scale
from svlight.storage.manifest_query import current_table
from svlight.pipeline.config import config_from_dict, config_to_dict
from svlight.pipeline.runner import BuildOptions, run_build
from svlight.scenes.record import SceneRecord
from svlight.storage.store import Store


def _lights_rows(root: Path, **sections) -> list[dict]:
    d = config_to_dict(smoke_config(str(root)))
    for section, values in sections.items():
        d[section].update(values)
    report = run_build(config_from_dict(d), str(root), BuildOptions(cluster="sync", until="lights"))
    assert report.exit_code == 0, [s.failures for s in report.stages]
    return current_table(Store(str(root)), "lights").to_pylist()


def test_procedural_houses_keep_factor_one(tmp_path: Path) -> None:
    rows = _lights_rows(tmp_path / "p", scenes={"source": "procedural", "n_houses": 1})
    for row in rows:
        cal = json.loads(row["calibration"])
        assert row["normalisation"] == 1.0 and cal["sky_reason"] == "reference source" and cal["pilot_views"] == 0
        assert 100.0 <= row["scale_min"] <= row["scale_max"] <= 500.0
        assert row["sky"] == ("pool" if row["panorama_id"] else "none")


def test_a_foreign_house_is_normalised_and_the_record_says_how(tmp_path: Path) -> None:
    rows = _lights_rows(tmp_path / "f", scenes={"paths": [str(foreign_house(tmp_path / "scene"))]})
    (row,) = rows
    cal = json.loads(row["calibration"])
    assert cal["pilot_views"] == 16 and len(cal["pilot_per_view"]) == 16
    assert row["normalisation"] == pytest.approx(cal["reference_median"] / cal["pilot_median_luminance"], rel=1e-5)
    assert row["sky"] == "pool" and cal["sky_reason"] == "5 window(s)"  # its windows look onto the pool
    store = Store(str(tmp_path / "f"))
    scale = store.read_arrays(row["array_path"])["emission_scale"]
    # The pool panorama through its windows was in the pilot: it takes the factor too.
    default_window_scale = smoke_config(str(tmp_path / "f")).lights.window_scale
    assert store.read_attrs(row["array_path"])["window_scale"] == pytest.approx(default_window_scale * row["normalisation"])
    (house,) = current_table(store, "ingest").to_pylist()
    emitter = store.read_arrays(house["array_path"])["emission"].max(axis=1) > 0
    lit = scale[emitter & (scale > 0)]
    assert (scale[~emitter] == 1.0).all()
    assert lit.min() >= 100.0 * row["normalisation"] * (1 - 1e-6)
    assert lit.max() <= 500.0 * row["normalisation"] * (1 + 1e-6)
    assert np.isclose(row["scale_min"], lit.min())
    # What the renders take: one Lighting, its sky at window_scale times the factor, exactly as stored.
    attrs = store.read_attrs(row["array_path"])
    record = SceneRecord.from_arrays(store.read_arrays(house["array_path"]), store.read_attrs(house["array_path"]))
    latlong = store.read_arrays(Store.unit_array_rel("panoramas", attrs["panorama_key"]), ["latlong"])["latlong"]
    lighting = lighting_from_unit(record, scale, attrs, latlong)
    assert lighting.environment.scale == window_sky_scale(default_window_scale, cal["factor"])  # the row holds float32
    assert lighting.environment.rotation_deg == attrs["rotation_deg"] == pytest.approx(row["rotation_deg"])
    assert lighting.environment.data.shape == latlong.shape
    assert np.array_equal(lighting.shape_scales(len(record.shapes)), scale.astype(np.float64))


def _slab(name: str, lo, hi) -> str:
    c = [(a + b) / 2 for a, b in zip(lo, hi)]
    h = [(b - a) / 2 for a, b in zip(lo, hi)]
    return (f'<shape type="cube" id="{name}"><ref id="grey"/><transform name="to_world">'
            f'<scale x="{h[0]}" y="{h[1]}" z="{h[2]}"/><translate x="{c[0]}" y="{c[1]}" z="{c[2]}"/>'
            f"</transform></shape>")


def skylit_xml(path: Path) -> Path:
    """A 6 x 2.7 x 5 m room of slabs with a 1.5 m skylight, a x1000 lamp and a bright constant sky of its own."""
    slabs = [("floor", (0, -0.1, 0), (6, 0, 5)), ("wall_w", (-0.1, 0, 0), (0, 2.8, 5)),
             ("wall_e", (6, 0, 0), (6.1, 2.8, 5)), ("wall_n", (-0.1, 0, -0.1), (6.1, 2.8, 0)),
             ("wall_s", (-0.1, 0, 5), (6.1, 2.8, 5.1)), ("ceiling_a", (0, 2.7, 0), (3, 2.8, 5)),
             ("ceiling_b", (4.5, 2.7, 0), (6, 2.8, 5)), ("ceiling_c", (3, 2.7, 0), (4.5, 2.8, 1.75)),
             ("ceiling_d", (3, 2.7, 3.25), (4.5, 2.8, 5))]
    path.write_text(f"""<scene version="3.0.0">
  <bsdf type="diffuse" id="grey"><rgb name="reflectance" value="0.5"/></bsdf>
  {"".join(_slab(*s) for s in slabs)}
  <shape type="rectangle" id="lamp">
    <transform name="to_world"><scale x="0.3" y="0.3"/><rotate x="1" angle="90"/><translate x="1.5" y="2.69" z="1.5"/>
    </transform>
    <emitter type="area"><rgb name="radiance" value="120"/></emitter>
  </shape>
  <emitter type="constant"><rgb name="radiance" value="50"/></emitter>
  <sensor type="perspective">
    <float name="fov" value="60"/>
    <transform name="to_world"><lookat origin="4.5, 1.5, 4" target="1, 1.2, 1" up="0, 1, 0"/></transform>
  </sensor>
</scene>
""")
    return path


def _xml_build(root: Path, xml: Path, policy: str, until: str) -> Store:
    d = config_to_dict(smoke_config(str(root)))
    d["scenes"].update(source="mitsuba_xml", paths=[str(xml)])
    d["lights"].update(source_sky=policy, scale_range=[300.0, 300.0])  # the same e for every light
    d["camera_render"].update(spp=32)
    report = run_build(config_from_dict(d), str(root), BuildOptions(cluster="sync", until=until))
    assert report.exit_code == 0, [s.failures for s in report.stages]
    return Store(str(root))


def test_an_xml_sky_is_replaced_through_its_skylight(tmp_path: Path) -> None:
    store = _xml_build(tmp_path / "r", skylit_xml(tmp_path / "skylit.xml"), "replace", "lights")
    (row,) = current_table(store, "lights").to_pylist()
    cal = json.loads(row["calibration"])
    assert row["sky"] == "pool" and row["panorama_key"] and cal["openings_fraction"] >= 0.01
    assert cal["environment_scale"] == 0.0 and row["normalisation"] < 0.01  # x1000 lamp, pool not in the pilot


def test_an_xml_scene_with_its_own_sky_lands_near_the_target(tmp_path: Path) -> None:
    from svlight.imaging.tonemap import MIDDLE_GREY

    store = _xml_build(tmp_path / "k", skylit_xml(tmp_path / "skylit.xml"), "keep", "render_camera")
    (row,) = current_table(store, "lights").to_pylist()
    cal = json.loads(row["calibration"])
    assert row["sky"] == "own" and not row["panorama_key"]
    assert cal["environment_scale"] == pytest.approx(300.0 * row["normalisation"], rel=1e-5)
    images = current_table(store, "render_camera").to_pylist()
    ids = [r["image_id"] for r in images]
    assert any(i.endswith("-s0") for i in ids) and any("-r0-c" in i for i in ids)  # the XML's camera and a sampled one
    medians = np.array([r["median_luminance"] for r in images])
    # Unnormalised this room would be ~1000x (lamp) and ~80x (sky) too bright.
    assert MIDDLE_GREY / 2 <= float(np.exp(np.log(medians).mean())) <= MIDDLE_GREY * 2, medians
