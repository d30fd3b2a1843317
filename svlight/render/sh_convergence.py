"""When a probe has enough samples: the standard error of its SH coefficients, from rounds.

A probe rendered in R rounds of equal spp with independent seeds gives R independent,
unbiased estimates ``c_r`` of its SH coefficients (``[K, 3]``). Their mean is the probe's
estimate (the cubemap of all samples projects to it, projection being linear), and
``s² / R``, with ``s²`` the between-round sample variance, estimates each mean
coefficient's variance. The relative error of degrees ≤ L is then

    sqrt(Σ_{l ≤ L, m, c} s²_lmc / R) / sqrt(Σ_{l ≤ L, m, c} mean_lmc²),

the expected relative L2 distance of the estimate from the converged coefficients.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from svlight.sh.basis import n_coeffs

SEED_MASK = 0xFFFFFFFF


def round_seed(seed: int, round_index: int) -> int:
    """Mitsuba seed (uint32) of round ``round_index`` of a probe seeded ``seed``; rounds are decorrelated."""
    seed = int(seed) & ((1 << 64) - 1)
    state = np.random.SeedSequence([seed & SEED_MASK, seed >> 32, int(round_index)]).generate_state(1)
    return int(state[0])


def relative_error(rounds: np.ndarray, lmax: int) -> float:
    """Estimated relative L2 error of the mean of ``rounds [R, K, C]`` over degrees ≤ ``lmax`` (inf if R < 2)."""
    rounds = np.asarray(rounds, np.float64)
    if rounds.ndim != 3:
        raise ValueError(f"rounds must be [R, K, C], got shape {rounds.shape}")
    k = n_coeffs(lmax)
    if rounds.shape[1] < k:
        raise ValueError(f"{rounds.shape[1]} coefficients cannot give degree {lmax} ({k} needed)")
    r = rounds.shape[0]
    if r < 2:
        return float("inf")
    part = rounds[:, :k]
    mean_sq = float(np.sum(part.mean(axis=0) ** 2))
    var_of_mean = float(np.sum(part.var(axis=0, ddof=1))) / r
    if mean_sq <= 0.0:
        return 0.0 if var_of_mean <= 0.0 else float("inf")
    return float(np.sqrt(var_of_mean / mean_sq))


@dataclass(frozen=True)
class StopRule:
    """Rounds of ``round_spp`` until both errors are within tolerance (after ``min_rounds``) or ``max_spp``."""

    round_spp: int = 32
    min_rounds: int = 4
    max_spp: int = 4096
    tol_l2: float = 0.005
    tol_l5: float = 0.01
    lmax: int = 5

    def __post_init__(self) -> None:
        if self.round_spp < 1 or self.min_rounds < 2 or self.max_spp < self.round_spp * self.min_rounds:
            raise ValueError(f"adaptive probes: need round_spp >= 1, min_rounds >= 2 and max_spp >= "
                             f"round_spp * min_rounds, got {self.round_spp}, {self.min_rounds}, {self.max_spp}")
        if self.lmax < 2:
            raise ValueError(f"adaptive probes: lmax must be >= 2, got {self.lmax}")

    @property
    def max_rounds(self) -> int:
        return self.max_spp // self.round_spp

    def errors(self, rounds: np.ndarray) -> tuple[float, float]:
        """(error of degrees ≤ 2, error of degrees ≤ lmax) of the rounds so far."""
        return relative_error(rounds, 2), relative_error(rounds, self.lmax)

    def done(self, rounds: np.ndarray) -> bool:
        n = len(rounds)
        if n >= self.max_rounds:
            return True
        if n < self.min_rounds:
            return False
        e2, e5 = self.errors(rounds)
        return e2 <= self.tol_l2 and e5 <= self.tol_l5
