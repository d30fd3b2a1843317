"""Same seed, separate processes: bit-identical renders, adaptive probes and denoised images
(optimize=False keeps shape order)."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np

_SCRIPT = textwrap.dedent(
    """
    import sys
    import numpy as np
    sys.path.insert(0, {tests!r})
    from render_scenes import lit_room, tilted_frame, use_render_variant
    use_render_variant()
    from svlight.mitsuba.camera_render import render_camera
    from svlight.mitsuba.probe_render import render_probes
    room = lit_room(20.0)
    pose = {{"origin": [4.0, 1.5, 3.5], "target": [1.0, 1.0, 1.0], "up": [0, 1, 0], "fov_deg": 60.0}}
    cam = render_camera(room, pose, width=24, height=18, spp={spp}, seed={seed})
    (light, depth), = render_probes(room, [(np.array([2.0, 1.2, 2.0]), tilted_frame())], n=8, spp={spp}, seed={seed})
    from svlight.mitsuba.denoise import denoise
    from svlight.mitsuba.probe_render import render_probes_adaptive
    from svlight.sh.convergence import StopRule
    rule = StopRule(round_spp=4, min_rounds=2, max_spp=64, tol_l2=0.02, tol_l5=0.05)
    (adaptive, _), = render_probes_adaptive(room, [(np.array([2.0, 1.2, 2.0]), tilted_frame())], rule, n=8,
                                            seed={seed})
    denoised = denoise(cam["rgb"], cam["albedo"], cam["normal"]).rgb
    np.savez(sys.argv[1], light=light, probe_depth=depth, adaptive_light=adaptive.light,
             adaptive_stats=np.array([adaptive.spp, adaptive.error_l2, adaptive.error_l5]), denoised=denoised, **cam)
    """
)


def _render_in_subprocess(path: Path, seed: int, spp: int = 8) -> dict[str, np.ndarray]:
    code = _SCRIPT.format(tests=str(Path(__file__).parent), seed=seed, spp=spp)
    subprocess.run([sys.executable, "-c", code, str(path)], check=True, timeout=300)
    with np.load(path) as f:
        return {k: f[k] for k in f.files}


def test_two_processes_same_seed_give_bit_identical_arrays(tmp_path):
    a = _render_in_subprocess(tmp_path / "a.npz", seed=77)
    b = _render_in_subprocess(tmp_path / "b.npz", seed=77)
    c = _render_in_subprocess(tmp_path / "c.npz", seed=78)
    assert sorted(a) == ["adaptive_light", "adaptive_stats", "albedo", "denoised", "depth", "light", "normal",
                         "probe_depth", "rgb"]
    for key in a:
        assert a[key].tobytes() == b[key].tobytes(), key
    assert not np.array_equal(a["light"], c["light"])  # the seed does reach the sampler
    assert not np.array_equal(a["rgb"], c["rgb"])
    assert not np.array_equal(a["adaptive_light"], c["adaptive_light"])
