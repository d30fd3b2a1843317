"""Exceptions raised by the rendering library."""

from __future__ import annotations

import numpy as np


class RenderError(RuntimeError):
    """A render whose output cannot be used (the message says which output and why)."""


class HDRFileError(ValueError):
    """A file that is not a readable HDR panorama (the message names the file)."""


def check_finite(name: str, array: np.ndarray) -> np.ndarray:
    """Return ``array``; raise ``RenderError("NaN/Inf in <name>")`` if any value is not finite."""
    if not np.all(np.isfinite(array)):
        raise RenderError(f"NaN/Inf in {name}")
    return array
