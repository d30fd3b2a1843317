"""Stage contract: what keys a unit, beyond the stage's own version and config slice."""

from __future__ import annotations

import dataclasses

import pyarrow as pa
from pipeline_helpers import numbers_config

from svlight.mitsuba import integrators
from svlight.pipeline.runner import plan_stage
from svlight.pipeline.stage import PlanContext, Stage, UnitSpec
from svlight.stages.render_camera import STAGE as RENDER_CAMERA
from svlight.stages.render_probes import STAGE as RENDER_PROBES


def _stage(code_versions=None) -> Stage:
    return Stage("probe", 1, (), ("probes",), "unit", pa.schema([]),
                 lambda ctx: [UnitSpec(unit_id=f"u{i}", inputs={}) for i in range(3)], lambda ctx: [],
                 code_versions=code_versions)


def _keys(stage: Stage, **sections) -> set[str]:
    config = numbers_config(3, **sections)
    return set(plan_stage(stage, PlanContext(config, None, lambda name: None, stage), config))


def test_code_versions_key_only_the_units_that_ran_that_code() -> None:
    plain = _keys(_stage())
    assert _keys(_stage(lambda cslice: {})) == plain  # nothing to add: every key as it was
    v1 = _keys(_stage(lambda cslice: {"own": 1}))
    v2 = _keys(_stage(lambda cslice: {"own": 2}))
    assert v1.isdisjoint(plain) and v2.isdisjoint(v1)
    # Selected by the config slice: only the config that runs the code is keyed on its version.
    by_integrator = _stage(lambda cslice: integrators.integrator_code_versions(cslice["probes"]["integrator"]))
    assert _keys(by_integrator) == plain  # the default integrator is Mitsuba's
    assert _keys(by_integrator, probes={"integrator": "bdpt"}) != _keys(_stage(), probes={"integrator": "bdpt"})


def test_render_stages_key_bdpt_units_on_its_version(monkeypatch) -> None:
    """A change to the project's own BDPT re-keys the render units that used it, and no others."""
    for stage, section in ((RENDER_PROBES, "probes"), (RENDER_CAMERA, "camera_render")):
        probe = dataclasses.replace(_stage(stage.code_versions), config=(section,))
        auto, bdpt = _keys(probe), _keys(probe, **{section: {"integrator": "bdpt"}})
        monkeypatch.setitem(integrators.OWN_INTEGRATOR_VERSIONS, "bdpt", 99)
        assert _keys(probe) == auto
        assert _keys(probe, **{section: {"integrator": "bdpt"}}).isdisjoint(bdpt)
        monkeypatch.undo()
