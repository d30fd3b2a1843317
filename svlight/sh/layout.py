"""Array layouts shared by the SH functions, and the rules that tell them apart.

Coefficients are ``[..., K, C]`` (K = (lmax+1)² coefficients, C channels) or, without a
channel axis, ``[..., K]``. Cubemaps are ``[..., 6, N, N, C]`` or ``[..., 6, N, N]``;
latlong maps ``[..., H, W, C]`` or ``[..., H, W]``. Every public function takes
``channels: bool | None``; ``None`` infers it:

- coefficients: a channel axis when ``ndim >= 2`` (so pass ``channels=False`` for a
  batch of single-channel sets such as depth SH ``[B, 36]``);
- cubemaps: a channel axis when the shape ends in ``6, N, N, C`` rather than ``6, N, N``
  (ambiguous only for N = 6, where the channel layout wins);
- latlong maps: a channel axis when ``ndim >= 3``.

Internally every array is reshaped to a batch with an explicit channel axis and back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from svlight.sh.basis import lmax_of


def compute_dtype(dtype: np.dtype) -> np.dtype:
    """float16/float32 data compute in float32 (the fast path); anything else in float64."""
    return np.dtype(np.float32) if np.dtype(dtype) in (np.float16, np.float32) else np.dtype(np.float64)


@dataclass(frozen=True)
class Layout:
    """Leading (batch) shape and channel count of an array; ``channels`` False means no axis."""

    lead: tuple[int, ...]
    n_channels: int
    channels: bool

    @property
    def batch(self) -> int:
        return int(np.prod(self.lead, dtype=np.int64))

    def restore(self, batched: np.ndarray) -> np.ndarray:
        """``[B, *inner, C]`` back to ``[*lead, *inner, C]`` (or without C)."""
        inner = batched.shape[1:-1]
        if self.channels:
            return batched.reshape(self.lead + inner + (self.n_channels,))
        return batched.reshape(self.lead + inner)


def coeff_layout(coeffs: np.ndarray, channels: bool | None = None) -> tuple[np.ndarray, Layout, int]:
    """Coefficients as ``[B, K, C]`` (a view where possible), their layout and lmax."""
    a = np.asarray(coeffs)
    if channels is None:
        channels = a.ndim >= 2
    if a.ndim < (2 if channels else 1):
        raise ValueError(f"coefficient array of shape {a.shape} is too small for channels={channels}")
    if channels:
        lead, k, c = a.shape[:-2], a.shape[-2], a.shape[-1]
    else:
        lead, k, c = a.shape[:-1], a.shape[-1], 1
    try:
        lmax = lmax_of(k)
    except ValueError as err:
        hint = " (pass channels=False for a [..., K] array)" if channels else ""
        raise ValueError(f"bad coefficient shape {a.shape}: {err}{hint}") from None
    layout = Layout(tuple(lead), c, channels)
    return a.reshape(layout.batch, k, c), layout, lmax


def cube_layout(cube: np.ndarray, channels: bool | None = None) -> tuple[np.ndarray, Layout, int]:
    """Cubemaps as ``[B, 6, N, N, C]`` (a view where possible), their layout and N."""
    a = np.asarray(cube)
    s = a.shape
    with_c = a.ndim >= 4 and s[-4] == 6 and s[-3] == s[-2]
    without_c = a.ndim >= 3 and s[-3] == 6 and s[-2] == s[-1]
    if channels is None:
        channels = with_c
    if (channels and not with_c) or (not channels and not without_c):
        want = "[..., 6, N, N, C]" if channels else "[..., 6, N, N]"
        raise ValueError(f"cubemap shape {s} does not match {want}")
    if channels:
        lead, n, c = s[:-4], s[-2], s[-1]
    else:
        lead, n, c = s[:-3], s[-1], 1
    layout = Layout(tuple(lead), c, channels)
    return a.reshape(layout.batch, 6, n, n, c), layout, n


def latlong_layout(img: np.ndarray, channels: bool | None = None) -> tuple[np.ndarray, Layout]:
    """Latlong maps as ``[B, H, W, C]`` (a view where possible) and their layout."""
    a = np.asarray(img)
    if channels is None:
        channels = a.ndim >= 3
    if a.ndim < (3 if channels else 2):
        raise ValueError(f"latlong shape {a.shape} is too small for channels={channels}")
    if channels:
        lead, h, w, c = a.shape[:-3], a.shape[-3], a.shape[-2], a.shape[-1]
    else:
        lead, h, w, c = a.shape[:-2], a.shape[-2], a.shape[-1], 1
    layout = Layout(tuple(lead), c, channels)
    return a.reshape(layout.batch, h, w, c), layout


def scale_per_coeff(coeffs: np.ndarray, factors: np.ndarray, channels: bool | None = None) -> np.ndarray:
    """Multiply coefficient k by ``factors[k]`` (length K); same layout as the input."""
    batched, layout, _ = coeff_layout(coeffs, channels)
    dtype = compute_dtype(batched.dtype)
    out = batched.astype(dtype, copy=False) * np.asarray(factors, dtype=dtype)[None, :, None]
    return layout.restore(out)


def apply_coeff_matrix(coeffs: np.ndarray, matrix: np.ndarray, channels: bool | None = None) -> np.ndarray:
    """``c' = matrix @ c`` on the coefficient axis; same layout as the input."""
    batched, layout, _ = coeff_layout(coeffs, channels)
    dtype = compute_dtype(batched.dtype)
    out = np.matmul(np.asarray(matrix, dtype=dtype), batched.astype(dtype, copy=False))
    return layout.restore(out)
