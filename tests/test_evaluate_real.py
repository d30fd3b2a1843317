"""Real photographs with HDR probes: the folder layout, probe ingestion, and their evaluation."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from svlight.evaluate.real import load_real_folder, read_probe, strip_to_cubemap, write_real_scene
from svlight.sh.relight import relight_envmap, relight_sh, sphere_normals
from svlight.evaluate.run import evaluate
from svlight.geometry.cubemap import latlong_directions, texel_directions, texel_solid_angles
from svlight.pipeline.config_schema import EvaluateConfig
from svlight.sh.basis import sh_basis
from svlight.sh.reconstruct import reconstruct_cubemap

from train_fixtures import random_light_sh, torch_one_thread, write_dataset, write_untrained_run  # noqa: F401  (autouse fixture)


def _light(seed: int, n: int) -> tuple[np.ndarray, list[np.ndarray]]:
    sh = random_light_sh(np.random.default_rng(seed), n).astype(np.float64)
    return sh, [reconstruct_cubemap(s, 16) for s in sh]


@pytest.fixture(scope="module")
def real_dir(tmp_path_factory) -> tuple[Path, np.ndarray]:
    """Two scenes made from synthetic band-limited lighting: an EXR photo and a PNG photo."""
    root = tmp_path_factory.mktemp("real")
    sh, cubes = _light(0, 5)
    rng = np.random.default_rng(1)
    latlong = np.einsum("hwk,kc->hwc", sh_basis(latlong_directions(32, 64)), sh[4])
    write_real_scene(root / "kitchen", rng.uniform(0, 2, (48, 64, 3)),
                     [{"u": 32, "v": 24, "cubemap": cubes[0]}, {"u": 3, "v": 40, "cubemap": cubes[1], "center": True}])
    write_real_scene(root / "office", rng.uniform(0, 1, (30, 40, 3)),
                     [{"u": 5, "v": 5, "cubemap": cubes[2]}, {"u": 20, "v": 15, "cubemap": cubes[3]},
                      {"u": 39, "v": 29, "latlong": latlong}], image_name="image.png")
    (root / "notes").mkdir()  # a folder without probes.json is not a scene
    return root, sh


def test_layout_and_probe_ingestion(real_dir: tuple[Path, np.ndarray]) -> None:
    root, sh = real_dir
    scenes = load_real_folder(root)
    assert [s.name for s in scenes] == ["kitchen", "office"]
    assert scenes[0].is_hdr and not scenes[1].is_hdr and scenes[1].image.shape == (30, 40, 3)
    probes = [p for s in scenes for p in s.probes]
    assert [(p.u, p.v) for p in probes] == [(32, 24), (3, 40), (5, 5), (20, 15), (39, 29)]
    assert [p.center for p in probes] == [None, True, None, None, None]
    truth = np.stack([p.light_sh for p in probes])
    # projecting the stored probe gives back the lighting's SH (texel quadrature error only)
    np.testing.assert_allclose(truth, sh, atol=0.02 * np.abs(sh).max())
    strip = np.arange(4 * 24 * 3, dtype=np.float32).reshape(4, 24, 3)
    np.testing.assert_array_equal(strip_to_cubemap(strip)[2], strip[:, 8:12])  # face +Y is the third


def test_reduced_probe_relights_like_the_full_one(tmp_path: Path) -> None:
    sh, _ = _light(5, 1)
    cube = reconstruct_cubemap(sh[0], 96)
    write_real_scene(tmp_path / "s", np.zeros((8, 8, 3)), [{"u": 1, "v": 1, "cubemap": cube}])
    _, env = read_probe(tmp_path / "s" / "probe_0.exr")
    assert len(env.dirs) == 6 * 32 * 32
    normals = sphere_normals(24).visible
    full = relight_envmap(cube.reshape(-1, 3), texel_directions(96).reshape(-1, 3),
                          texel_solid_angles(96).reshape(-1), normals)
    reduced = relight_envmap(env.radiance, env.dirs, env.solid_angles, normals)
    np.testing.assert_allclose(reduced, full, rtol=1e-3)
    np.testing.assert_allclose(full, relight_sh(sh[0], normals), rtol=5e-3)


def test_bad_layouts_are_reported(tmp_path: Path) -> None:
    write_real_scene(tmp_path / "s", np.zeros((8, 8, 3)), [{"u": 9, "v": 1, "cubemap": np.ones((6, 4, 4, 3))}])
    with pytest.raises(ValueError, match="outside"):
        load_real_folder(tmp_path)
    (tmp_path / "s" / "probes.json").write_text(json.dumps({"probes": [{"u": 1, "v": 1, "probe": "probe_0.exr",
                                                                       "format": "latlong"}]}))
    with pytest.raises(ValueError, match="latlong"):
        load_real_folder(tmp_path)
    with pytest.raises(FileNotFoundError):
        load_real_folder(tmp_path / "s")


def test_evaluate_with_real_photographs(real_dir: tuple[Path, np.ndarray], tmp_path: Path) -> None:
    root, _ = real_dir
    data = write_dataset(tmp_path / "ds", n_images=3, probes_per_image=2, n_val=1)
    cfg = EvaluateConfig(bootstrap=50, relight_size=16, grid_rows=2)
    results = evaluate(str(write_untrained_run(tmp_path / "run")), data, str(tmp_path / "eval"), cfg, real_dir=str(root),
                       device="cpu", log=lambda _: None)
    real = results["real"]
    assert real["counts"]["all"] == 5
    # by the 0.25-diagonal rule (32,24) and (20,15) are center; (3,40) is too because probes.json says so
    assert real["counts"]["center"] == 3
    assert set(real["summary"]) == {"model", "global", "dataset_mean"}
    # office's three probes share one image: global = their mean, so its degree-0 error is their spread
    assert real["summary"]["global"]["all"]["sh_mae_0"]["mean"] > 0
    for name in ("real_relit_spheres.png", "real_sh_error_by_degree.png"):
        assert (tmp_path / "eval" / name).stat().st_size > 0
    assert "## Real photographs" in (tmp_path / "eval" / "results.md").read_text()
