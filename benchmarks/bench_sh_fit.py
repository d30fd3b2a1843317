"""SH-fit throughput of float32 cubemap batches against the memory-copy bound of the same bytes.

The fit reads every texel once, so a copy of the same array (``np.copyto``, which reads and
writes it) is the reference: ``ratio = t_copy / t_fit``; the target is >= 0.5. Copy and fit
are timed alternately, so both see the same machine load; medians are reported, and the
best (minimum) times too, which are steadier on a shared machine.

    python benchmarks/bench_sh_fit.py [--batch 16 64 256] [--size 64] [--repeats 30] [--reference]
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np

from svlight.sh import cube_projection_weights, fit_residual, project_cubemap


def _time_alternately(funcs: dict[str, Callable[[], object]], repeats: int) -> dict[str, tuple[float, float]]:
    """(median, minimum) wall time of each function, calling them in turn ``repeats`` times."""
    for f in funcs.values():
        f()  # warm-up: caches, page faults
    samples: dict[str, list[float]] = {name: [] for name in funcs}
    for _ in range(repeats):
        for name, f in funcs.items():
            start = time.perf_counter()
            f()
            samples[name].append(time.perf_counter() - start)
    return {name: (float(np.median(s)), float(np.min(s))) for name, s in samples.items()}


def _dense_fit(weights_t: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    # The straightforward alternative: one [C, 6N²] x [6N², K] matmul per probe.
    def fit(cubes: np.ndarray) -> np.ndarray:
        b, c = cubes.shape[0], cubes.shape[-1]
        return np.matmul(cubes.reshape(b, -1, c).transpose(0, 2, 1), weights_t.T)

    return fit


def bench(batch: int, size: int, lmax: int, repeats: int, with_reference: bool) -> dict[str, tuple[float, float]]:
    rng = np.random.default_rng(0)
    cubes = rng.random((batch, 6, size, size, 3), dtype=np.float32) * 10.0
    dst = np.empty_like(cubes)
    coeffs = project_cubemap(cubes, lmax)
    funcs: dict[str, Callable[[], object]] = {
        "copy": lambda: np.copyto(dst, cubes),
        "fit": lambda: project_cubemap(cubes, lmax),
        "fit+residual": lambda: fit_residual(cubes, project_cubemap(cubes, lmax)),
    }
    if with_reference:
        weights_t = np.ascontiguousarray(cube_projection_weights(size, lmax).reshape(-1, coeffs.shape[-2]).T, np.float32)
        dense = _dense_fit(weights_t)
        err = np.abs(dense(cubes).transpose(0, 2, 1) - coeffs).max() / np.abs(coeffs).max()
        assert err < 1e-4, f"dense reference disagrees with the fit ({err:.2e})"
        funcs["dense matmul"] = lambda: dense(cubes)
    return _time_alternately(funcs, repeats)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, nargs="+", default=[64])
    parser.add_argument("--size", type=int, default=64, help="cubemap face size N")
    parser.add_argument("--lmax", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--reference", action="store_true", help="also time the dense per-probe matmul (slow)")
    args = parser.parse_args()

    print(f"SH fit, lmax={args.lmax}, float32 cubemaps [B, 6, {args.size}, {args.size}, 3], "
          f"{args.repeats} repeats, load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    header = (f"{'B':>5} {'op':<13} {'median ms':>10} {'probes/s':>9} {'GB/s':>6} {'copy/op':>8}"
              f" {'best ms':>8} {'copy/op':>8}")
    print(header)
    print("-" * len(header))
    for batch in args.batch:
        times = bench(batch, args.size, args.lmax, args.repeats, args.reference)
        nbytes = batch * 6 * args.size**2 * 3 * 4
        copy_med, copy_min = times["copy"]
        for op, (med, best) in times.items():
            print(f"{batch:>5} {op:<13} {med * 1e3:>10.3f} {batch / med:>9.0f} {nbytes / med / 1e9:>6.2f}"
                  f" {copy_med / med:>8.2f} {best * 1e3:>8.3f} {copy_min / best:>8.2f}")
    print("GB/s = bytes of the batch / time (a copy moves them twice: read + write); "
          "copy/op = t_copy / t_op, target >= 0.5 for 'fit'.")


if __name__ == "__main__":
    main()
