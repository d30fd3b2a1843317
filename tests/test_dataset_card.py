"""The dataset card: deterministic, names the code that made it, the licences of its inputs, loud warnings."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from svlight.dataset.card import card_markdown, code_version, input_sources, licences, make_card

REPO = Path(__file__).resolve().parent.parent


def test_code_version_is_this_checkouts_commit() -> None:
    head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True)
    if head.returncode != 0:
        pytest.skip("not a git checkout")
    v = code_version()
    assert v["git_commit"] == head.stdout.strip() and isinstance(v["git_modified"], bool) and v["svlight"]


def test_licences_follow_the_inputs_used() -> None:
    houses = [{"source": "procedural"}, {"source": "procedural"}, {"source": "mesh"}]
    panoramas = [{"panorama_id": "sunsky-0000", "kind": "sunsky", "params": "{}"},
                 {"panorama_id": "file-venice", "kind": "file", "params": json.dumps({"file": "venice_sunset_1k.hdr"})},
                 {"panorama_id": "file-mine", "kind": "file", "params": json.dumps({"file": "mine.exr"})},
                 {"panorama_id": "file-unused", "kind": "file", "params": json.dumps({"file": "unused.exr"})}]
    lights = [{"panorama_id": p} for p in ("sunsky-0000", "file-venice", "file-mine", "sunsky-0000")]
    src = input_sources(houses, lights, panoramas)
    assert src == {"scenes": {"mesh": 1, "procedural": 2}, "sunsky_panoramas": 1,
                   "panorama_files": ["mine.exr", "venice_sunset_1k.hdr"]}
    lic = licences(src)
    assert lic["panoramas/venice_sunset_1k.hdr"].startswith("CC0 1.0")
    assert "user" in lic["panoramas/mine.exr"] and "panoramas/unused.exr" not in lic
    assert set(lic) == {"scenes/mesh", "scenes/procedural", "panoramas/sunsky", "panoramas/mine.exr",
                        "panoramas/venice_sunset_1k.hdr"}


def test_card_is_deterministic_and_shouts_its_warnings() -> None:
    counts = {"houses": 1, "train_houses": 1, "train_images": 2, "train_probes": 8,
              "val_houses": 0, "val_images": 0, "val_probes": 0}
    args = ("demo", counts, {"split": {"val_fraction": 0.104}}, {"split": 3})
    a = make_card(*args, face_size=8, far_m=20.0, warnings=["only one house (h): the val split is empty"])
    b = make_card(*args, face_size=8, far_m=20.0, warnings=["only one house (h): the val split is empty"])
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    md = card_markdown(a)
    assert md.index("## WARNINGS") < md.index("## Counts")
    assert "| train | 1 | 2 | 8 |" in md and "| val | 0 | 0 | 0 |" in md
    assert "| +Z | +Z | -X | -Y |" in md and "no hit = 20.0 m" in md
    assert "light_cube" in a["fields"]["<split>.zarr"]
    assert "light_cube" not in make_card(*args, cubemaps=False)["fields"]["<split>.zarr"]
