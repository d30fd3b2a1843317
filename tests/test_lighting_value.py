"""A lights unit's stored output as one Lighting value; window_scale applied in one place; no loose arguments."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest
from render_scenes import lit_room

from svlight.lighting.normalisation import REFERENCE_E
from svlight.lighting.value import Environment, Lighting, lighting_from_unit, own_sky, window_sky_scale

SVLIGHT = Path(__file__).resolve().parents[1] / "svlight"


def test_window_scale_is_applied_as_the_lights_stage_always_did() -> None:
    # Bit for bit, or every lights digest would move: the stored scale is window_scale * factor, the
    # pilot's window_scale / REFERENCE_E (a division: 45 * (1 / 300) is not 45 / 300 in floats).
    assert 45.0 * (1.0 / REFERENCE_E) != 45.0 / REFERENCE_E
    for window_scale in (13.0, 30.0, 45.0, 77.0):
        for factor in (1.0, 0.0123, 3.7e-4):
            assert window_sky_scale(window_scale, factor) == window_scale * factor
        assert window_sky_scale(window_scale, emitters_at=REFERENCE_E) == window_scale / REFERENCE_E


def _attrs(**kw):
    base = {"rotation_deg": 0.0, "removed_emitters": [], "window_scale": 13.0, "panorama_key": "",
            "environment_scale": 0.0, "calibration": {}}
    return {**base, **kw}


def test_a_pool_panorama_unit() -> None:
    room = lit_room()
    scales = np.linspace(100, 500, len(room.shapes)).astype(np.float32)
    sky = np.ones((4, 8, 3), np.float32)
    lit = lighting_from_unit(room, scales, _attrs(panorama_key="k" * 32, rotation_deg=123.5, window_scale=0.37,
                                                  removed_emitters=[3]), sky)
    assert lit.environment == Environment(kind="latlong", rotation_deg=123.5, scale=0.37, source="k" * 32)
    assert lit.environment.data is not None and np.array_equal(lit.environment.data, sky)
    assert lit.removed_emitters == frozenset({3}) and lit.shape_scales(len(room.shapes))[3] == 0.0
    assert np.array_equal(lit.shape_scales(len(room.shapes))[4:], scales[4:].astype(np.float64))
    assert not lit.portals  # a render setting (probes.portals), switched on by the render that wants it
    with pytest.raises(ValueError, match="names panorama"):
        lighting_from_unit(room, scales, _attrs(panorama_key="k" * 32))
    with pytest.raises(ValueError, match=f"2 emission scales for {len(room.shapes)} shapes"):
        lighting_from_unit(room, scales[:2], _attrs())


def test_a_source_sky_takes_its_unit_scale_and_old_units_keep_it() -> None:
    room = lit_room()
    room.environment = {"type": "constant", "radiance": [0.5, 0.5, 0.5], "to_world": np.eye(4).tolist()}
    ones = np.ones(len(room.shapes), np.float32)
    lit = lighting_from_unit(room, ones, _attrs(environment_scale=42.0))
    assert lit.environment == own_sky(room).scaled(42.0) and lit.environment.scale == 42.0
    old = _attrs()
    del old["environment_scale"]  # a unit written before normalisation existed
    assert lighting_from_unit(room, ones, old).environment.scale == 1.0
    room.environment = None
    assert lighting_from_unit(room, ones, _attrs()).environment is None


LOOSE = {"emission_scale", "environment", "portals", "removed"}
# Where these names are no forwarding: the portal geometry works on the windows that are left (its own
# input); the value's own module; the stored array the value is rebuilt from; the lights stage's removed
# emitters, from which it builds the pilot's Lighting.
OWN_INPUT = {"mitsuba/portals.py", "mitsuba/portal_emitter.py", "mitsuba/lighting_spec.py"}
PRODUCERS = {("lighting/value.py", "lighting_from_unit"), ("stages/lights.py", "_normalise")}


def _typed_sky(arg: ast.arg) -> bool:
    """An ``environment`` parameter annotated with the typed ``Environment`` (not an untyped dict)."""
    return arg.annotation is not None and "Environment" in ast.unparse(arg.annotation)


def loose_lighting_parameters(source: str, producers: set[str] = frozenset()) -> list[str]:
    """Functions in ``source`` (but ``producers``) that take a lighting setting as its own parameter, and
    calls that pass one by keyword."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name not in producers:
            a = node.args
            args = [p for p in (*a.posonlyargs, *a.args, *a.kwonlyargs)
                    if p.arg in LOOSE and not (p.arg == "environment" and _typed_sky(p))]
            found += [f"{node.name}({p.arg})" for p in args]
        if isinstance(node, ast.Call):
            # environment= builds a Lighting or a record (typed or ingested data), not a forwarded setting.
            found += [f"call with {k.arg}=" for k in node.keywords if k.arg in LOOSE - {"environment"}]
    return found


def test_the_guard_finds_loose_lighting_arguments() -> None:
    old = ("def render(record, *, emission_scale=None, removed=(), environment: dict | None = None):\n"
           "    return build(record, portals=True)\n"
           "def sky(environment: Environment) -> dict:\n    return {}\n")
    assert loose_lighting_parameters(old) == ["render(emission_scale)", "render(removed)", "render(environment)",
                                              "call with portals="]


def test_no_function_forwards_lighting_arguments_one_by_one() -> None:
    hits = {}
    for path in sorted(SVLIGHT.rglob("*.py")):
        rel = path.relative_to(SVLIGHT).as_posix()
        producers = {name for file, name in PRODUCERS if file == rel}
        if rel not in OWN_INPUT and (found := loose_lighting_parameters(path.read_text(), producers)):
            hits[rel] = found
    assert hits == {}
