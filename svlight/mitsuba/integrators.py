"""Integrator dictionaries for ``mi.load_dict``."""

from __future__ import annotations

from typing import Any

INTEGRATORS = ("path", "bdpt")

# The AOVs every camera render carries, in their film order: albedo (3),
# depth = ray distance, 0 on a miss (1), shading normal in world space (3).
CAMERA_AOVS = "albedo:albedo,depth:depth,normal:sh_normal"


def integrator_dict(name: str = "path", max_depth: int = -1) -> dict[str, Any]:
    """Mitsuba integrator dict; "bdpt" is registered from ``svlight.mitsuba.bdpt`` on first use.

    ``max_depth=-1`` means unbounded paths ended by Russian roulette (a fixed 8 loses 2–3% of the energy in a closed bright room).
    """
    if name not in INTEGRATORS:
        raise ValueError(f"unknown integrator {name!r}; expected one of {INTEGRATORS}")
    if name == "bdpt":
        from svlight.mitsuba.bdpt import register_bdpt  # imports Mitsuba plugins: only when asked for

        register_bdpt()
    return {"type": name, "max_depth": int(max_depth)}

