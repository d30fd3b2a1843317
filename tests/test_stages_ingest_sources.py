"""Scene-source problems through the CLI: an empty folder stops the build (exit 2, folder named);
duplicate house ids fail their own units while the rest of the build finishes (exit 1)."""

from __future__ import annotations

from pathlib import Path

from mesh_fixtures import write_obj_room
from pipeline_helpers import cli_here
from svlight.storage.manifest_query import current_table
from svlight.storage.store import Store


def _config(tmp: Path, folder: Path) -> Path:
    cfg = tmp / "cfg.toml"
    cfg.write_text(f'[scenes]\nsource = "mesh"\npaths = ["{folder}"]\n')
    return cfg


def test_empty_scene_folder_is_a_config_error_naming_it(tmp_path: Path) -> None:
    folder = tmp_path / "scenes"
    folder.mkdir()
    res = cli_here("build", str(_config(tmp_path, folder)), "--out", str(tmp_path / "root"), "--workers", "0",
                   "--until", "ingest")
    assert res.returncode == 2, res.stderr
    (line,) = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
    assert str(folder) in line and "holds no" in line


def test_duplicate_house_ids_fail_their_units_and_the_build_goes_on(tmp_path: Path) -> None:
    folder = tmp_path / "scenes"
    write_obj_room(folder / "kitchen", name="scene")
    write_obj_room(folder / "loft", name="model")
    write_obj_room(folder, name="loft")  # loft.obj at the top: id "loft" again
    root = tmp_path / "root"
    res = cli_here("build", str(_config(tmp_path, folder)), "--out", str(root), "--workers", "0", "--until", "ingest")
    assert res.returncode == 1, res.stderr
    rows = {r["unit_id"]: r for r in current_table(Store(str(root)), "ingest", ok_only=False).to_pylist()}
    assert rows["kitchen"]["status"] == "ok" and rows["kitchen"]["n_windows"] == 1
    dups = [r for uid, r in rows.items() if uid.startswith("loft@")]
    assert len(dups) == 2 and all(r["status"] == "failed" for r in dups)
    assert all("used by more than one source file" in r["error_message"] for r in dups)
