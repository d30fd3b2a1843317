"""A build on 3D-FRONT fixture houses (scenes.source = "3dfront") at tiny sizes, ingest .. sh_fit:
the good house renders and fits with its labels, rooms, window and lamps; a house whose sofa ``jid``
names no model fails alone, its message naming the missing file."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from threedfront_fixtures import house_json, write_front_dataset
from svlight.storage.manifest_query import current_table
from svlight.pipeline.config import preset_config
from svlight.pipeline.runner import BuildOptions, run_build
from svlight.storage.store import Store


def test_fixture_houses_build_end_to_end_and_a_broken_jid_fails_alone(tmp_path: Path) -> None:
    d = write_front_dataset(tmp_path / "data", {"good": house_json("good"),
                                                "broken": house_json("broken", sofa_jid="no-such-sofa")})
    # Adaptive probes of two 4-spp rounds (the preset's 8-16 rounds are one render launch each): the
    # assertions need probes that render, filter and fit, not their noise.
    cfg = preset_config("smoke", {"scenes": {"source": "3dfront", "paths": [str(d["front"])],
                                             "threedfront": {"future_path": str(d["future"]),
                                                             "texture_path": str(d["textures"])}},
                                  "probes": {"min_rounds": 2, "max_spp": 8}})
    root = tmp_path / "root"
    report = run_build(cfg, str(root), BuildOptions(cluster="sync", until="sh_fit"))
    assert report.exit_code == 1  # one house failed, the build went on
    store = Store(str(root))
    ingest = {r["unit_id"]: r for r in current_table(store, "ingest", ok_only=False).to_pylist()}
    assert ingest["good"]["status"] == "ok" and ingest["broken"]["status"] == "failed"
    assert str(d["future"] / "no-such-sofa" / "raw_model.obj") in ingest["broken"]["error_message"]
    assert "\n" not in ingest["broken"]["error_message"]
    good = ingest["good"]
    assert (good["n_rooms"], good["n_windows"], good["n_emitters"]) == (2, 2, 3)  # window portal + bay panes; 3 lamps
    labels = {s["label"] for s in store.read_attrs(good["array_path"])["shapes"]}
    assert labels == {"floor", "ceiling", "wall", "window", "door", "furniture", "light"}
    (lights,) = current_table(store, "lights").to_pylist()
    calib = json.loads(lights["calibration"])
    assert lights["house_id"] == "good" and lights["sky"] == "pool" and calib["pilot_views"] > 0
    assert lights["n_emitters"] == 3 and 0.05 < lights["normalisation"] < 20  # foreign: normalised by the pilot
    cams = current_table(store, "cameras").to_pylist()
    assert cams and all(r["house_id"] == "good" for r in cams)
    images = current_table(store, "render_camera").to_pylist()
    assert images
    rgb = store.read_arrays(images[0]["array_path"])["rgb"].astype(np.float32)
    assert np.isfinite(rgb).all() and rgb.max() > 0
    sh = current_table(store, "sh_fit").to_pylist()
    assert sh and all(r["status"] == "ok" for r in current_table(store, "sh_fit", ok_only=False).to_pylist())
    for stage in ("render_probes", "filter", "sh_fit"):
        assert current_table(store, stage).num_rows > 0, stage
