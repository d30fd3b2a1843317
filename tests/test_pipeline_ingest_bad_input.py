"""A mesh-source build over one good house and three broken ones: each broken house is a failed
unit whose one-line message names its file; the good one is ingested; the CLI says so and exits 1."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipeline_helpers import require_scene_sources, run_cli
from svlight.storage.manifest_query import current_table
from svlight.storage.store import Store

# house id -> the file its failure must name
BROKEN = {"corrupt_house": "corrupt_house.glb", "missing_house": "missing_house.glb", "nan_house": "nan_house"}


def _write_houses(folder: Path) -> None:
    require_scene_sources()
    from svlight.scenes.meshfile import write_mesh_house
    from svlight.scenes.procedural import ProceduralParams, generate_house

    params = ProceduralParams(n_rooms=1)
    write_mesh_house(generate_house("good_house", 1, params), str(folder / "good_house.glb"))
    # Garbage where the GLB should be, under a valid sidecar.
    write_mesh_house(generate_house("corrupt_house", 2, params), str(folder / "corrupt_house.glb"))
    (folder / "corrupt_house.glb").write_bytes(b"glTF but not really" * 50)
    # A sidecar pointing at a mesh file that is not there.
    write_mesh_house(generate_house("missing_house", 3, params), str(folder / "missing_house.glb"))
    (folder / "missing_house.glb").unlink()
    # One NaN vertex in an otherwise good house (OBJ keeps it as written).
    nan = generate_house("nan_house", 4, params)
    nan.shapes[0].vertices = nan.shapes[0].vertices.copy()
    nan.shapes[0].vertices[0, 1] = np.nan
    write_mesh_house(nan, str(folder / "nan_house.obj"))


@pytest.fixture(scope="module")
def bad_build(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, object]:
    tmp = tmp_path_factory.mktemp("bad-input")
    houses = tmp / "houses"
    houses.mkdir()
    _write_houses(houses)
    cfg = tmp / "cfg.toml"
    cfg.write_text(f'[scenes]\nsource = "mesh"\nn_houses = 100\npaths = ["{houses}"]\n')
    res = run_cli("build", str(cfg), "--out", str(tmp / "root"), "--workers", "0", "--until", "ingest")
    return tmp / "root", res


def test_each_bad_house_fails_with_a_one_line_message_naming_its_file(bad_build) -> None:
    root, res = bad_build
    table = current_table(Store(str(root)), "ingest", ok_only=False)
    rows = {r["unit_id"]: r for r in table.to_pylist()}
    assert set(rows) == {"good_house", *BROKEN}, res.stderr
    assert rows["good_house"]["status"] == "ok" and rows["good_house"]["n_faces"] > 0
    for house, filename in BROKEN.items():
        row = rows[house]
        assert row["status"] == "failed" and row["error_class"] == "SceneError", row
        assert "\n" not in row["error_message"] and filename in row["error_message"], row["error_message"]
    assert "NaN" in rows["nan_house"]["error_message"]
    assert "corrupt" in rows["corrupt_house"]["error_message"]
    assert "not found" in rows["missing_house"]["error_message"]


def test_cli_exit_status_and_summary(bad_build) -> None:
    _, res = bad_build
    assert res.returncode == 1, res.stderr
    failed = [line for line in res.stderr.splitlines() if line.startswith("FAILED")]
    assert len(failed) == len(BROKEN), res.stderr
    for house, filename in BROKEN.items():
        [line] = [ln for ln in failed if f"ingest {house}:" in ln]
        assert filename in line
    assert "3 unit(s) failed" in res.stderr
