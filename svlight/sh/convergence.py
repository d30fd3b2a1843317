"""When a probe has enough samples: the standard error of its SH coefficients, from rounds.

A probe rendered in R rounds of equal spp with independent seeds gives R independent,
unbiased estimates ``c_r`` of its SH coefficients (``[K, 3]``). Their mean is the probe's
estimate (the cubemap of all samples projects to it, projection being linear), and
``s² / R``, with ``s²`` the between-round sample variance, estimates each mean
coefficient's variance. The relative error of degrees ≤ L is then

    sqrt(Σ_{l ≤ L, m, c} s²_lmc / R) / sqrt(Σ_{l ≤ L, m, c} mean_lmc²),

the root-mean-square relative L2 distance of the estimate from the converged coefficients.

The distance itself scatters around that RMS: its square is a sum of the coefficients'
squared errors, ~ Σ v_i χ²₁ with v_i their variances, which Satterthwaite's approximation
makes a scaled χ² with ν = (Σ v_i)² / Σ v_i² degrees of freedom; the estimate of Σ v_i from R
rounds has ν (R − 1). Their ratio is F-distributed, so ``error_bound`` scales the RMS by the
``q`` quantile of F(ν, ν (R − 1)): stopping when the 0.95 bound is within tolerance leaves
~95% of probes within it, where stopping on the RMS would leave barely more than half (and
few rounds, whose variance estimate is itself noisy, are penalised).

All of this assumes light tails. A heavy-tailed estimate (a firefly: a rare path of huge
weight, e.g. the sun reached only by BSDF sampling behind glass) breaks it: most rounds miss
the rare paths, their spread underestimates the error, and the one round that hits one
carries most of the between-round variance. ``dominant_round`` looks for that round: one
that carries more than half of the rounds' summed squared deviation from their mean (more
than all the others together), once there are at least 8 rounds. While a round dominates the
probe is not converged whatever its estimate says (``StopRule.within``): it keeps sampling,
which averages the rare paths in, and ``render_cubemap_adaptive`` records that a round
dominated at some point (``heavy_tail``). (An F test of the largest leave-one-out distance,
tried first, also fired on merely skewed rounds: a small lamp seen directly.) A heavy tail no
round has hit yet is invisible to any rule built on the rounds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import f as f_dist

from svlight.sh.basis import n_coeffs

SEED_MASK = 0xFFFFFFFF
# A round "dominates" when it carries more than this share of the rounds' summed squared deviation: more
# than all the others together. Light-tailed rounds give shares near 1/R (the 99th percentile of the
# largest over 8-64 Gaussian rounds: 0.28); a room with a small lamp seen directly, 8 spp a round at 8²,
# 0.41 at 8 rounds and 0.08 at 64; Mitsuba's path behind a window pane, 0.51-0.69 (docs/render_calibration.md).
DOMINANT_SHARE = 0.5
HEAVY_TAIL_MIN_ROUNDS = 8


def round_seed(seed: int, round_index: int) -> int:
    """Mitsuba seed (uint32) of round ``round_index`` of a probe seeded ``seed``; rounds are decorrelated."""
    seed = int(seed) & ((1 << 64) - 1)
    state = np.random.SeedSequence([seed & SEED_MASK, seed >> 32, int(round_index)]).generate_state(1)
    return int(state[0])


def loglog_slope(spps, errors) -> float:
    """Least-squares slope of log(error) against log(spp); -0.5 for an unbiased estimate without heavy tails."""
    e = np.asarray(errors, np.float64)
    if len(e) < 2 or len(e) != len(spps) or not np.all(np.isfinite(e) & (e > 0.0)):
        raise ValueError(f"need >= 2 positive errors (one per spp) to fit a slope, got {list(errors)}")
    return float(np.polyfit(np.log(np.asarray(spps, np.float64)), np.log(e), 1)[0])


def _moments(rounds: np.ndarray, lmax: int) -> tuple[float, np.ndarray]:
    """(squared norm of the mean, variances of the mean's coefficients) over degrees ≤ ``lmax``."""
    rounds = np.asarray(rounds, np.float64)
    if rounds.ndim != 3:
        raise ValueError(f"rounds must be [R, K, C], got shape {rounds.shape}")
    k = n_coeffs(lmax)
    if rounds.shape[1] < k:
        raise ValueError(f"{rounds.shape[1]} coefficients cannot give degree {lmax} ({k} needed)")
    part = rounds[:, :k]
    return float(np.sum(part.mean(axis=0) ** 2)), part.var(axis=0, ddof=1).ravel() / rounds.shape[0]


def relative_error(rounds: np.ndarray, lmax: int) -> float:
    """Estimated RMS relative L2 error of the mean of ``rounds [R, K, C]`` over degrees ≤ ``lmax`` (inf if R < 2)."""
    return error_bound(rounds, lmax, None)


def error_bound(rounds: np.ndarray, lmax: int, q: float | None = 0.95) -> float:
    """The ``q`` quantile of the relative L2 error of the mean of ``rounds`` (``None``: its RMS); inf if R < 2."""
    if np.shape(rounds)[0] < 2:
        return float("inf")
    mean_sq, var = _moments(rounds, lmax)
    total = float(var.sum())
    if mean_sq <= 0.0:
        return 0.0 if total <= 0.0 else float("inf")
    if q is not None and total > 0.0:
        dof = total**2 / float(np.sum(var**2))
        total *= float(f_dist.ppf(q, dof, dof * (np.shape(rounds)[0] - 1)))
    return float(np.sqrt(total / mean_sq))


def dominant_round(rounds: np.ndarray, lmax: int, share: float = DOMINANT_SHARE,
                   min_rounds: int = HEAVY_TAIL_MIN_ROUNDS) -> int | None:
    """Index of the round that carries more than ``share`` of the rounds' summed squared deviation from their
    mean over degrees <= ``lmax``, or None (also with fewer than ``min_rounds`` rounds: too few to tell)."""
    rounds = np.asarray(rounds, np.float64)
    n = rounds.shape[0] if rounds.ndim == 3 else 0
    if n < max(int(min_rounds), 3):
        return None
    part = rounds[:, : n_coeffs(lmax)].reshape(n, -1)
    dev2 = ((part - part.mean(axis=0)) ** 2).sum(axis=1)
    total = float(dev2.sum())
    worst = int(np.argmax(dev2))
    return worst if total > 0.0 and float(dev2[worst]) > share * total else None


@dataclass(frozen=True)
class StopRule:
    """Rounds of ``round_spp`` until both errors are within tolerance (after ``min_rounds``) or ``max_spp``."""

    round_spp: int = 32
    min_rounds: int = 4
    max_spp: int = 4096
    tol_l2: float = 0.005
    tol_l5: float = 0.01
    lmax: int = 5
    confidence: float = 0.95  # stop when this quantile of each error is within its tolerance

    def __post_init__(self) -> None:
        if self.round_spp < 1 or self.min_rounds < 2 or self.max_spp < self.round_spp * self.min_rounds:
            raise ValueError(f"adaptive probes: need round_spp >= 1, min_rounds >= 2 and max_spp >= "
                             f"round_spp * min_rounds, got {self.round_spp}, {self.min_rounds}, {self.max_spp}")
        if not 0.0 < self.confidence < 1.0:
            raise ValueError(f"adaptive probes: confidence must be in (0, 1), got {self.confidence}")
        if self.lmax < 2:
            raise ValueError(f"adaptive probes: lmax must be >= 2, got {self.lmax}")

    @property
    def max_rounds(self) -> int:
        return self.max_spp // self.round_spp

    def errors(self, rounds: np.ndarray) -> tuple[float, float]:
        """Estimated RMS errors (degrees ≤ 2, degrees ≤ lmax) of the rounds so far."""
        return relative_error(rounds, 2), relative_error(rounds, self.lmax)

    def heavy_tailed(self, rounds: np.ndarray) -> bool:
        """One round dominates the between-round variance (``dominant_round``): the error estimate is not honest."""
        return dominant_round(rounds, self.lmax) is not None

    def within(self, rounds: np.ndarray) -> bool:
        """Both errors' ``confidence`` quantiles are within their tolerances, and no round dominates."""
        return (error_bound(rounds, 2, self.confidence) <= self.tol_l2
                and error_bound(rounds, self.lmax, self.confidence) <= self.tol_l5
                and not self.heavy_tailed(rounds))

    def done(self, rounds: np.ndarray) -> bool:
        n = len(rounds)
        if n >= self.max_rounds:
            return True
        return n >= self.min_rounds and self.within(rounds)
