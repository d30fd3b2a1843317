"""Tests of the BDPT integrator (svlight.mitsuba.bdpt) against analytic values and `path`."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba")
import drjit as dr  # noqa: E402
mi.set_variant("llvm_ad_rgb")

import bdpt_scenes as scenes  # noqa: E402

from svlight.mitsuba.bdpt import BDPTIntegrator, register_bdpt  # noqa: E402
from svlight.mitsuba.bdpt.config import DEFAULT_BIDIR_DEPTH, UNBOUNDED  # noqa: E402
import svlight.mitsuba.bdpt.render as bdpt_render  # noqa: E402
from svlight.mitsuba.bdpt.render import STATE_BYTES_PER_SAMPLE, chunk_seed, plan_chunks  # noqa: E402
from svlight.mitsuba.bdpt.vertices import BYTES_PER_VERTEX  # noqa: E402

register_bdpt()

BDPT = {"type": "bdpt"}
PATH = {"type": "path", "max_depth": -1}
VOLPATH = {"type": "volpath", "max_depth": -1}


def _renders(scene: mi.Scene, spp: int, seeds: range) -> np.ndarray:
    return np.stack([np.array(mi.render(scene, spp=spp, seed=s), dtype=np.float64) for s in seeds])


def _mean_se(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean over the first axis (independent seeds) and its standard error."""
    return values.mean(axis=0), values.std(axis=0, ddof=1) / np.sqrt(len(values))


def _face_means(imgs: np.ndarray, faces: int) -> np.ndarray:
    """[seeds, faces]: mean of each sub-image of a batch film (faces side by side)."""
    n, h, w, _ = imgs.shape
    return imgs.reshape(n, h, faces, w // faces, -1).mean(axis=(1, 3, 4))


def _assert_agree(a: np.ndarray, b: np.ndarray, k: float = 3.0) -> None:
    """Per-seed estimates a and b (first axis: seeds) agree within k combined standard errors."""
    ma, sa = _mean_se(a)
    mb, sb = _mean_se(b)
    bound = k * np.hypot(sa, sb) + 1e-7
    assert np.all(np.abs(ma - mb) <= bound), f"{ma} vs {mb} (bound {bound})"


# -- registration and properties ---------------------------------------------------------


def test_registration_is_idempotent_and_parses_properties() -> None:
    register_bdpt()
    scene = scenes.furnace({"type": "bdpt", "max_depth": 7, "rr_depth": 3, "strategy_s": 1, "strategy_t": 2})
    integrator = scene.integrator()
    assert isinstance(integrator, BDPTIntegrator)
    cfg = integrator.config
    assert (cfg.max_depth, cfg.rr_depth, cfg.strategy, cfg.strategy_mis) == (7, 3, (1, 2), True)
    unbounded = scenes.furnace(BDPT).integrator().config
    assert (unbounded.max_depth, unbounded.bidir_depth) == (UNBOUNDED, DEFAULT_BIDIR_DEPTH)
    assert scenes.furnace({"type": "bdpt", "max_depth": 5, "bidir_depth": 9}).integrator().config.bidir_depth == 5
    with pytest.raises(Exception):
        scenes.furnace({"type": "bdpt", "rr_depth": 0})
    with pytest.raises(Exception):
        scenes.furnace({"type": "bdpt", "bidir_depth": 0})


def test_chunks_cover_all_samples_in_whole_pixels() -> None:
    chunks = plan_chunks(pixels=1000, spp=64, slots=31, budget_bytes=2**22)
    assert chunks[0][0] == 0 and sum(c for _, c in chunks) == 64_000
    assert all(first + count == nxt for (first, count), (nxt, _) in zip(chunks, chunks[1:]))
    assert all(count % 64 == 0 for _, count in chunks)
    assert len({chunk_seed(5, c) for c in range(100)}) == 100


def _distinct_kernels(scene: mi.Scene, spp: int) -> int:
    """Distinct JIT kernels (by hash) one render launches."""
    dr.kernel_history()  # clears
    dr.set_flag(dr.JitFlag.KernelHistory, True)
    try:
        mi.render(scene, spp=spp, seed=3)
    finally:
        history = dr.kernel_history()
        dr.set_flag(dr.JitFlag.KernelHistory, False)
    return len({k["hash"] for k in history if k["type"] == dr.KernelType.JIT})


def test_kernels_are_reused_across_chunks(monkeypatch: pytest.MonkeyPatch) -> None:
    """The chunk offset is an opaque kernel input: more chunks, not more kernels."""
    scene = scenes.furnace({"type": "bdpt", "max_depth": 6}, res=8)
    per_chunk_set = 64 * 16 * (5 * BYTES_PER_VERTEX + STATE_BYTES_PER_SAMPLE)
    counts = {}
    for n_chunks in (2, 8):
        monkeypatch.setattr(bdpt_render, "STORE_BUDGET_BYTES", per_chunk_set // n_chunks + 1)
        assert len(plan_chunks(64, 16, 5)) == n_chunks
        counts[n_chunks] = _distinct_kernels(scene, 16)
    assert counts[8] == counts[2], counts


# -- analytic references -----------------------------------------------------------------


def test_furnace_radiance_is_le_over_one_minus_rho() -> None:
    imgs = _renders(scenes.furnace(BDPT, rho=0.5, le=1.0), spp=64, seeds=range(6))
    mean, se = _mean_se(imgs.mean(axis=(1, 2, 3)))
    assert abs(mean - 2.0) <= 3 * se + 1e-4, (mean, se)
    assert se < 0.01


@pytest.mark.parametrize("bidir_depth", [DEFAULT_BIDIR_DEPTH, 3])
def test_furnace_at_high_albedo_has_no_depth_cap(bidir_depth: int) -> None:
    """ρ = 0.95: 20% of the radiance lies beyond 32 bounces; none may be lost."""
    integrator = {"type": "bdpt", "bidir_depth": bidir_depth}
    imgs = _renders(scenes.furnace(integrator, rho=0.95, le=1.0), spp=128, seeds=range(8))
    mean, se = _mean_se(imgs.mean(axis=(1, 2, 3)))
    assert abs(mean / 20.0 - 1.0) <= 0.015 and abs(mean - 20.0) <= 3 * se + 1e-3, (mean, se)


def test_furnace_hidden_emitters_drop_exactly_the_direct_term() -> None:
    imgs = _renders(scenes.furnace({"type": "bdpt", "hide_emitters": True}, rho=0.5, le=1.0), 64, range(6))
    mean, se = _mean_se(imgs.mean(axis=(1, 2, 3)))
    assert abs(mean - 1.0) <= 3 * se + 1e-4, (mean, se)


# -- agreement with Mitsuba's path tracer ----------------------------------------------------


HDRI = sorted((Path(__file__).resolve().parents[1] / "data" / "hdri").glob("*.hdr"))  # the CC0 demo panoramas
SCENE_BUILDERS = {
    "cornell": scenes.cornell,
    "cornell_glossy": lambda i, res: scenes.cornell(i, res, glossy=True),
    "window_room": scenes.window_room,
    "window_room_sunsky": lambda i, res: scenes.window_room(i, res, env="sunsky"),
    "window_pane": lambda i, res: scenes.window_room(i, res, pane=True),
    "window_room_envmap": lambda i, res: scenes.window_room(i, res, env=str(HDRI[0])),
    "open_bright_room": scenes.open_bright_room,
    "window_room_portals": lambda i, res: scenes.window_room(i, res, portals=True),
    "window_sun_portals": lambda i, res: scenes.window_room(i, res, env="sun", portals=True),
}


@pytest.mark.parametrize("name", list(SCENE_BUILDERS))
def test_image_mean_matches_path(name: str) -> None:
    if name == "window_room_envmap" and not HDRI:
        pytest.skip("no HDR panoramas in data/hdri")
    build = SCENE_BUILDERS[name]
    seeds = range(8)
    bdpt = _renders(build(BDPT, 8), 128, seeds).mean(axis=(1, 2, 3))
    path = _renders(build(PATH, 8), 128, range(100, 108)).mean(axis=(1, 2, 3))
    _assert_agree(bdpt, path)


def test_cubemap_faces_match_path_under_a_table() -> None:
    seeds = range(8)
    bdpt = _face_means(_renders(scenes.probe_under_table(BDPT, 8), 64, seeds), 6)
    path = _face_means(_renders(scenes.probe_under_table(PATH, 8), 64, range(100, 108)), 6)
    _assert_agree(bdpt, path)


@pytest.mark.parametrize("depth,bidir", [(2, 16), (3, 16), (5, 2)])
def test_max_depth_counts_edges_like_path(depth: int, bidir: int) -> None:
    integrator = {"type": "bdpt", "max_depth": depth, "bidir_depth": bidir}
    bdpt = _renders(scenes.cornell(integrator, 8), 128, range(8)).mean(axis=(1, 2, 3))
    path = _renders(scenes.cornell({"type": "path", "max_depth": depth}, 8), 128, range(100, 108)).mean(axis=(1, 2, 3))
    _assert_agree(bdpt, path)


# -- every strategy on its own ---------------------------------------------------------------


def _strategy(s: int, t: int, mis: bool, spp: int, seeds: range) -> np.ndarray:
    integrator = {"type": "bdpt", "strategy_s": s, "strategy_t": t, "strategy_mis": mis}
    return _renders(scenes.separated_panels(integrator, 8), spp, seeds).mean(axis=(1, 2, 3))


@pytest.mark.parametrize("length", [2, 3])
def test_each_strategy_alone_converges_to_the_same_length_k_contribution(length: int) -> None:
    """The classic BDPT bug detector: unweighted strategies (s, t), s + t − 1 = k, agree."""
    seeds = range(12)
    # Reference: next-event estimation alone, the lowest-variance strategy here.
    reference = _strategy(1, length, False, 512, range(200, 212))
    weighted_sum = np.zeros(len(seeds))
    for s in range(0, length + 1):
        t = length + 1 - s
        spp = 2048 if s == 0 else 512  # hitting the small light by chance is noisy
        _assert_agree(_strategy(s, t, False, spp, seeds), reference)
        weighted_sum += _strategy(s, t, True, 256, seeds)
    # MIS weights of one length are a partition of unity.
    _assert_agree(weighted_sum, reference)
    path_k = _renders(scenes.separated_panels({"type": "path", "max_depth": length}, 8), 512, range(300, 312))
    path_k1 = _renders(scenes.separated_panels({"type": "path", "max_depth": length - 1}, 8), 512, range(300, 312))
    _assert_agree(weighted_sum, (path_k - path_k1).mean(axis=(1, 2, 3)))


def test_portal_light_subpaths_give_each_strategy_its_share() -> None:
    """Window portals: light tracing (2, 1) and a connection (2, 2) unweighted agree with NEE."""

    def alone(s: int, t: int, seeds: range) -> np.ndarray:
        integrator = {"type": "bdpt", "strategy_s": s, "strategy_t": t, "strategy_mis": False}
        return _renders(scenes.window_room(integrator, 8, portals=True), 128, seeds).mean(axis=(1, 2, 3))

    _assert_agree(alone(2, 1, range(8)), alone(1, 2, range(50, 58)))
    _assert_agree(alone(2, 2, range(8)), alone(1, 3, range(50, 58)))


# -- thin glass: a pane makes no vertex, connections pass it with its transmittance ------------


def _behind_pane(s: int, t: int, mis: bool, spp: int, seeds: range, pane: bool = True) -> np.ndarray:
    integrator = {"type": "bdpt", "strategy_s": s, "strategy_t": t, "strategy_mis": mis}
    scene = scenes.separated_panels(integrator, 8, pane=pane, wide_light=True)
    return _renders(scene, spp, seeds).mean(axis=(1, 2, 3))


def test_each_strategy_alone_sees_the_light_through_a_pane() -> None:
    """All light leaves through a pane. Unweighted, the strategies that sample the crossing (s = 0: the camera
    path hits the light; (2, 1): the light subpath crosses and splats) agree with next-event estimation, whose
    shadow ray is weighted by the pane's transmittance; weighted, they sum to it (a wide light, so that s = 0
    carries weight). With the pane blocking the shadow ray (as before), NEE is 0."""
    seeds = range(10)
    reference = _behind_pane(1, 2, False, 512, range(200, 210))
    assert np.all(reference > 0)
    weighted_sum = np.zeros(len(seeds))
    for s in range(0, 3):
        _assert_agree(_behind_pane(s, 3 - s, False, 2048 if s == 0 else 512, seeds), reference)
        weighted_sum += _behind_pane(s, 3 - s, True, 256, seeds)
    _assert_agree(weighted_sum, reference)
    # The pane's transmittance is in it: the same light without the pane is brighter by about 1 / T'.
    open_nee = _behind_pane(1, 2, False, 512, range(200, 210), pane=False)
    assert 0.85 < reference.mean() / open_nee.mean() < 0.95


@pytest.mark.parametrize("portals", [False, True])
def test_probe_behind_a_pane_matches_volpath(portals: bool) -> None:
    """Sun and sky through a glazed window, light subpaths from the sky or from the window portals: every face
    within 3 sigma of Mitsuba's volpath (whose shadow rays pass the pane the same way)."""
    seeds = range(8)
    scene = scenes.window_room(BDPT, 8, env="sun", pane=True, portals=portals, probe=True)
    bdpt = _face_means(_renders(scene, 128, seeds), 6)
    vol = _face_means(_renders(scenes.window_room(VOLPATH, 8, env="sun", pane=True, probe=True), 256, range(100, 108)),
                      6)
    _assert_agree(bdpt, vol)


# -- convergence and determinism --------------------------------------------------------------


def test_mse_falls_as_one_over_spp() -> None:
    reference = np.array(mi.render(scenes.cornell(PATH, 8), spp=16384, seed=999), dtype=np.float64)
    scene = scenes.cornell(BDPT, 8)
    spps = np.array([4, 16, 64])
    mse = [np.mean([(np.array(mi.render(scene, spp=int(n), seed=s)) - reference) ** 2 for s in range(6)]) for n in spps]
    slope = np.polyfit(np.log(spps), np.log(mse), 1)[0]
    assert -1.3 <= slope <= -0.7, (slope, mse)


def test_same_seed_gives_a_bit_identical_image() -> None:
    scene = scenes.probe_in_cornell(BDPT, 8)
    a = np.array(mi.render(scene, spp=64, seed=7))
    b = np.array(mi.render(scene, spp=64, seed=7))
    c = np.array(mi.render(scene, spp=64, seed=8))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_scalar_variant_renders_the_furnace() -> None:
    script = textwrap.dedent(
        """
        import sys
        import numpy as np
        import mitsuba as mi
        mi.set_variant("scalar_rgb")
        mi.set_log_level(mi.LogLevel.Error)
        sys.path.insert(0, sys.argv[1])
        import bdpt_scenes as scenes
        from svlight.mitsuba.bdpt import register_bdpt
        register_bdpt()
        scene = scenes.furnace({"type": "bdpt"}, rho=0.5, le=1.0, res=2)
        means = [np.array(mi.render(scene, spp=16, seed=s)).mean() for s in range(4)]
        again = np.array(mi.render(scene, spp=16, seed=0)).mean()
        print(np.mean(means), np.std(means, ddof=1) / 2, again == means[0])
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", script, str(Path(__file__).parent)], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr[-2000:]
    mean, se, same = out.stdout.split()
    assert abs(float(mean) - 2.0) <= 3 * float(se) + 1e-3
    assert same == "True"
