"""Small Mitsuba scenes for the BDPT tests and benchmark (built with optimize=False)."""

from __future__ import annotations

from typing import Any

import mitsuba as mi

# Faces of a probe cubemap: (looks along, up) in the probe frame (up = -image down).
CUBE_FACES = (
    ((1, 0, 0), (0, 1, 0)),
    ((-1, 0, 0), (0, 1, 0)),
    ((0, 1, 0), (0, 0, 1)),
    ((0, -1, 0), (0, 0, -1)),
    ((0, 0, 1), (0, 1, 0)),
    ((0, 0, -1), (0, 1, 0)),
)


def _film(width: int, height: int) -> dict[str, Any]:
    return {"type": "hdrfilm", "width": width, "height": height, "pixel_format": "rgb", "rfilter": {"type": "box"}}


def perspective(origin, target, res: int, fov: float = 60.0, up=(0, 1, 0)) -> dict[str, Any]:
    return {
        "type": "perspective",
        "fov": fov,
        "to_world": mi.ScalarTransform4f().look_at(origin=list(origin), target=list(target), up=list(up)),
        "film": _film(res, res),
        "sampler": {"type": "independent", "sample_count": 4},
    }


def cubemap_sensor(position, res: int) -> dict[str, Any]:
    """A ``batch`` sensor of six 90° perspective faces: film 6·res × res, box filter."""
    sensor: dict[str, Any] = {
        "type": "batch",
        "film": _film(6 * res, res),
        "sampler": {"type": "independent", "sample_count": 4},
    }
    p = list(position)
    for i, (fwd, up) in enumerate(CUBE_FACES):
        target = [p[k] + fwd[k] for k in range(3)]
        sensor[f"face{i}"] = {
            "type": "perspective",
            "fov": 90.0,
            "to_world": mi.ScalarTransform4f().look_at(origin=p, target=target, up=list(up)),
        }
    return sensor


def _diffuse(rho) -> dict[str, Any]:
    value = [rho] * 3 if isinstance(rho, (int, float)) else list(rho)
    return {"type": "diffuse", "reflectance": {"type": "rgb", "value": value}}


def _rect(center, scale, rotate: tuple[tuple[float, float, float], float] | None, bsdf, emission=None):
    """A rectangle (local ±1 in x, y, normal +z) scaled, rotated and moved into place."""
    t = mi.ScalarTransform4f().translate(list(center))
    if rotate is not None:
        t = t @ mi.ScalarTransform4f().rotate(list(rotate[0]), rotate[1])
    t = t @ mi.ScalarTransform4f().scale([scale[0], scale[1], 1.0])
    shape: dict[str, Any] = {"type": "rectangle", "to_world": t, "bsdf": bsdf}
    if emission is not None:
        shape["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": list(emission)}}
    return shape


def _box(center, half, bsdf, flip: bool = False) -> dict[str, Any]:
    t = mi.ScalarTransform4f().translate(list(center)) @ mi.ScalarTransform4f().scale(list(half))
    return {"type": "cube", "to_world": t, "bsdf": bsdf, "flip_normals": flip}


def _scene(integrator: dict[str, Any], sensor: dict[str, Any], shapes: dict[str, Any]) -> mi.Scene:
    return mi.load_dict({"type": "scene", "integrator": integrator, "sensor": sensor, **shapes}, optimize=False)


def furnace(integrator: dict[str, Any], rho: float = 0.5, le: float = 1.0, res: int = 8) -> mi.Scene:
    """Closed cube, every wall diffuse ρ and emitting Le: radiance Le / (1 − ρ) everywhere."""
    box = _box((0, 0, 0), (1, 1, 1), _diffuse(rho), flip=True)
    box["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": [le] * 3}}
    sensor = perspective((0.2, 0.1, 0.5), (-0.3, -0.2, -1.0), res, fov=70.0)
    return _scene(integrator, sensor, {"box": box})


def _cornell_shapes() -> dict[str, Any]:
    return {
        "room": _box((0, 0, 0), (1, 1, 1), _diffuse(0.6), flip=True),
        "light": _rect((0, 0.98, 0), (0.25, 0.25), ((1, 0, 0), 90.0), _diffuse(0.0), emission=(15.0, 15.0, 15.0)),
        "block": _box((0.3, -0.6, -0.2), (0.25, 0.4, 0.25), _diffuse((0.7, 0.4, 0.3))),
        "left": _rect((-0.99, 0, 0), (1, 1), ((0, 1, 0), 90.0), _diffuse((0.7, 0.2, 0.2))),
    }


def cornell(integrator: dict[str, Any], res: int = 8, glossy: bool = False) -> mi.Scene:
    """Closed box with a small ceiling area light, a block and a red wall.

    ``glossy``: the block becomes a rough gold conductor and a rough-plastic ball is added.
    """
    sensor = perspective((0, 0, 0.95), (0, -0.1, -1), res, fov=65.0)
    shapes = _cornell_shapes()
    if glossy:
        shapes["block"]["bsdf"] = {"type": "roughconductor", "alpha": 0.3, "material": "Au"}
        shapes["ball"] = {
            "type": "sphere",
            "center": [-0.4, -0.6, -0.3],
            "radius": 0.3,
            "bsdf": {"type": "roughplastic", "alpha": 0.2},
        }
    return _scene(integrator, sensor, shapes)


def _window_room_shapes(rho: float = 0.6) -> dict[str, Any]:
    """Room [-1, 1]³ closed except a window hole in the +X wall (y ∈ [0, 0.6], z ∈ [−0.3, 0.3])."""
    d = _diffuse(rho)
    to_minus_x = ((0, 1, 0), -90.0)  # local x -> world z, local y -> world y
    return {
        "floor": _rect((0, -1, 0), (1, 1), ((1, 0, 0), -90.0), d),
        "ceiling": _rect((0, 1, 0), (1, 1), ((1, 0, 0), 90.0), d),
        "back": _rect((0, 0, -1), (1, 1), None, d),
        "front": _rect((0, 0, 1), (1, 1), ((0, 1, 0), 180.0), d),
        "left": _rect((-1, 0, 0), (1, 1), ((0, 1, 0), 90.0), d),
        # +X wall around the hole: below, above, and the two sides.
        "w_below": _rect((1, -0.5, 0), (1, 0.5), to_minus_x, d),
        "w_above": _rect((1, 0.8, 0), (1, 0.2), to_minus_x, d),
        "w_side_a": _rect((1, 0.3, -0.65), (0.35, 0.3), to_minus_x, d),
        "w_side_b": _rect((1, 0.3, 0.65), (0.35, 0.3), to_minus_x, d),
    }


# The window hole of _window_room_shapes as two triangles (for portals).
WINDOW_TRIANGLES = (
    ((1.0, 0.0, -0.3), (1.0, 0.0, 0.3), (1.0, 0.6, 0.3)),
    ((1.0, 0.0, -0.3), (1.0, 0.6, 0.3), (1.0, 0.6, -0.3)),
)


def sun_sky(h: int = 32) -> Any:
    """A latlong sky of radiance 1 with a small bright sun that shines in through the window."""
    import numpy as np

    from svlight.mitsuba.envmap import environment_emitter_dict

    data = np.ones((h, 2 * h, 3), np.float32)
    row, col = int(h * 70 / 180), 2 * h // 4 + 1  # ~20° above the horizon, towards +X
    data[row - 1 : row + 1, col - 1 : col + 1] = 300.0
    from svlight.mitsuba.lighting_spec import Environment

    return environment_emitter_dict(Environment(kind="latlong", data=data))


def window_room(
    integrator: dict[str, Any],
    res: int = 8,
    env: str = "constant",
    pane: bool = False,
    portals: bool = False,
    probe: bool = False,
) -> mi.Scene:
    """Room lit only through a small window by an environment.

    ``env``: "constant", "sunsky" (sky only, Y-up), "sun" (``sun_sky``) or the path of a
    latlong HDR file (``envmap``); ``pane``: a ``thindielectric`` pane fills the window;
    ``portals``: the environment is sampled through the window (``portal_emitter``);
    ``probe``: a cubemap probe (``batch`` sensor) in the room instead of the camera.
    """
    shapes = _window_room_shapes()
    if env == "constant":
        shapes["env"] = {"type": "constant", "radiance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}}
    elif env == "sunsky":
        shapes["env"] = {
            "type": "sunsky",
            "sun_scale": 0.0,
            "to_world": mi.ScalarTransform4f().rotate([1, 0, 0], -90.0),
        }
    elif env == "sun":
        shapes["env"] = sun_sky()
    else:
        shapes["env"] = {"type": "envmap", "filename": env}
    if portals:
        from svlight.mitsuba.portal_emitter import portal_environment

        shapes["env"] = portal_environment(shapes["env"], WINDOW_TRIANGLES, far=10.0)
    if pane:
        shapes["pane"] = _rect((1.0, 0.3, 0), (0.3, 0.3), ((0, 1, 0), -90.0), {"type": "thindielectric"})
    if probe:
        sensor = cubemap_sensor((-0.2, -0.3, 0.1), res)
    else:
        sensor = perspective((-0.8, -0.2, 0.8), (1.0, -0.3, -0.6), res, fov=70.0)
    return _scene(integrator, sensor, shapes)


def _table_room_shapes() -> dict[str, Any]:
    return {
        "room": _box((0, 0, 0), (1.5, 1.2, 1.5), _diffuse(0.6), flip=True),
        "light": _rect((0, 1.18, 0), (0.3, 0.3), ((1, 0, 0), 90.0), _diffuse(0.0), emission=(20.0, 20.0, 20.0)),
        "table_top": _box((0, -0.45, 0), (0.6, 0.03, 0.45), _diffuse(0.5)),
        "leg_a": _box((0.55, -0.85, 0.4), (0.03, 0.37, 0.03), _diffuse(0.5)),
        "leg_b": _box((-0.55, -0.85, 0.4), (0.03, 0.37, 0.03), _diffuse(0.5)),
        "leg_c": _box((0.55, -0.85, -0.4), (0.03, 0.37, 0.03), _diffuse(0.5)),
        "leg_d": _box((-0.55, -0.85, -0.4), (0.03, 0.37, 0.03), _diffuse(0.5)),
    }


def probe_under_table(integrator: dict[str, Any], res: int = 8) -> mi.Scene:
    """Cubemap probe (``batch`` sensor) under a table in a room lit by a ceiling light."""
    return _scene(integrator, cubemap_sensor((0.1, -0.9, 0.05), res), _table_room_shapes())


def probe_in_cornell(integrator: dict[str, Any], res: int = 8) -> mi.Scene:
    """Cubemap probe in the middle of the Cornell box (for fast batch-sensor checks)."""
    return _scene(integrator, cubemap_sensor((-0.2, 0.1, 0.3), res), _cornell_shapes())


def open_bright_room(integrator: dict[str, Any], res: int = 8) -> mi.Scene:
    """An open-topped bright room under a constant sky: most light is one bounce away."""
    d = _diffuse(0.8)
    shapes = {
        "floor": _rect((0, -1, 0), (2, 2), ((1, 0, 0), -90.0), d),
        "back": _rect((0, 0, -2), (2, 1), None, d),
        "left": _rect((-2, 0, 0), (2, 1), ((0, 1, 0), 90.0), d),
        "env": {"type": "constant", "radiance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}},
    }
    sensor = perspective((1.0, 0.0, 1.5), (-0.5, -0.5, -1.0), res, fov=70.0)
    return _scene(integrator, sensor, shapes)


def separated_panels(integrator: dict[str, Any], res: int = 8, pane: bool = False, wide_light: bool = False
                     ) -> mi.Scene:
    """Floor, a hovering back panel and a ceiling light, no two surfaces closer than 0.2 m.

    Every unweighted strategy then has a bounded geometry term, hence finite variance,
    which the per-strategy tests need (closed boxes have corners where 1/d² diverges).
    ``wide_light``: the light 1.2 m wide instead of 0.6 (same power), so that hitting it by chance
    (s = 0) carries a real share of the MIS weights; ``pane``: a horizontal ``thindielectric``
    sheet 0.2 m under the light, wider than it, so all light leaves through the glass.
    """
    half, radiance = (0.6, 2.5) if wide_light else (0.3, 10.0)
    shapes = {
        "floor": _rect((0, -1, 0), (1.2, 1.2), ((1, 0, 0), -90.0), _diffuse(0.7)),
        "panel": _rect((0, 0, -1), (1.0, 0.7), None, _diffuse((0.7, 0.3, 0.2))),
        "light": _rect((0, 0.9, 0), (half, half), ((1, 0, 0), 90.0), _diffuse(0.0), emission=(radiance,) * 3),
    }
    if pane:
        shapes["pane"] = _rect((0, 0.7, 0), (half + 0.3, half + 0.3), ((1, 0, 0), 90.0), {"type": "thindielectric"})
    sensor = perspective((0, 0.1, 2.0), (0, -0.5, -1.0), res, fov=55.0)
    return _scene(integrator, sensor, shapes)
