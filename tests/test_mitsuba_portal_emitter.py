"""The portal environment: a consistent mixture density, and unbiased renders through windows."""

from __future__ import annotations

import numpy as np
import pytest
from render_scenes import box_shapes, quad, use_render_variant

mi = pytest.importorskip("mitsuba")
import drjit as dr  # noqa: E402

from svlight.mitsuba.integrators import integrator_dict  # noqa: E402
from svlight.mitsuba.portal_emitter import (  # noqa: E402
    ENV_FRACTION_RANGE,
    auto_env_fraction,
    is_portal_environment,
    peak_power_share,
    portal_environment,
    split_peaks,
    with_window_portals,
)
from svlight.mitsuba.lighting_spec import Environment, Lighting  # noqa: E402
from svlight.mitsuba.scene_builder import build_scene  # noqa: E402
from svlight.mitsuba.sensors import cubemap_sensor  # noqa: E402
from svlight.scenes.record import Room, SceneRecord  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()
    if not dr.is_jit_v(mi.Float):
        pytest.skip("portal sampling runs on the JIT variants")


LO, HI = (0.0, 0.0, 0.0), (4.0, 2.6, 3.0)
HOLE_Y, HOLE_Z = (1.0, 2.0), (1.0, 2.0)  # window in the +X wall


def window_room() -> SceneRecord:
    """A closed grey room whose only opening is a 1 m² window in the +X wall."""
    shapes = [s for k, s in enumerate(box_shapes(LO, HI, inward=True, name="room", room=0)) if k != 1]
    x, (y0, y1), (z0, z1) = HI[0], HOLE_Y, HOLE_Z

    def wall(ya, yb, za, zb, name):
        return quad((x, (ya + yb) / 2, (za + zb) / 2), (0, (yb - ya) / 2, 0), (0, 0, (zb - za) / 2), name=name,
                    label="wall", room=0)

    shapes += [wall(0, y0, 0, HI[2], "below"), wall(y1, HI[1], 0, HI[2], "above"),
               wall(y0, y1, 0, z0, "side_a"), wall(y0, y1, z1, HI[2], "side_b")]
    shapes.append(quad((x, 1.5, 1.5), (0, 0.5, 0), (0, 0, 0.5), name="window", label="window", room=0))
    return SceneRecord("window_room", "procedural", shapes, rooms=[Room(0, "room", LO, HI)])


def sky_with_sun(h: int = 32) -> Environment:
    """A latlong sky of radiance 1 with a small bright patch seen through the window from the room."""
    data = np.ones((h, 2 * h, 3), np.float32)
    row, col = int(h * 75 / 180), 2 * h // 4 + 1  # ~15° above the horizon, towards +X
    data[row - 1 : row + 1, col - 1 : col + 1] = 200.0
    return Environment(kind="latlong", data=data)


PROBE = (np.array([2.2, 1.1, 1.4]), np.eye(3))


def _face_renders(record, environment, integrator: str, portals: bool, seeds, n=6, spp=64) -> np.ndarray:
    """[seeds, 6 faces, pixels]: per-seed probe renders of ``record``, channels averaged."""
    sensor = cubemap_sensor(*PROBE, n, spp)
    scene = build_scene(record, Lighting(environment=environment, portals=portals), integrator_dict(integrator),
                        [sensor])
    imgs = np.stack([np.array(mi.render(scene, spp=spp, seed=s), dtype=np.float64)[..., :3].mean(-1) for s in seeds])
    return imgs.reshape(len(seeds), n, 6, n).transpose(0, 2, 1, 3).reshape(len(seeds), 6, n * n)


def _assert_faces_agree(a: np.ndarray, b: np.ndarray) -> None:
    """Per-face means of two independent per-seed sets agree within 3 combined standard errors."""
    fa, fb = a.mean(-1), b.mean(-1)
    se = np.hypot(fa.std(0, ddof=1) / np.sqrt(len(fa)), fb.std(0, ddof=1) / np.sqrt(len(fb)))
    diff = np.abs(fa.mean(0) - fb.mean(0))
    assert np.all(diff <= 3 * se + 1e-6), (fa.mean(0), fb.mean(0), se)


def test_builder_wraps_the_environment_only_with_windows() -> None:
    env = Environment(kind="constant", radiance=(1.0, 1.0, 1.0))
    scene = build_scene(window_room(), Lighting(environment=env, portals=True))
    assert any(is_portal_environment(e) for e in scene.emitters())
    no_windows = SceneRecord("x", "procedural", window_room().shapes[:5])
    assert with_window_portals({"type": "constant"}, no_windows) == {"type": "constant"}
    assert not any(is_portal_environment(e) for e in build_scene(window_room(), Lighting(environment=env)).emitters())


def test_environment_share_follows_the_power_in_a_sun() -> None:
    from svlight.mitsuba.envmap import environment_emitter_dict

    flat = mi.load_dict({"type": "constant"})
    sunny = mi.load_dict(environment_emitter_dict(sky_with_sun()))
    data = sky_with_sun().data
    sun_power = (data > 1).any(-1).sum() * 199.0  # the patch's excess over the sky, per texel
    # Solid angles differ per row; near the horizon they are about equal, so the pixel ratio holds.
    expected = sun_power / (sun_power + data.shape[0] * data.shape[1])
    assert peak_power_share(flat) == 0.0
    assert abs(peak_power_share(sunny) - expected) < 0.1, (peak_power_share(sunny), expected)
    assert auto_env_fraction(flat) == ENV_FRACTION_RANGE[0]
    peaks, share = split_peaks(environment_emitter_dict(sky_with_sun()))
    assert abs(share - expected) < 0.1, (share, expected)
    kept = np.asarray(peaks["bitmap"])
    assert kept.max() == 200.0 and np.count_nonzero(kept[..., 0]) <= 4 * 3  # the patch (re-gridded rows)
    assert split_peaks(environment_emitter_dict(Environment(kind="constant", radiance=(1.0, 1.0, 1.0)))) == (None, 0.0)


def test_sampled_directions_carry_the_density_pdf_direction_reports() -> None:
    record = window_room()
    from svlight.mitsuba.envmap import environment_emitter_dict
    from svlight.mitsuba.portals import window_triangles

    emitter = portal_environment(environment_emitter_dict(sky_with_sun()), window_triangles(record), far=50.0)
    n = 100_000
    rng = np.random.default_rng(3)
    it = dr.zeros(mi.Interaction3f, n)
    it.p = mi.Point3f(2.0, 1.2, 1.5)
    u = mi.Point2f(rng.random(n).astype(np.float32), rng.random(n).astype(np.float32))
    ds, weight = emitter.sample_direction(it, u)
    pdf = np.array(ds.pdf)
    again = np.array(emitter.pdf_direction(it, ds))
    assert np.all(pdf > 0) and np.allclose(pdf, again, rtol=1e-4)
    le = np.array(emitter.eval_direction(it, ds))[0]
    assert np.allclose(np.array(weight)[0], le / pdf, rtol=1e-4)
    # The mixture is a density over the sphere: E_uniform[pdf] · 4π = 1.
    du = dr.zeros(mi.DirectionSample3f, n)
    u2 = mi.Point2f(rng.random(n).astype(np.float32), rng.random(n).astype(np.float32))
    du.d = mi.warp.square_to_uniform_sphere(u2)
    values = np.array(emitter.pdf_direction(it, du)) * 4 * np.pi
    assert abs(values.mean() - 1.0) <= 4 * values.std() / np.sqrt(n)


@pytest.mark.parametrize("sky", ["constant", "sun"])
def test_path_with_portals_agrees_with_path_without_per_probe_face(sky: str) -> None:
    env = Environment(kind="constant", radiance=(1.0, 1.0, 1.0)) if sky == "constant" else sky_with_sun()
    record = window_room()
    plain = _face_renders(record, env, "path", False, range(10))
    portal = _face_renders(record, env, "path", True, range(100, 110))
    _assert_faces_agree(portal, plain)


def test_portals_lower_the_noise_of_a_sky_lit_room() -> None:
    env = Environment(kind="constant", radiance=(1.0, 1.0, 1.0))
    record = window_room()
    plain = _face_renders(record, env, "path", False, range(6))
    portal = _face_renders(record, env, "path", True, range(6))
    away = [1, 2, 3, 4, 5]  # faces that do not look out of the window: all their light is indirect
    ratio = portal[:, away].var(0).mean() / plain[:, away].var(0).mean()
    assert ratio < 0.5, ratio


def test_bdpt_light_subpaths_from_the_portals_agree_with_path() -> None:
    env = sky_with_sun()
    record = window_room()
    plain = _face_renders(record, env, "path", False, range(10))
    bdpt = _face_renders(record, env, "bdpt", True, range(200, 210))
    _assert_faces_agree(bdpt, plain)


_PROCESS_SCRIPT = """
import sys
import numpy as np
sys.path.insert(0, sys.argv[2])
from render_scenes import use_render_variant
use_render_variant()
import mitsuba as mi
from test_mitsuba_portal_emitter import _face_renders, sky_with_sun, window_room
out = {"path": _face_renders(window_room(), sky_with_sun(), "path", True, [5], n=4, spp=16)}
np.savez(sys.argv[1], **out)
"""


def test_portal_renders_are_bit_identical_across_processes(tmp_path) -> None:
    import subprocess
    import sys
    from pathlib import Path

    runs = []
    for name in ("a", "b"):
        out = tmp_path / f"{name}.npz"
        subprocess.run([sys.executable, "-c", _PROCESS_SCRIPT, str(out), str(Path(__file__).parent)], check=True,
                       timeout=300)
        with np.load(out) as f:
            runs.append({k: f[k] for k in f.files})
    assert runs[0]["path"].tobytes() == runs[1]["path"].tobytes()
