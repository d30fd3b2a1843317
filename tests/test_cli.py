"""The command line: config errors (exit 2, one line naming the key or file), status, verify, compact.

The cases the brief names run ``python -m svlight`` in a fresh process; the rest go through typer's
in-process runner (same app, same consoles), which is several times faster.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from pipeline_helpers import build, numbers_config, run_cli
from svlight.cli import app
from svlight.storage.store import Store
from svlight.pipeline.verify import verify


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A testing-DAG build with one failed unit."""
    root = tmp_path_factory.mktemp("cli") / "root"
    assert build(numbers_config(5, scenes={"paths": ["fail:n000002"]}), root).exit_code == 1
    return root


def _invoke(*args: str):
    """The CLI in this process: ``returncode``, ``stdout`` and ``stderr`` as from a subprocess."""
    res = CliRunner().invoke(app, list(args))
    res.returncode = res.exit_code
    return res


def _error_line(res) -> str:
    assert res.returncode == 2, (res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    return lines[0]


def test_build_unknown_key(tmp_path: Path) -> None:
    (tmp_path / "bad.toml").write_text("[probes]\nspp_typo = 3\n")
    line = _error_line(run_cli("build", "bad.toml", "--out", str(tmp_path / "out"), cwd=tmp_path))
    assert line.startswith("error: bad.toml: ") and "probes.spp_typo" in line
    assert "[probes]" in line  # the section name survives the console's markup
    assert not (tmp_path / "out").exists()  # nothing was started


@pytest.mark.parametrize("toml,words", [
    ("[filter]\nmin_mean_intensity = -1\n", ["filter.min_mean_intensity", "0.0 .. 1000000.0"]),
    ("[nonsense]\nx = 1\n", ["nonsense"]),
    ("[probes\n", ["not valid TOML"]),
    ('[probes]\nintegrator = "mlt"\n', ["probes.integrator", "path, bdpt"]),
])
def test_build_config_errors(tmp_path: Path, toml: str, words: list[str]) -> None:
    (tmp_path / "bad.toml").write_text(toml)
    line = _error_line(_invoke("build", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "out")))
    assert "bad.toml: " in line
    for w in words:
        assert w in line, line
    assert not (tmp_path / "out").exists()


def test_build_missing_config_file(tmp_path: Path) -> None:
    line = _error_line(run_cli("build", str(tmp_path / "absent.toml"), "--out", str(tmp_path / "out")))
    assert "absent.toml" in line and "not found" in line


def test_status_json(built: Path) -> None:
    res = run_cli("status", str(built), "--json", "--failures")
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert list(doc) == ["numbers", "squares", "total"]  # DAG order
    assert doc["numbers"]["planned"] == 5 and doc["numbers"]["units"] == {"ok": 4, "failed": 1}
    assert doc["squares"]["units"] == {"ok": 4} and doc["total"]["units"] == {"ok": 1}
    assert doc["numbers"]["stale"] == 0 and doc["squares"]["items"] == {"ok": 4}
    [failure] = doc["numbers"]["failures"]
    assert failure["unit_id"] == "n000002" and failure["error_class"] == "ValueError"


def test_status_table_and_empty_root(built: Path, tmp_path: Path) -> None:
    res = _invoke("status", str(built))
    assert res.returncode == 0
    for word in ("numbers", "squares", "total", "n000002", "told to fail"):
        assert word in res.stdout
    (tmp_path / "empty").mkdir()
    assert "no build found" in _error_line(_invoke("status", str(tmp_path / "empty")))
    assert "folder not found" in _error_line(_invoke("status", str(tmp_path / "absent")))


def test_verify_and_compact(tmp_path: Path) -> None:
    root = tmp_path / "root"
    build(numbers_config(4), root)
    res = run_cli("verify", str(root))
    assert res.returncode == 0, res.stderr
    digest = re.search(r"^digest ([0-9a-f]{64})$", res.stdout, re.M).group(1)
    assert digest == verify(Store(str(root))).digest
    assert res.stdout.strip().splitlines()[-1] == "clean"
    res = _invoke("compact", str(root))
    assert "numbers: merged 4 part file(s)" in res.stdout and "total: merged 1 part file(s)" in res.stdout
    assert len(list((root / "manifests" / "numbers").iterdir())) == 1
    after = verify(Store(str(root)))
    assert after.clean and after.digest == digest


# -- user errors: one line, exit status 2, no traceback ------------------------------------------
def _no_traceback(res) -> None:
    text = (res.stdout or "") + (res.stderr or "")
    assert "Traceback" not in text and "╭" not in text, text
    exc = getattr(res, "exception", None)
    assert exc is None or isinstance(exc, SystemExit), repr(exc)


@pytest.fixture(scope="module")
def error_inputs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A config, a tiny dataset, a junk file and a torch file of another network, for the error cases."""
    import torch

    from train_fixtures import write_dataset

    d = tmp_path_factory.mktemp("errors")
    (d / "ok.toml").write_text('preset = "smoke"\n[train]\nbatch_size = 2\nthreads = 1\n')
    (d / "no_hdri.toml").write_text('preset = "smoke"\n[panoramas]\nhdri_dir = "no/such/folder"\n')
    (d / "bad_kind.toml").write_text('preset = "smoke"\n[cluster]\nkind = "bogus"\n')
    (d / "bad_shape.toml").write_text('[train]\nimage_size = [320, 240]\n')
    (d / "junk.pth").write_bytes(b"this is not a torch file\n" * 8)
    torch.save({"conv.weight": torch.zeros(3, 3)}, d / "other_net.pth")
    write_dataset(d / "ds", n_images=2, probes_per_image=2, n_val=1)
    write_image = __import__("svlight.train.image_io", fromlist=["write_exr"]).write_exr
    write_image(str(d / "img.exr"), __import__("numpy").full((24, 32, 3), 0.5, "float32"))
    return d


ERROR_CASES = {
    "unknown --until stage": (["build", "{d}/ok.toml", "--out", "{d}/o", "--until", "render_cam"],
                              ["--until", "unknown stage 'render_cam'", "render_camera"]),
    "unknown --only stage": (["smoke", "--out", "{d}/o", "--only", "nope"], ["--only", "unknown stage 'nope'"]),
    "unknown cluster kind": (["build", "{d}/ok.toml", "--out", "{d}/o", "--cluster", "bogus"],
                             ["--cluster", "'bogus'", "slurm"]),
    "unknown cluster kind in the config": (["build", "{d}/bad_kind.toml", "--out", "{d}/o"], ["cluster.kind", "bogus"]),
    "negative workers": (["build", "{d}/ok.toml", "--out", "{d}/o", "--workers", "-3"], ["--workers", "0"]),
    "missing hdri_dir": (["build", "{d}/no_hdri.toml", "--out", "{d}/o"],
                         ["panoramas.hdri_dir", "no/such/folder", "folder not found"]),
    "status of a missing folder": (["status", "{d}/absent"], ["absent: folder not found"]),
    "verify of a missing folder": (["verify", "{d}/absent"], ["absent: folder not found"]),
    "gc of a missing folder": (["gc", "{d}/absent"], ["absent: folder not found"]),
    "compact of a missing folder": (["compact", "{d}/absent"], ["absent: folder not found"]),
    "report of a missing folder": (["report", "{d}/absent", "--out", "{d}/rep"], ["absent: folder not found"]),
    "train on a missing dataset": (["train", "{d}/absent", "--out", "{d}/run"], ["absent: dataset not found"]),
    "evaluate a missing run": (["evaluate", "{d}/absent", "{d}/ds"], ["absent: run folder not found"]),
    "predict with a missing image": (["predict", "{d}/junk.pth", "{d}/absent.exr", "--at", "1,1"],
                                     ["absent.exr: image not found"]),
    "predict at a bad pixel spec": (["predict", "{d}/junk.pth", "{d}/img.exr", "--at", "one"], ["--at must be U,V"]),
    "bad device": (["train", "{d}/ds", "--out", "{d}/run", "--device", "gpu"], ["--device", "'gpu'"]),
    "model input size in the config": (["train", "{d}/ds", "--out", "{d}/run", "--config", "{d}/bad_shape.toml"],
                                       ["train.image_size", "[341, 256]"]),
    "weights file that is not torch": (["train", "{d}/ds", "--out", "{d}/run", "--config", "{d}/ok.toml",
                                        "--pretrained", "{d}/junk.pth"],
                                       ["junk.pth", "not a torchvision densenet121 state dict"]),
    "weights of another network": (["train", "{d}/ds", "--out", "{d}/run", "--config", "{d}/ok.toml",
                                    "--pretrained", "{d}/other_net.pth"],
                                   ["other_net.pth", "not a torchvision densenet121 state dict"]),
    "checkpoint file that is not torch": (["predict", "{d}/junk.pth", "{d}/img.exr", "--at", "1,1"],
                                          ["junk.pth", "not"]),
    "evaluate with a checkpoint that is not torch": (["evaluate", "{d}/junk.pth", "{d}/ds"], ["junk.pth", "not"]),
}


@pytest.mark.parametrize("case", list(ERROR_CASES))
def test_user_errors_are_one_line(error_inputs: Path, case: str) -> None:
    args, words = ERROR_CASES[case]
    res = _invoke(*(a.format(d=error_inputs) for a in args))
    _no_traceback(res)
    line = _error_line(res)
    assert line.startswith("error: "), line
    for w in words:
        assert w in line, line
    assert not (error_inputs / "o").exists()  # no build was started


def test_user_error_in_a_fresh_process(tmp_path: Path) -> None:
    (tmp_path / "ok.toml").write_text('preset = "smoke"\n')
    res = run_cli("build", "ok.toml", "--out", "o", "--until", "render_cam", cwd=tmp_path)
    _no_traceback(res)
    assert "unknown stage 'render_cam'" in _error_line(res)


def test_version_and_help() -> None:
    from svlight import __version__

    res = _invoke("--version")
    assert res.returncode == 0 and res.stdout.strip() == f"svlight {__version__}"
    train_help = _invoke("train", "--help").stdout
    assert "[train]" in train_help and "config.json" in train_help  # markup does not eat the section name
    build_help = _invoke("build", "--help").stdout
    assert "[cluster]" in build_help and "render_camera" in build_help and "slurm" in build_help


def test_stage_names_in_help_are_the_registry() -> None:
    from svlight.cli import STAGE_NAMES
    from svlight.stages.registry import STAGES

    assert STAGE_NAMES == tuple(s.name for s in STAGES)


def test_output_is_not_wrapped_into_a_pipe(built: Path) -> None:
    res = _invoke("status", str(built))
    lines = res.stdout.splitlines()
    assert max(map(len, lines)) > 100  # the legend line and a wide table stay whole
    assert any(line.startswith("units: ") and line.endswith("units of older configs") for line in lines)
