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
from svlight.pipeline.store import Store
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
