"""The guarded config view: a stage reads exactly the keys it declares (declared = keyed = read)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Iterable

import pytest

from pipeline_helpers import build, numbers_config
from svlight.pipeline.config_view import ConfigView, UndeclaredConfigError
from svlight.pipeline.errors import BuildError
from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.pipeline.testing import STAGES
from svlight.stages.registry import STAGES as REAL_STAGES
from svlight.storage.manifest_query import current_table
from svlight.storage.manifest_io import read_stage
from svlight.storage.store import Store

pytestmark = pytest.mark.filterwarnings("ignore:fs .* was not created with `asynchronous=True`")


def test_declared_sections_and_fields_read_through() -> None:
    cfg = numbers_config(3)
    view = ConfigView(cfg, "demo", ("scenes", "cameras.height_m"))
    assert view.scenes is cfg.scenes and view.scenes.n_houses == 3
    assert view.cameras.height_m == cfg.cameras.height_m


@pytest.mark.parametrize("read, key", [
    (lambda v: v.lights, "lights"),  # a whole section not declared
    (lambda v: v.cameras.fov_deg, "cameras.fov_deg"),  # a field beside the declared one
    (lambda v: v.render.variant, "render"),  # engine settings are the engine's, not a stage's
])
def test_undeclared_reads_raise_naming_stage_and_key(read, key: str) -> None:
    view = ConfigView(numbers_config(3), "demo", ("scenes", "cameras.height_m"))
    with pytest.raises(UndeclaredConfigError) as err:
        read(view)
    assert f"stage 'demo' read config key '{key}'" in str(err.value)


def test_typos_are_attribute_errors_and_the_view_is_read_only() -> None:
    view = ConfigView(numbers_config(3), "demo", ("cameras.height_m",))
    with pytest.raises(AttributeError, match="no section"):
        view.camras
    with pytest.raises(AttributeError, match="no key 'hieght_m'"):
        view.cameras.hieght_m
    with pytest.raises(AttributeError, match="read-only"):
        view.cameras = None


@pytest.mark.parametrize("declared, message", [(("nosuch",), "no section"), (("cameras.nosuch",), "no key")])
def test_a_declaration_of_a_missing_key_is_refused(declared: tuple[str, ...], message: str) -> None:
    with pytest.raises(BuildError, match=message):
        ConfigView(numbers_config(1), "demo", declared)


@pytest.mark.parametrize("stage", REAL_STAGES, ids=lambda s: s.name)
def test_every_real_stage_declares_keys_that_exist(stage: Stage) -> None:
    ConfigView(numbers_config(1), stage.name, stage.config)


# -- the guard in a real build ---------------------------------------------------------
def _run_squares_reading_lights(ctx: UnitContext) -> list[dict[str, Any]]:
    """squares, but the unit also reads a key its stage does not declare (lights.window_scale)."""
    v = ctx.params["value"] * ctx.config.lights.window_scale
    return [{"square": int(v * v)}]


def _plan_numbers_reading_cameras(ctx: PlanContext) -> Iterable[UnitSpec]:
    for i in range(ctx.config.scenes.n_houses + int(ctx.config.cameras.per_room)):
        yield UnitSpec(unit_id=f"n{i:06d}", params={"i": i})


UNDECLARED_RUN = (STAGES[0], dataclasses.replace(STAGES[1], run=_run_squares_reading_lights), STAGES[2])
UNDECLARED_PLAN = (dataclasses.replace(STAGES[0], plan=_plan_numbers_reading_cameras), *STAGES[1:])
DECLARED_RUN = (STAGES[0], dataclasses.replace(STAGES[1], run=_run_squares_reading_lights,
                                               config=("build", "lights.window_scale")), STAGES[2])


def test_a_unit_reading_an_undeclared_key_fails(tmp_path: Path) -> None:
    report = build(numbers_config(3), tmp_path, registry="test_pipeline_config_view:UNDECLARED_RUN")
    assert report.exit_code == 1
    rows = read_stage(Store(str(tmp_path)), "squares").to_pylist()
    assert len(rows) == 3 and {r["status"] for r in rows} == {"failed"}
    assert {r["error_class"] for r in rows} == {"UndeclaredConfigError"}
    assert "stage 'squares' read config key 'lights'" in rows[0]["error_message"]


def test_declaring_the_key_makes_the_same_unit_pass_and_keys_it(tmp_path: Path) -> None:
    report = build(numbers_config(3), tmp_path / "a", registry="test_pipeline_config_view:DECLARED_RUN")
    assert report.exit_code == 0
    scale = numbers_config(3).lights.window_scale
    squares = current_table(Store(str(tmp_path / "a")), "squares")
    assert sorted(squares["square"].to_pylist()) == sorted(int((i * scale) ** 2) for i in range(3))
    # The declared key is in the unit key: another value re-runs exactly this stage and below.
    changed = build(numbers_config(3, lights={"window_scale": scale + 1}), tmp_path / "a",
                    registry="test_pipeline_config_view:DECLARED_RUN")
    assert {s.name: s.submitted for s in changed.stages} == {"numbers": 0, "squares": 3, "total": 1}


def test_a_plan_reading_an_undeclared_key_stops_the_build(tmp_path: Path) -> None:
    with pytest.raises(UndeclaredConfigError, match="stage 'numbers' read config key 'cameras'"):
        build(numbers_config(3), tmp_path, registry="test_pipeline_config_view:UNDECLARED_PLAN")
    assert not (tmp_path / "manifests" / "numbers").exists()


def test_rendering_stages_need_no_config_of_their_own_for_the_variant() -> None:
    """The variant is the engine's setting: no real stage declares [render], yet six of them render."""
    assert sum(s.renders for s in REAL_STAGES) == 6
    assert not any(c.split(".")[0] == "render" for s in REAL_STAGES for c in s.config)

