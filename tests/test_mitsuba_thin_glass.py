"""Thin window glass passes shadow rays with its transmittance (``volpath``), without bias.

The references are things this project did not write: Mitsuba's own ``path`` integrator (an
independent unbiased estimator of the same scene, converging slowly behind glass) and the
unglazed window with the sun scaled by the pane's Fresnel transmittance at the sun's angle.
"""

from __future__ import annotations

import functools

import mitsuba as mi
import numpy as np
import pytest
from glass_scenes import PROBE, ROOM_HI, WINDOW_X, WINDOW_Y, pane, sky_lighting, sun_sky, window_room
from render_scenes import box_room, quad, tilted_frame, use_render_variant

from svlight.geometry.cubemap import texel_solid_angles
from svlight.mitsuba.integrators import DEFAULT_INTEGRATOR, integrator_dict, resolve_integrator
from svlight.mitsuba.lighting_spec import Lighting
from svlight.mitsuba.probe_render import render_cubemap, render_probe, render_probes
from svlight.mitsuba.scene_builder import build_scene, mitsuba_scene_dict
from svlight.mitsuba.sensors import cubemap_sensor
from svlight.scenes.record import Material
from svlight.mitsuba.thin_glass import (fresnel_reflectance, passes_shadow_rays, shadow_passing_shapes,
                                        thin_glass_transmittance)
from svlight.sh.convergence import loglog_slope
from svlight.sh.projection import project_cubemap

N = 8  # probe face size


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()


def _face_means(scene: mi.Scene, integrator: str, rounds: int, spp: int, seed: int) -> np.ndarray:
    """[rounds, 6] solid-angle-weighted mean radiance (RGB mean) of each probe face, one round per seed."""
    integ = mi.load_dict(integrator_dict(integrator))
    w = texel_solid_angles(N)[..., None]
    out = []
    for r in range(rounds):
        light = render_cubemap(scene, 0, spp, seed + r, integ).astype(np.float64)
        out.append((light * w).sum(axis=(1, 2, 3)) / (w.sum(axis=(1, 2, 3)) * 3))
    return np.asarray(out)


def _z_scores(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|mean a − mean b| per face in units of the two means' combined standard error."""
    se = np.sqrt(a.var(axis=0, ddof=1) / len(a) + b.var(axis=0, ddof=1) / len(b))
    return np.abs(a.mean(axis=0) - b.mean(axis=0)) / np.maximum(se, 1e-12)


def test_transmittance_is_mitsubas_thindielectric_null_transmission_at_every_angle():
    """Our Fresnel T' = 1 - 2R/(1+R) and Mitsuba's eval_null_transmission agree from 0 to 89 degrees."""
    bsdf = mi.load_dict({"type": "thindielectric", "int_ior": 1.5, "ext_ior": 1.0})
    for deg in (0.0, 30.0, 60.0, 80.0, 89.0):
        c = float(np.cos(np.radians(deg)))
        si = mi.SurfaceInteraction3f()
        si.wi = mi.Vector3f(float(np.sin(np.radians(deg))), 0.0, c)
        got = float(bsdf.eval_null_transmission(si)[0][0])
        assert got == pytest.approx(float(thin_glass_transmittance(c)), rel=2e-5), deg
    assert float(fresnel_reflectance(1.0, 1.5)) == pytest.approx(0.04)
    assert float(thin_glass_transmittance(np.cos(np.radians(60.0)))) < 0.84 < 0.92 < float(thin_glass_transmittance(1.0))


def test_panes_and_masks_pass_shadow_rays_thick_glass_and_walls_do_not():
    assert passes_shadow_rays(mi.load_dict({"type": "thindielectric"}))
    assert passes_shadow_rays(mi.load_dict({"type": "mask", "opacity": 0.5, "bsdf": {"type": "diffuse"}}))
    assert not passes_shadow_rays(mi.load_dict({"type": "dielectric"}))
    assert not passes_shadow_rays(mi.load_dict({"type": "diffuse"}))
    record = window_room(with_pane=True)
    pane_index = [s.name for s in record.shapes].index("window_pane")
    assert shadow_passing_shapes(build_scene(record)) == [f"shape_{pane_index:05d}"]
    assert DEFAULT_INTEGRATOR == "auto"
    assert resolve_integrator("auto", record) == "volpath"  # thin glass: shadow rays must pass it
    assert resolve_integrator("auto", record, Lighting(removed_shapes={pane_index})) == "path"  # nothing to pass: the cheaper one
    assert resolve_integrator("auto", window_room(with_pane=False)) == "path"
    curtain = window_room(with_pane=True)
    curtain.shapes[pane_index].material = Material(kind="diffuse", opacity=0.5)
    assert resolve_integrator("auto", curtain) == "volpath"
    # An XML source's own BSDF decides too: a diffuse-looking material whose file says two-sided thin glass.
    authored = window_room(with_pane=True)
    authored.shapes[pane_index].material = Material(kind="diffuse")
    authored.shapes[pane_index].source_bsdf = {"type": "twosided", "bsdf": {"type": "thindielectric"}}
    assert resolve_integrator("auto", authored) == "volpath"
    authored.shapes[pane_index].source_bsdf = {"type": "twosided", "bsdf": {"type": "dielectric"}}
    assert resolve_integrator("auto", authored) == "path"  # thick glass blocks shadow rays in volpath too
    assert resolve_integrator("path", record) == "path"
    with pytest.raises(ValueError, match="resolve 'auto' first"):
        integrator_dict("auto")


def test_a_window_that_is_glass_is_rendered_as_the_pane_and_stays_a_portal():
    """A source whose window shape is the pane (an XML ``WindowPane`` of thin glass, a mesh file's upright glass
    sheet in a wall) is labelled "window": it is rendered as glass, not left out as an opening, and its
    triangles are still the window's portals. A window without glass (an opening patch) is still left out."""
    from svlight.mitsuba.portals import window_triangles

    as_other = window_room(with_pane=True)
    as_window = window_room(with_pane=True)
    i = [s.name for s in as_window.shapes].index("window_pane")
    as_window.shapes[i].label = "window"
    assert as_window.shapes[i].is_window
    assert shadow_passing_shapes(build_scene(as_window)) == [f"shape_{i:05d}"]
    assert resolve_integrator("auto", as_window) == "volpath"
    assert len(window_triangles(as_window)) == 2 and len(window_triangles(as_other)) == 0
    sensors = [cubemap_sensor(PROBE, tilted_frame(), N, 64, 0)]
    lighting = sky_lighting(sun_sky())
    a = render_cubemap(build_scene(as_window, lighting, sensors=sensors), 0, 16, 3, mi.load_dict(integrator_dict("volpath")))
    b = render_cubemap(build_scene(as_other, lighting, sensors=sensors), 0, 16, 3, mi.load_dict(integrator_dict("volpath")))
    assert np.array_equal(a, b)  # the same pane, whatever its label
    opening = window_room(with_pane=True)
    opening.shapes[i].label = "window"
    opening.shapes[i].material = Material(kind="diffuse")
    assert shadow_passing_shapes(build_scene(opening)) == []
    assert f"shape_{i:05d}" not in {sh.id() for sh in build_scene(opening).shapes()}


def _sun_room(sun_dir: np.ndarray, irradiance: float, glazed: bool) -> mi.Scene:
    """The window room lit by a directional sun only; ``glazed``: a pane that transmits but never reflects.

    With no reflection (specular_reflectance 0), light the pane turns back is absorbed, as light
    leaving through an open window is lost: the glazed room equals the open one lit by
    irradiance × T'(sun angle), exactly, at every bounce.
    """
    record = window_room(with_pane=False)
    frame = tilted_frame(200.0, -10.0)
    d = mitsuba_scene_dict(record, integrator=integrator_dict("volpath"),
                           sensors=[cubemap_sensor(PROBE, frame, N, 64, 0)])
    d["sun"] = {"type": "directional", "direction": [float(x) for x in sun_dir],
                "irradiance": {"type": "rgb", "value": [irradiance] * 3}}
    if glazed:
        (x0, x1), (y0, y1) = WINDOW_X, WINDOW_Y
        to_world = mi.ScalarTransform4f().translate([(x0 + x1) / 2, (y0 + y1) / 2, ROOM_HI[2]]).scale(
            [(x1 - x0) / 2, (y1 - y0) / 2, 1.0])
        d["pane"] = {"type": "rectangle", "to_world": to_world,
                     "bsdf": {"type": "thindielectric", "int_ior": 1.5, "ext_ior": 1.0, "specular_reflectance": 0.0}}
    return mi.load_dict(d, optimize=False)


def test_sun_through_the_pane_equals_the_open_window_times_the_fresnel_transmittance():
    """Per face within 3 sigma of the separate-transmittance model; plain path and an angle-free T both fail."""
    elevation = np.radians(60.0)  # 60 degrees from the pane's normal: T' = 0.836, not the 0.923 of normal incidence
    sun_dir = np.array([0.3, -np.sin(elevation), -np.cos(elevation)])
    sun_dir /= np.linalg.norm(sun_dir)
    t_sun = float(thin_glass_transmittance(-sun_dir[2]))
    glazed = _face_means(_sun_room(sun_dir, 100.0, True), "volpath", 12, 64, 100)
    model = _face_means(_sun_room(sun_dir, 100.0 * t_sun, False), "volpath", 12, 64, 200)
    assert np.all(model.mean(axis=0) > 0.03)  # every face sees sunlit or sun-bounced surfaces
    assert np.all(_z_scores(glazed, model) < 3.0), (glazed.mean(axis=0), model.mean(axis=0))
    # The guard can fail: the transmittance of normal incidence, and Mitsuba's path (sun blocked) do.
    normal = _face_means(_sun_room(sun_dir, 100.0 * float(thin_glass_transmittance(1.0)), False), "volpath", 12, 64, 300)
    assert np.max(_z_scores(glazed, normal)) > 3.0
    blocked = _face_means(_sun_room(sun_dir, 100.0, True), "path", 2, 64, 400)
    assert np.all(blocked.mean(axis=0) < 0.01 * model.mean(axis=0))


@pytest.mark.parametrize("glazing", ["thin_glass", "half_opaque_curtain"])
def test_volpath_agrees_with_mitsubas_path_behind_a_reflecting_pane(glazing):
    """Sky and an outdoor area light seen through a reflecting pane: NEE through glass + MIS is unbiased.

    ``path`` reaches the outdoor light only by BSDF sampling (its shadow rays are blocked), so
    its estimate does not depend on the MIS weights of light found behind the pane; a double
    count or a gap between the two strategies in ``volpath`` would show as a bias. The curtain
    (a diffuse of opacity 0.5: Mitsuba's ``mask``) passes shadow rays with 1 - opacity.
    """
    panel = quad((2.0, 2.2, 4.0), (0.4, 0, 0), (0, 0.4, 0), name="outdoor_light", label="light", emission=(20.0,) * 3)
    record = window_room(with_pane=True)  # (x × y) = +Z: the panel needs to face -Z, into the window
    if glazing == "half_opaque_curtain":
        record.shapes[-1].material = Material(kind="diffuse", base_color=(0.8, 0.8, 0.8), opacity=0.5)
    panel.faces = panel.faces[:, ::-1].copy()
    record.shapes.append(panel)
    env = {"type": "constant", "radiance": (0.6, 0.6, 0.6)}
    scene = build_scene(record, sky_lighting(env), sensors=[cubemap_sensor(PROBE, tilted_frame(), N, 64, 0)])
    vol = _face_means(scene, "volpath", 12, 128, 500)
    ref = _face_means(scene, "path", 12, 512, 600)
    assert np.all(vol.mean(axis=0) > 0.005)
    assert np.all(_z_scores(vol, ref) < 3.0), (vol.mean(axis=0), ref.mean(axis=0))


@pytest.mark.parametrize("integrator", ["volpath", "path", "bdpt"])
def test_furnace_with_a_lossless_pane_inside_gives_le_over_one_minus_rho(integrator):
    """A pane that reflects or transmits everything (R' + T' = 1) leaves the furnace at Le / (1 - rho)."""
    le, albedo = 0.7, 0.5
    glass = quad((2.0, 1.3, 1.5), (0, 1.3, 0), (0, 0, 1.5), name="divider_pane", label="window_glass")
    glass.material = pane().material
    room = box_room(reflectance=(albedo,) * 3, emission=(le,) * 3, extra=[glass])
    light, _ = render_probe(build_scene(room), [1.1, 0.9, 2.2], tilted_frame(), n=N, spp=64, seed=5,
                            integrator=integrator)
    expected = le / (1.0 - albedo)
    w = texel_solid_angles(N)[..., None]
    assert abs(float((light * w).sum() / (w.sum() * 3)) - expected) < 0.015 * expected


def _sunlit_coeffs(integrator: str, spp: int, seed: int) -> np.ndarray:
    """l <= 5 SH coefficients of the sun-lit glazed window room's probe."""
    ((light, _),) = render_probes(window_room(with_pane=True), [(PROBE, tilted_frame())], n=N, spp=spp, seed=seed,
                                  integrator=integrator, lighting=sky_lighting(sun_sky()))
    return project_cubemap(light, 5)


@functools.lru_cache(maxsize=1)
def _references() -> tuple[np.ndarray, np.ndarray]:
    """Two independent 2,048-spp volpath references of the sun-lit window room's probe."""
    return _sunlit_coeffs("volpath", 2048, 1000), _sunlit_coeffs("volpath", 2048, 2000)


def _sh_errors(integrator: str, spps: tuple[int, ...], seeds: int = 3) -> tuple[np.ndarray, float]:
    """Median (over seeds) l <= 5 SH relative error per spp against the mean of the two references,
    and the two references' own relative distance."""
    coeffs = _sunlit_coeffs
    ref_a, ref_b = _references()
    ref = 0.5 * (ref_a + ref_b)
    errs = [np.median([np.linalg.norm(coeffs(integrator, spp, s) - ref) / np.linalg.norm(ref) for s in range(seeds)])
            for spp in spps]
    return np.asarray(errs), float(np.linalg.norm(ref_a - ref_b) / np.linalg.norm(ref))


def test_sunlit_window_room_probe_error_falls_as_one_over_root_spp():
    """The convergence guard: behind glass, the probe's SH error falls ~ spp^-1/2 (slope -0.35..-0.65)."""
    spps = (16, 64, 256)
    errs, ref_gap = _sh_errors(DEFAULT_INTEGRATOR, spps)
    assert ref_gap < 0.02  # the two references agree (each ~0.6% from the truth)
    slope = loglog_slope(spps, errs)
    assert -0.65 <= slope <= -0.35, (errs, slope)
    assert errs[-1] < 0.05


def test_the_convergence_guard_fails_for_mitsubas_path_behind_glass():
    """Path's shadow rays stop at the pane, the sun is a caustic: error ~1 and not falling; the guard catches it."""
    spps = (16, 64, 256)
    errs, _ = _sh_errors("path", spps)
    slope = loglog_slope(spps, errs)
    assert not (-0.65 <= slope <= -0.35 and errs[-1] < 0.05), (errs, slope)


def test_adaptive_probe_behind_glass_flags_mitsubas_path_and_converges_with_volpath():
    """The stop rule is not fooled by path's fireflies: a dominant round keeps it sampling and flags the probe."""
    from svlight.mitsuba.probe_render import render_probes_adaptive
    from svlight.sh.convergence import StopRule

    rule = StopRule(round_spp=16, min_rounds=8, max_spp=512, tol_l2=0.08, tol_l5=0.1)
    record, env = window_room(with_pane=True), sun_sky()
    ref_a, ref_b = _references()
    ref = 0.5 * (ref_a + ref_b)
    got = {}
    for name in ("path", "volpath"):
        ((light, _),) = render_probes_adaptive(record, [(PROBE, tilted_frame())], rule, n=N, seed=3, integrator=name,
                                               lighting=sky_lighting(env))
        got[name] = (light, np.linalg.norm(project_cubemap(light.light, 5) - ref) / np.linalg.norm(ref))
    path, path_err = got["path"]
    assert not path.converged and path.spp == rule.max_spp and path.heavy_tail
    assert path_err > rule.tol_l5  # its true error: what an unflagged stop would have hidden
    vol, vol_err = got["volpath"]
    assert vol.converged and not vol.heavy_tail and vol.spp < rule.max_spp
    assert vol_err <= rule.tol_l5


_GLAZED_SCRIPT = """
import sys
import numpy as np
sys.path.insert(0, {tests!r})
from render_scenes import tilted_frame, use_render_variant
use_render_variant()
from glass_scenes import PROBE, sky_lighting, sun_sky, window_room
from svlight.mitsuba.camera_render import render_camera
from svlight.mitsuba.probe_render import render_probes
record, env = window_room(with_pane=True), sun_sky()
((light, _),) = render_probes(record, [(PROBE, tilted_frame())], n=8, spp=16, seed=9, lighting=sky_lighting(env))
pose = {{"origin": [0.5, 1.4, 0.4], "target": [2.0, 1.2, 3.0], "up": [0, 1, 0], "fov_deg": 70.0}}
rgb = render_camera(record, pose, width=16, height=12, spp=8, seed=9, lighting=sky_lighting(env), aov_spp=1)["rgb"]
np.savez(sys.argv[1], light=light, rgb=rgb)
"""


def test_glazed_renders_are_bit_identical_across_processes(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    code = _GLAZED_SCRIPT.format(tests=str(Path(__file__).parent))
    out = []
    for name in ("a", "b"):
        subprocess.run([sys.executable, "-c", code, str(tmp_path / f"{name}.npz")], check=True, timeout=300)
        with np.load(tmp_path / f"{name}.npz") as f:
            out.append({k: f[k] for k in f.files})
    for key in ("light", "rgb"):
        assert out[0][key].tobytes() == out[1][key].tobytes(), key
        assert np.all(np.isfinite(out[0][key])) and out[0][key].max() > 0
