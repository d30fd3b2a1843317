"""The new user's path through the CLI: build -> train -> resume -> evaluate -> predict, and status.

A tiny procedural build (two one-room houses at smoke sizes, half of them val, so the split has a
val house; the light-dominated image rule relaxed so that a bright window does not leave one house
without images, which would leave no val house) stands in for the demo; every command runs in
this process through typer's runner. Its adaptive probes stop after two 4-spp rounds (the preset's
8-16 rounds, one render launch each, were most of the build): the commands only need probes.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from svlight.cli import app

TINY = """preset = "smoke"
[scenes]
source = "procedural"
n_houses = 2
[scenes.procedural]
max_rooms = 1
[probe_sampling]
max_bright_fraction = 0.2
[probes]
min_rounds = 2
max_spp = 8
[split]
val_fraction = 0.5
[train]
threads = 1
"""


def _cli(*args: str):
    res = CliRunner().invoke(app, [str(a) for a in args])
    assert res.exception is None or isinstance(res.exception, SystemExit), repr(res.exception)
    return res


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(build root, its config) after one sync build."""
    d = tmp_path_factory.mktemp("e2e")
    (d / "tiny.toml").write_text(TINY)
    res = _cli("build", d / "tiny.toml", "--out", d / "root", "--cluster", "sync")
    assert res.exit_code == 0, res.stderr
    return d / "root", d / "tiny.toml"


def _metrics(run: Path) -> list[dict]:
    return [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]


def test_build_train_resume_evaluate_predict(tiny: tuple[Path, Path], tmp_path: Path) -> None:
    root, config = tiny
    run = tmp_path / "run"
    res = _cli("train", root, "--out", run, "--config", config, "--max-steps", 1)
    assert res.exit_code == 0, res.stderr
    assert re.match(r"^1 steps \(epoch \d+, batch \d+\): train loss [\d.]+, val loss [\d.]+; checkpoint ", res.stdout)
    stored = json.loads((run / "config.json").read_text())
    assert stored["train"]["batch_size"] == 4 and stored["train"]["loader_workers"] == 0  # the smoke preset's

    # Resumed with a --config that changes the schedule: refused before anything runs, naming the keys.
    (tmp_path / "other.toml").write_text(TINY.replace("threads = 1", "threads = 1\nbatch_size = 2\nlr = 0.001"))
    res = _cli("train", root, "--out", run, "--config", tmp_path / "other.toml", "--max-steps", 4)
    assert res.exit_code == 2
    [line] = res.stderr.strip().splitlines()
    assert line.startswith("error: ") and "train.batch_size: 4 -> 2" in line and "train.lr" in line

    # Resumed without --config: the run's own settings (batch 4), not the paper's (batch 20).
    res = _cli("train", root, "--out", run, "--max-steps", 2)
    assert res.exit_code == 0, res.stderr
    assert "with its own settings" in res.stderr and "resumed from" in res.stderr
    assert res.stdout.startswith("2 steps ")
    assert [r["step"] for r in _metrics(run) if r["split"] == "train"] == [1, 2]

    res = _cli("evaluate", run, root, "--config", config)
    assert res.exit_code == 0, res.stderr
    assert "| SH degree | model | global |" in res.stdout  # the Markdown table, unwrapped
    results = json.loads((run / "eval" / "results.json").read_text())
    assert results["synthetic"]["summary"]

    # A val image of the dataset, written as the EXR a user would bring.
    from svlight.dataset.reader import open_dataset
    from svlight.train.image_io import write_exr

    image = tmp_path / "val.exr"
    write_exr(str(image), open_dataset(str(root)).images("val", [0])[0].astype("float32"))
    png = tmp_path / "pred.png"
    res = _cli("predict", run, image, "--at", "10,20", "--out", png)
    assert res.exit_code == 0, res.stderr
    [summary] = res.stdout.strip().splitlines()
    assert "at (10, 20): mean radiance RGB (" in summary and "dominant light direction" in summary
    assert png.stat().st_size > 1000
    res = _cli("predict", run, image, "--at", "10,20", "--out", png, "--json")
    doc = json.loads(res.stdout)
    assert len(doc["light_sh"]) == 36 and len(doc["light_sh"][0]) == 3


def test_status_names_the_current_dataset_and_the_stale_one(tiny: tuple[Path, Path]) -> None:
    root, config = tiny
    res = _cli("status", root)
    current = re.search(r"^dataset \(current\): (\S+)$", res.stdout, re.M).group(1)
    assert Path(current).is_dir() and (Path(current) / "val.zarr").exists()
    assert "items rejected" in res.stdout
    # A split setting changes: the split re-runs, and status says which dataset is current.
    other = config.with_name("other_split.toml")
    other.write_text(TINY.replace("val_fraction = 0.5", "val_fraction = 0.6"))
    assert _cli("build", other, "--out", root, "--cluster", "sync").exit_code == 0
    doc = json.loads(_cli("status", root, "--json").stdout)
    assert doc["dataset"]["current"] != str(Path(current).relative_to(root))
    assert doc["dataset"]["others"] == [str(Path(current).relative_to(root))]
    assert doc["split"]["stale"] == 1
    res = _cli("status", root)
    assert f"dataset (stale, older config): {current}" in res.stdout
    assert "'svlight gc" in res.stdout and "--stale' removes them" in res.stdout
