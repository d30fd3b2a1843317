"""Same seed, separate processes: bit-identical renders, adaptive probes and denoised images
(optimize=False keeps shape order).

Two processes: the first renders seed 77; the second renders seed 78 first, then 77, so its 77
also shows that an earlier render in the process leaves nothing behind, and 78 that the seed
reaches the sampler.
"""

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
    from svlight.mitsuba.denoise import denoise
    from svlight.mitsuba.probe_render import render_probes_adaptive
    from svlight.sh.convergence import StopRule
    for seed, path in zip({seeds!r}, sys.argv[1:]):
        room = lit_room(20.0)
        pose = {{"origin": [4.0, 1.5, 3.5], "target": [1.0, 1.0, 1.0], "up": [0, 1, 0], "fov_deg": 60.0}}
        cam = render_camera(room, pose, width=24, height=18, spp={spp}, seed=seed)
        (light, depth), = render_probes(room, [(np.array([2.0, 1.2, 2.0]), tilted_frame())], n=8, spp={spp},
                                        seed=seed)
        rule = StopRule(round_spp=4, min_rounds=2, max_spp=64, tol_l2=0.02, tol_l5=0.05)
        (adaptive, _), = render_probes_adaptive(room, [(np.array([2.0, 1.2, 2.0]), tilted_frame())], rule, n=8,
                                                seed=seed)
        denoised = denoise(cam["rgb"], cam["albedo"], cam["normal"]).rgb
        np.savez(path, light=light, probe_depth=depth, adaptive_light=adaptive.light,
                 adaptive_stats=np.array([adaptive.spp, adaptive.error_l2, adaptive.error_l5]), denoised=denoised,
                 **cam)
    """
)


def _render_in_subprocess(paths: list[Path], seeds: list[int], spp: int = 8) -> list[dict[str, np.ndarray]]:
    """Render each seed in turn in one fresh process, one ``.npz`` per seed."""
    code = _SCRIPT.format(tests=str(Path(__file__).parent), seeds=seeds, spp=spp)
    subprocess.run([sys.executable, "-c", code, *map(str, paths)], check=True, timeout=300)
    out = []
    for path in paths:
        with np.load(path) as f:
            out.append({k: f[k] for k in f.files})
    return out


def test_two_processes_same_seed_give_bit_identical_arrays(tmp_path):
    [a] = _render_in_subprocess([tmp_path / "a.npz"], seeds=[77])
    c, b = _render_in_subprocess([tmp_path / "c.npz", tmp_path / "b.npz"], seeds=[78, 77])
    assert sorted(a) == ["adaptive_light", "adaptive_stats", "albedo", "denoised", "depth", "light", "normal",
                         "probe_depth", "rgb"]
    for key in a:
        assert a[key].tobytes() == b[key].tobytes(), key
    assert not np.array_equal(a["light"], c["light"])  # the seed does reach the sampler
    assert not np.array_equal(a["rgb"], c["rgb"])
    assert not np.array_equal(a["adaptive_light"], c["adaptive_light"])
