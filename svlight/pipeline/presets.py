"""Named presets: overrides on top of the paper defaults in ``config_schema``.

- ``paper``: the paper's settings (Garon et al. 2019, §3–4): the schema defaults, except that camera images
  are rendered at 512 spp without denoising (the defaults denoise a lower-spp image;
  docs/render_calibration.md).
- ``demo``: a laptop-sized build: a handful of procedural houses at reduced resolution and spp.
- ``smoke``: the CI smoke build: the 2-room house through the mesh path at tiny sizes.
"""

from __future__ import annotations

from typing import Any

PRESETS: dict[str, dict[str, Any]] = {
    "paper": {
        "camera_render": {"spp": 512, "denoise": "none"},
    },
    "demo": {
        "build": {"name": "svlight-demo"},
        # A furnished, textured homes-style view costs ~3x a boxes-style one per sample
        # (benchmarks/bench_homes_render.py): 2 rooms a house and half the samples keep the demo's time.
        "scenes": {"source": "procedural", "n_houses": 8, "procedural": {"max_rooms": 2}},
        "panoramas": {"count": 8, "height": 64, "width": 128},
        "cameras": {"per_room": 1},
        "camera_render": {"width": 320, "height": 240, "spp": 16},
        "probes": {"face_size": 16, "spp": 128},
        "sh": {"batch_size": 32},
    },
    "smoke": {
        "build": {"name": "svlight-smoke"},
        "scenes": {"source": "mesh"},
        "panoramas": {"count": 2, "height": 32, "width": 64},
        "cameras": {"per_room": 1},
        "camera_render": {"width": 64, "height": 48, "spp": 8},
        "probes": {"face_size": 8, "spp": 16, "sampling": "adaptive", "round_spp": 4, "max_spp": 64},
        "sh": {"batch_size": 16},
        "train": {"batch_size": 4, "max_steps": 4, "loader_workers": 0},
        "evaluate": {"bootstrap": 100},
    },
}
