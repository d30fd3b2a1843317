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
        "Install libLLVM >= 16 (e.g. `apt-get install libllvm19`) to enable llvm_ad_rgb.",
        stacklevel=2,
    )
    return FALLBACK_VARIANT


def activate(variant: str, threads: int | None = None) -> str:
    """Set the Mitsuba variant and Dr.Jit's thread pool size (None or 0 = leave as is)."""
    mi.set_variant(variant)
    if threads:
        dr.set_thread_count(int(threads))
    return variant


def is_jit_variant(variant: str | None = None) -> bool:
    """Whether ``variant`` (default: the active one) runs vectorised through Dr.Jit."""
    return (variant or mi.variant() or "").startswith(("llvm_", "cuda_"))
