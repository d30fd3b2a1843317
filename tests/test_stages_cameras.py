"""The cameras stage on a mesh house without rooms: rooms found, the source's viewpoint added."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from svlight.cli import smoke_config
from svlight.storage.manifest_query import current_table
from svlight.pipeline.config import config_from_dict, config_to_dict
from svlight.pipeline.runner import BuildOptions, run_build
from svlight.storage.store import Store

DATA = Path(__file__).parent / "data"


def foreign_house(folder: Path) -> Path:
    """The smoke house's mesh with its rooms dropped and one viewpoint of its own."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(DATA / "two_room_house.glb", folder / "two_room_house.glb")
    text = (DATA / "two_room_house.toml").read_text()
    text = text[: text.index("[[rooms]]")]
    text += "\n[[viewpoints]]\norigin = [1.7, 1.5, 1.0]\ntarget = [1.7, 1.4, 4.0]\nfov_deg = 60.0\n"
    sidecar = folder / "two_room_house.toml"
    sidecar.write_text(text)
    return sidecar


def test_rooms_are_found_and_the_source_viewpoint_is_added(tmp_path: Path) -> None:
    root = tmp_path / "root"
    d = config_to_dict(smoke_config(str(root)))
    d["scenes"]["paths"] = [str(foreign_house(tmp_path / "scene"))]
    # Rooms found, not the view rules, are under test: the lenient rules of a bare mesh house.
    d["cameras"].update(max_tries=20, max_single_surface_fraction=0.7, min_visible_objects=0)
    report = run_build(config_from_dict(d), str(root), BuildOptions(cluster="sync", until="cameras"))
    assert report.exit_code == 0, [s.failures for s in report.stages]
    rows = current_table(Store(str(root)), "cameras").to_pylist()
    supplied = [r for r in rows if r["supplied"]]
    sampled = [r for r in rows if not r["supplied"]]
    assert len(supplied) == 1 and supplied[0]["origin"] == pytest.approx([1.7, 1.5, 1.0])
    assert json.loads(supplied[0]["figures"])["inside_fraction"] > 0.7
    rooms = {r["room"] for r in sampled}
    assert len(sampled) == len(rooms) >= 2  # one view per found room (per_room = 1) besides the source's own
    for r in sampled:
        figures = json.loads(r["figures"])
        assert abs(figures["floor_y"]) < 1e-3 and 1.2 <= r["origin"][1] <= 1.8
        assert 0.0 < r["origin"][0] < 3.53 and 0.0 < r["origin"][2] < 8.64


def test_a_build_where_no_house_gets_a_view_exits_non_zero(tmp_path: Path) -> None:
    scene = tmp_path / "scene"
    scene.mkdir()
    (scene / "terrace.obj").write_text("\n".join([
        "mtllib terrace.mtl", "o floor", "v 0 0 0", "v 4 0 0", "v 4 0 4", "v 0 0 4", "usemtl grey",
        "f 1 4 3 2", "o lamp", "v 1.5 2.5 1.5", "v 2.5 2.5 1.5", "v 2.5 2.5 2.5", "v 1.5 2.5 2.5",
        "usemtl lamp", "f 5 6 7 8", ""]))  # a bare terrace: floor and a lamp, nothing overhead
    (scene / "terrace.mtl").write_text("newmtl grey\nKd 0.5 0.5 0.5\nnewmtl lamp\nKd 0.8 0.8 0.8\nKe 5 5 5\n")
    root = tmp_path / "root"
    d = config_to_dict(smoke_config(str(root)))
    d["scenes"]["paths"] = [str(scene / "terrace.obj")]
    report = run_build(config_from_dict(d), str(root), BuildOptions(cluster="sync", until="cameras"))
    assert report.failed == 0 and report.exit_code == 1
    assert report.dead_end is not None and report.dead_end.name == "cameras"
    assert report.dead_end.rejections and "no valid view" in report.dead_end.rejections[0]
    again = run_build(config_from_dict(d), str(root), BuildOptions(cluster="sync", until="cameras"))
    assert again.exit_code == 1 and "no valid view" in again.dead_end.rejections[0]  # from the manifest
