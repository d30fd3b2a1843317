"""Light probes: HDR cubemaps ``[6, n, n, 3]`` and exact depth cubemaps ``[6, n, n]`` (paper §3.2).

A probe sits at ``position`` with axes ``frame`` (3x3, columns = probe x, y, z in world;
the scene camera's frame, docs/conventions.md). The light cubemap is one render of a ``batch``
sensor of the 6 faces; the depth cubemap is ray-cast through the texel centres, so it is
noise-free: the distance in metres along each texel direction, ``far`` where nothing is hit
(e.g. through a window). The depth cubemaps of all probes of a scene are cast in one batch
(``probe_depths``: one preliminary intersection kernel, no surface interactions).

Light is rendered at a fixed spp (``render_probes``), or adaptively (``render_probes_adaptive``):
in rounds of a few spp with distinct seeds until the SH coefficients' estimated relative
error is within tolerance and no round dominates the variance (a heavy tail: then it keeps
sampling; ``svlight.sh.convergence``); the cubemap is the mean of the rounds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mitsuba as mi
import numpy as np

from svlight.geometry.cubemap import texel_directions
from svlight.mitsuba.errors import check_finite
from svlight.mitsuba.integrators import DEFAULT_INTEGRATOR, integrator_dict, resolve_integrator
from svlight.mitsuba.raycast import cast_distances
from svlight.mitsuba.lighting_spec import Lighting
from svlight.mitsuba.scene_builder import NO_CHANGE, build_scene
from svlight.mitsuba.sensors import cubemap_sensor, expand_seeds, film_to_cubemap, mitsuba_seed
from svlight.mitsuba.thin_glass import shadow_passing_shapes
from svlight.sh.convergence import StopRule, round_seed
from svlight.scenes.record import SceneRecord
from svlight.sh.projection import project_cubemap

DEFAULT_FAR_M = 20.0


def probe_depth(
    scene: mi.Scene, position: np.ndarray, frame: np.ndarray, n: int, far: float = DEFAULT_FAR_M
) -> np.ndarray:
    """Distance (m) from ``position`` to the first surface through each texel centre, float32 ``[6, n, n]``."""
    return probe_depths(scene, [(position, frame)], n, far)[0]


def probe_depths(
    scene: mi.Scene, probes: Sequence[tuple[np.ndarray, np.ndarray]], n: int, far: float = DEFAULT_FAR_M
) -> np.ndarray:
    """``probe_depth`` of every (position, frame) in ``probes`` from one batch of rays, float32 ``[P, 6, n, n]``.

    Each ray is cast on its own, so a probe's depth is the same bit for bit alone or in a batch.
    """
    texels = texel_directions(n).reshape(-1, 3)
    if not probes:
        return np.zeros((0, 6, n, n), np.float32)
    origins = np.concatenate([np.broadcast_to(np.asarray(p, np.float64), texels.shape) for p, _ in probes])
    dirs = np.concatenate([texels @ np.asarray(f, np.float64).T for _, f in probes])
    t, hit = cast_distances(scene, origins, dirs)
    return np.where(hit, t, float(far)).reshape(len(probes), 6, n, n).astype(np.float32)


def render_cubemap(
    scene: mi.Scene, sensor: mi.Sensor | int, spp: int, seed: int, integrator: mi.Integrator | None = None
) -> np.ndarray:
    """Render a ``cubemap_sensor`` (an object, or an index into the scene's sensors) -> ``[6, n, n, 3]``."""
    img = mi.render(scene, sensor=sensor, integrator=integrator, seed=mitsuba_seed(seed), spp=int(spp))
    light = film_to_cubemap(np.asarray(img, np.float32)[..., :3])
    return check_finite("probe light", light)


def render_probe(
    scene: mi.Scene,
    position: np.ndarray,
    frame: np.ndarray,
    n: int = 64,
    spp: int = 1024,
    seed: int = 0,
    integrator: str = DEFAULT_INTEGRATOR,
    max_depth: int = -1,
    far: float = DEFAULT_FAR_M,
) -> tuple[np.ndarray, np.ndarray]:
    """One probe in an already loaded scene -> (light ``[6,n,n,3]`` float32, depth ``[6,n,n]`` float32)."""
    sensor = mi.load_dict(cubemap_sensor(position, frame, n, spp, seed))
    if integrator == "auto":  # the loaded scene, not a record: volpath where shadow rays can pass a surface
        integrator = "volpath" if shadow_passing_shapes(scene) else "path"
    integ = mi.load_dict(integrator_dict(integrator, max_depth))
    light = render_cubemap(scene, sensor, spp, seed, integ)
    return light, probe_depth(scene, position, frame, n, far)


@dataclass(frozen=True)
class AdaptiveLight:
    """An adaptively sampled light cubemap with the samples it took and its estimated SH errors."""

    light: np.ndarray  # [6, n, n, 3] float32, the mean of the rounds
    spp: int
    rounds: int
    error_l2: float  # estimated RMS relative L2 error of the SH coefficients of degrees <= 2
    error_l5: float  # ... of degrees <= rule.lmax
    converged: bool  # both errors within tolerance at the rule's confidence (False: stopped at max_spp)
    heavy_tail: bool = False  # a round dominated the variance at some point (svlight.sh.convergence.dominant_round)


def render_cubemap_adaptive(
    scene: mi.Scene, sensor: mi.Sensor | int, seed: int, rule: StopRule, integrator: mi.Integrator | None = None
) -> AdaptiveLight:
    """Render rounds of ``rule.round_spp`` (seeds ``round_seed(seed, r)``) until ``rule.done``."""
    total = None  # float64 sum of the rounds' cubemaps
    coeffs: list[np.ndarray] = []
    heavy = False  # a round dominated the variance after some round (sticky: the estimate was not honest then)
    while not rule.done(np.asarray(coeffs)):
        light = render_cubemap(scene, sensor, rule.round_spp, round_seed(seed, len(coeffs)), integrator)
        total = light.astype(np.float64) if total is None else total + light
        coeffs.append(project_cubemap(light, rule.lmax))
        heavy = heavy or rule.heavy_tailed(np.asarray(coeffs))
    rounds = len(coeffs)
    e2, e5 = rule.errors(np.asarray(coeffs))
    return AdaptiveLight((total / rounds).astype(np.float32), rounds * rule.round_spp, rounds, e2, e5,
                         rule.within(np.asarray(coeffs)), heavy)


def _probe_scene(record: SceneRecord, probes: Sequence[tuple[np.ndarray, np.ndarray]], n: int, spp: int,
                 seeds: Sequence[int], integrator: str, max_depth: int, lighting: Lighting) -> mi.Scene:
    chosen = resolve_integrator(integrator, record, lighting)
    return build_scene(record, lighting, integrator_dict(chosen, max_depth),
                       [cubemap_sensor(p, f, n, spp, s) for (p, f), s in zip(probes, seeds)])


def render_probes(
    record: SceneRecord,
    probes: Sequence[tuple[np.ndarray, np.ndarray]],
    *,
    n: int = 64,
    spp: int = 1024,
    seed: int | Sequence[int] = 0,
    integrator: str = DEFAULT_INTEGRATOR,
    max_depth: int = -1,
    far: float = DEFAULT_FAR_M,
    lighting: Lighting = NO_CHANGE,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """All probes of one image from a single scene load: ``[(light, depth), ...]`` in ``probes`` order.

    ``probes`` holds (position, frame) pairs; ``seed`` is one seed per probe, or an int
    from which probe i gets ``seed + i``. ``lighting.portals``: sample the environment through the
    record's windows (``svlight.mitsuba.portal_emitter``; same expectation, less noise in window-lit rooms).
    """
    seeds = expand_seeds(seed, len(probes))
    scene = _probe_scene(record, probes, n, spp, seeds, integrator, max_depth, lighting)
    lights = [render_cubemap(scene, i, spp, s) for i, s in enumerate(seeds)]
    return list(zip(lights, probe_depths(scene, probes, n, far)))


def render_probes_adaptive(
    record: SceneRecord,
    probes: Sequence[tuple[np.ndarray, np.ndarray]],
    rule: StopRule,
    *,
    n: int = 64,
    seed: int | Sequence[int] = 0,
    integrator: str = DEFAULT_INTEGRATOR,
    max_depth: int = -1,
    far: float = DEFAULT_FAR_M,
    lighting: Lighting = NO_CHANGE,
) -> list[tuple[AdaptiveLight, np.ndarray]]:
    """Like ``render_probes``, each light sampled until ``rule`` stops it: ``[(AdaptiveLight, depth), ...]``."""
    seeds = expand_seeds(seed, len(probes))
    scene = _probe_scene(record, probes, n, rule.round_spp, seeds, integrator, max_depth, lighting)
    lights = [render_cubemap_adaptive(scene, i, s, rule) for i, s in enumerate(seeds)]
    return list(zip(lights, probe_depths(scene, probes, n, far)))
