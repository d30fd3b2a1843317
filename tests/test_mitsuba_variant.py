"""Variant choice and activation."""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import pytest

from svlight.mitsuba import variant as variant_mod


def test_auto_picks_a_working_variant_and_explicit_choices_are_kept():
    chosen = variant_mod.choose_variant("auto")
    assert chosen in ("cuda_ad_rgb", "llvm_ad_rgb", "scalar_rgb") and variant_mod.variant_works(chosen)
    assert variant_mod.choose_variant("scalar_rgb") == "scalar_rgb"
    with pytest.raises(ValueError, match="not available"):
        variant_mod.choose_variant("no_such_variant")


def test_falls_back_to_scalar_with_advice_when_no_jit_backend_works(monkeypatch):
    monkeypatch.setattr(variant_mod, "variant_works", lambda v: v == "scalar_rgb")
    with pytest.warns(UserWarning, match="libllvm19"):
        assert variant_mod.choose_variant("auto") == "scalar_rgb"
    with pytest.warns(UserWarning) as record:
        assert variant_mod.choose_variant("llvm_ad_rgb") == "scalar_rgb"
    messages = [str(w.message) for w in record]
    assert "does not run here" in messages[0] and "libllvm19" in messages[1]


def test_activate_sets_variant_and_threads():
    before_variant, before_threads = mi.variant(), dr.thread_count()
    try:
        assert variant_mod.activate("scalar_rgb", threads=1) == "scalar_rgb"
        assert mi.variant() == "scalar_rgb" and dr.thread_count() == 1
    finally:
        if before_variant:
            mi.set_variant(before_variant)
        dr.set_thread_count(before_threads)


def test_jit_only_settings_are_refused_in_one_line_when_only_scalar_runs(monkeypatch):
    assert variant_mod.jit_only_settings("path", "path", False) == []
    settings = variant_mod.jit_only_settings("bdpt", "path", True)
    assert settings == ["camera_render.integrator = 'bdpt'", "probes.portals = true"]

    def no_probe(_v):  # settings the scalar path runs need no probe at all
        raise AssertionError("probed")

    monkeypatch.setattr(variant_mod, "variant_works", no_probe)
    assert variant_mod.scalar_refusal("auto", []) is None
    monkeypatch.setattr(variant_mod, "variant_works", lambda v: v == "scalar_rgb")
    with pytest.warns(UserWarning, match="DRJIT_LIBLLVM_PATH"):
        line = variant_mod.scalar_refusal("auto", settings)
    assert line is not None and "\n" not in line
    assert line.startswith("camera_render.integrator = 'bdpt', probes.portals = true needs the llvm_ad_rgb")
    assert "libllvm19" in line and "DRJIT_LIBLLVM_PATH" in line
    assert "render.variant = 'scalar_rgb'" in variant_mod.scalar_refusal("scalar_rgb", settings)
    monkeypatch.setattr(variant_mod, "variant_works", lambda v: True)
    assert variant_mod.scalar_refusal("auto", settings) is None  # llvm works: nothing to refuse


SCALAR_SMOKE = """
import sys
from svlight.cli import app
sys.argv = ["svlight", "build", sys.argv[1], "--out", sys.argv[2], "--cluster", "sync"]
app()
"""


@pytest.mark.slow
def test_the_smoke_dataset_builds_on_scalar_rgb(tmp_path):
    """The fallback a machine without libLLVM >= 16 gets: every stage runs (smoke sizes, fewer samples)."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    from svlight.storage.manifest_query import build_status, dataset_dir
    from svlight.storage.store import Store

    house = Path(__file__).parent / "data" / "two_room_house.toml"
    cfg = tmp_path / "scalar.toml"
    cfg.write_text(f'preset = "smoke"\n[scenes]\npaths = ["{house}"]\n[render]\nvariant = "scalar_rgb"\n'
                   "[camera_render]\nspp = 2\naov_spp = 2\n[probes]\nsampling = \"fixed\"\nspp = 4\n")
    root = tmp_path / "root"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(__file__).parent.parent),
                                                        os.environ.get("PYTHONPATH", "")])}
    res = subprocess.run([sys.executable, "-c", SCALAR_SMOKE, str(cfg), str(root)], capture_output=True, text=True,
                         env=env, timeout=500)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    store = Store(str(root))
    stages = {s.stage: s for s in build_status(store)}
    assert all(not s.units.get("failed") and not s.units.get("pending") for s in stages.values())
    for name in ("panoramas", "lights", "cameras", "render_camera", "probe_sampling", "render_probes", "sh_fit"):
        assert stages[name].units.get("ok", 0) >= 1, name
    card = json.loads(store.read_bytes(f"{dataset_dir(store)}/card.json"))
    assert card["counts"]["train_probes"] > 0
    assert json.loads(store.read_bytes("config.json"))["config"]["render"]["variant"] == "scalar_rgb"


def test_build_refuses_bdpt_on_scalar_as_an_environment_fault_before_any_unit(tmp_path):
    from typer.testing import CliRunner

    from svlight.cli import app

    cfg = tmp_path / "bdpt.toml"
    cfg.write_text('preset = "smoke"\n[scenes]\nsource = "procedural"\nn_houses = 1\n'
                   '[render]\nvariant = "scalar_rgb"\n[camera_render]\nintegrator = "bdpt"\n')
    res = CliRunner().invoke(app, ["build", str(cfg), "--out", str(tmp_path / "root")])
    assert res.exit_code == 3, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: camera_render.integrator = 'bdpt' needs the llvm_ad_rgb")
    assert not (tmp_path / "root" / "manifests").exists()  # nothing ran, nothing recorded
