"""Choosing and activating the Mitsuba variant (libLLVM >= 16 for llvm_ad_rgb; see README, set-up).

The LLVM backend aborts the whole process when libLLVM is too old (14/15), so a backend
is probed once per process in a subprocess before it is used here.
"""

from __future__ import annotations

import functools
import subprocess
import sys
import warnings

import drjit as dr
import mitsuba as mi

JIT_VARIANTS = ("cuda_ad_rgb", "llvm_ad_rgb")
FALLBACK_VARIANT = "scalar_rgb"
_PROBE_TIMEOUT_S = 120.0

# A kernel that uses dr.maximum: libLLVM 14/15 fails to select "fmaximum" and aborts.
_PROBE_CODE = (
    "import drjit as dr, mitsuba as mi; mi.set_variant({variant!r}); "
    "x = dr.maximum(mi.Float([1, 2]), mi.Float([2, 1])) + 1; "
    "assert [float(v) for v in x] == [3.0, 3.0]"
)


@functools.lru_cache(maxsize=None)
def variant_works(variant: str) -> bool:
    """Whether ``variant`` can compile and run a kernel, probed in a subprocess (cached)."""
    if variant not in mi.variants():
        return False
    if not variant.startswith(("llvm_", "cuda_")):
        return True
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _PROBE_CODE.format(variant=variant)],
            capture_output=True,
            timeout=_PROBE_TIMEOUT_S,
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return proc.returncode == 0


def choose_variant(requested: str = "auto") -> str:
    """The variant to render with: ``requested`` if it works, else the best that does.

    "auto" prefers cuda_ad_rgb, then llvm_ad_rgb, then scalar_rgb (with a warning).
    """
    if requested != "auto":
        if requested not in mi.variants():
            raise ValueError(f"Mitsuba variant {requested!r} is not available; have {mi.variants()}")
        if variant_works(requested):
            return requested
        warnings.warn(f"Mitsuba variant {requested!r} does not run here; choosing automatically", stacklevel=2)
    for variant in JIT_VARIANTS:
        if variant_works(variant):
            return variant
    warnings.warn(
        "Neither CUDA nor LLVM works with Mitsuba here, falling back to scalar_rgb (about 3x slower). "
        "Install libLLVM >= 16 (e.g. `apt-get install libllvm19`), or without root point DRJIT_LIBLLVM_PATH "
        "at a libLLVM.so >= 16 of your own, to enable llvm_ad_rgb.",
        stacklevel=2,
    )
    return FALLBACK_VARIANT


# Settings whose code runs vectorised through Dr.Jit only (the BDPT integrator, the portal emitter):
# under scalar_rgb they cannot run, and a build must say so before any unit is tried.
JIT_ONLY_SETTINGS = ("camera_render.integrator = 'bdpt'", "probes.integrator = 'bdpt'", "probes.portals = true")


def jit_only_settings(camera_integrator: str, probe_integrator: str, probe_portals: bool) -> list[str]:
    """Which of the configured settings (``probes.portals`` the last) need a JIT variant (``JIT_ONLY_SETTINGS``)."""
    used = (camera_integrator == "bdpt", probe_integrator == "bdpt", bool(probe_portals))
    return [name for name, on in zip(JIT_ONLY_SETTINGS, used) if on]


def scalar_refusal(requested: str, settings: list[str]) -> str | None:
    """One line refusing a build whose ``settings`` need a JIT variant when only scalar_rgb runs, else None.

    Only probes the variants when some setting needs them (the probe is a subprocess).
    """
    if not settings or choose_variant(requested) != FALLBACK_VARIANT:
        return None
    needs = f"{', '.join(settings)} needs the llvm_ad_rgb (or cuda_ad_rgb) variant"
    if requested == FALLBACK_VARIANT:
        return f"{needs}, but render.variant = 'scalar_rgb': set render.variant = 'auto' or use the path integrator"
    return (f"{needs}, but only scalar_rgb runs here (no libLLVM >= 16): install libllvm19, or set "
            "DRJIT_LIBLLVM_PATH to a libLLVM.so of version 16 or newer (README), or use the path integrator "
            "without portals")


def activate(variant: str, threads: int | None = None) -> str:
    """Set the Mitsuba variant and Dr.Jit's thread pool size (None or 0 = leave as is)."""
    mi.set_variant(variant)
    if threads:
        dr.set_thread_count(int(threads))
    return variant


def is_jit_variant(variant: str | None = None) -> bool:
    """Whether ``variant`` (default: the active one) runs vectorised through Dr.Jit."""
    return (variant or mi.variant() or "").startswith(("llvm_", "cuda_"))
