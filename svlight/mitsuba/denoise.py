"""Denoising camera images with Intel Open Image Denoise (the ``pyoidn`` package).

The ``RT`` filter in HDR mode, with the albedo and shading-normal AOVs as auxiliary inputs.
The AOVs are averages over their own (many) samples per pixel, so they are passed as clean
(``cleanAux``): OIDN then keeps edges and texture where the AOVs have them.

Where OIDN cannot run (the package fails to import, the device type is not supported, the
library reports an error), ``denoise`` returns the reason instead of an image: the caller
keeps the noisy image and records why. A missing denoiser is a property of the machine,
not a fault of the unit.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

DENOISERS = ("oidn", "none")


@dataclass(frozen=True)
class DenoiseResult:
    """The denoised image (``None`` when skipped), what ran, why it was skipped, and its time."""

    rgb: np.ndarray | None
    denoiser: str  # e.g. "oidn 2.5.1 cpu"; "" when nothing ran
    skipped: str  # "" when it ran; otherwise a one-line reason
    seconds: float


def device_for_variant(variant: str) -> str:
    """OIDN device type that matches a Mitsuba variant: ``cuda`` for ``cuda_*``, else ``cpu``."""
    return "cuda" if variant.startswith("cuda") else "cpu"


def denoise(
    rgb: np.ndarray, albedo: np.ndarray, normal: np.ndarray, *, device: str = "cpu", threads: int = 0
) -> DenoiseResult:
    """HDR-denoise ``rgb [H, W, 3]`` guided by ``albedo`` and ``normal`` (same shape); never raises for OIDN faults."""
    shape = np.shape(rgb)
    for name, aux in (("albedo", albedo), ("normal", normal)):
        if np.shape(aux) != shape or len(shape) != 3 or shape[2] != 3:
            raise ValueError(f"denoise: {name} has shape {np.shape(aux)}, rgb {shape}; need equal [H, W, 3]")
    t0 = time.perf_counter()
    try:
        import pyoidn
    except Exception as exc:  # ImportError, or OSError from a library that does not load
        return DenoiseResult(None, "", f"pyoidn unavailable: {type(exc).__name__}: {exc}".splitlines()[0], 0.0)
    label = f"oidn {pyoidn.version.oidn_version} {device}"
    try:
        out = _run_oidn(pyoidn, np.asarray(rgb, np.float32), np.asarray(albedo, np.float32),
                        np.asarray(normal, np.float32), device, threads)
    except _Unsupported as exc:
        return DenoiseResult(None, label, str(exc), time.perf_counter() - t0)
    except RuntimeError as exc:
        return DenoiseResult(None, label, f"OIDN failed: {exc}".splitlines()[0], time.perf_counter() - t0)
    if not np.all(np.isfinite(out)):
        return DenoiseResult(None, label, "OIDN returned NaN/Inf", time.perf_counter() - t0)
    return DenoiseResult(out, label, "", time.perf_counter() - t0)


class _Unsupported(Exception):
    pass


def _run_oidn(pyoidn, rgb: np.ndarray, albedo: np.ndarray, normal: np.ndarray, device: str,
              threads: int) -> np.ndarray:
    # Explicit device buffers (not host-shared images) so the same path serves CPU and CUDA.
    if device == "cuda":
        if not pyoidn.Device.is_cuda_available(0):
            raise _Unsupported("OIDN CUDA device not supported here")
        dev = pyoidn.Device(pyoidn.OIDN_DEVICE_TYPE_CUDA)
    elif device == "cpu":
        if not pyoidn.Device.is_cpu_available():
            raise _Unsupported("OIDN CPU device not supported on this CPU")
        dev = pyoidn.Device(pyoidn.OIDN_DEVICE_TYPE_CPU)
        if threads > 0:
            dev.set_int("numThreads", int(threads))
        dev.set_bool("setAffinity", False)  # the worker's render threads share these cores
    else:
        raise _Unsupported(f"unknown OIDN device {device!r}")
    buffers, flt = [], None
    try:
        _check(dev, "device creation")
        dev.commit()
        _check(dev, "device commit")
        flt = pyoidn.Filter(dev, pyoidn.OIDN_FILTER_TYPE_RT)
        h, w, _ = rgb.shape
        slots = {pyoidn.OIDN_IMAGE_COLOR: rgb, pyoidn.OIDN_IMAGE_ALBEDO: albedo, pyoidn.OIDN_IMAGE_NORMAL: normal}
        for name, image in slots.items():
            image = np.ascontiguousarray(image)
            buf = pyoidn.Buffer(dev, image.nbytes)
            buffers.append(buf)
            buf.write(0, image.nbytes, image)
            flt.set_image(name, buf, pyoidn.OIDN_FORMAT_FLOAT3, w, h)
        out_buf = pyoidn.Buffer(dev, rgb.nbytes)
        buffers.append(out_buf)
        flt.set_image(pyoidn.OIDN_IMAGE_OUTPUT, out_buf, pyoidn.OIDN_FORMAT_FLOAT3, w, h)
        flt.set_bool("hdr", True)
        flt.set_bool("cleanAux", True)
        flt.set_quality(pyoidn.OIDN_QUALITY_HIGH)
        flt.commit()
        _check(dev, "filter commit")
        flt.execute()
        _check(dev, "filter execution")
        out = np.empty_like(rgb)
        out_buf.read(0, out.nbytes, out)
        _check(dev, "reading the output")
        return out
    finally:
        if flt is not None:
            flt.release()
        for buf in buffers:
            buf.release()
        dev.release()


def _check(dev, step: str) -> None:
    message = dev.get_error()
    if message:
        raise RuntimeError(f"{step}: {message}")
