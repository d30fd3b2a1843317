"""Evaluation metrics against hand-computed values, and the baselines."""

from __future__ import annotations

import math

import numpy as np
import pytest

from svlight.evaluate.baselines import global_estimate
from svlight.evaluate.metrics import (
    bootstrap_ci,
    degree1_angle_deg,
    rmse,
    sh_mae_by_degree,
    si_rmse,
    si_scale,
    summarize,
)
from svlight.geometry.cubemap import texel_directions, texel_solid_angles
from svlight.sh.basis import sh_basis

from train_fixtures import random_light_sh

C1 = math.sqrt(3 / (4 * math.pi))


def test_sh_mae_per_degree_group_by_hand() -> None:
    true = random_light_sh(np.random.default_rng(0), 2).astype(np.float64)
    pred = true.copy()
    pred[0, 0, 0] += 1.0  # degree 0: 1 coefficient × 3 channels -> 1/3
    pred[0, 2, 1] -= 3.0  # degree 1: 3 coefficients × 3 channels -> 3/9
    pred[0, 4:, :] += 0.5  # degrees 2-5: all 32 × 3 entries off by 0.5
    pred[1, 1:4, 2] += 0.9  # probe 1: degree 1 only, 3 of 9 entries -> 0.3
    mae = sh_mae_by_degree(pred, true)
    np.testing.assert_allclose(mae["0"], [1 / 3, 0.0])
    np.testing.assert_allclose(mae["1"], [1 / 3, 0.3])
    np.testing.assert_allclose(mae["2-5"], [0.5, 0.0])


def _degree1_from(direction: np.ndarray) -> np.ndarray:
    """Light SH [36, 3] of a grey lobe along ``direction`` (only degrees 0-1 set)."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    sh = np.zeros((36, 3))
    sh[0] = 1.0
    sh[1], sh[2], sh[3] = -C1 * d[1], C1 * d[2], -C1 * d[0]  # Y_1-1 = -c y, Y_10 = c z, Y_11 = -c x
    return sh


def test_degree1_angle_by_hand_and_from_a_projected_lobe() -> None:
    pred = np.stack([_degree1_from([1, 0, 0]), _degree1_from([1, 0, 0]), _degree1_from([1, 1, 0])])
    true = np.stack([_degree1_from([0, 1, 0]), 3.0 * _degree1_from([1, 0, 0]), _degree1_from([-1, -1, 0])])
    np.testing.assert_allclose(degree1_angle_deg(pred, true), [90.0, 0.0, 180.0], atol=1e-9)
    # A real lighting: a sharp lobe towards (0.3, 0.8, -0.5) projected on a cubemap points there.
    lobe = np.array([0.3, 0.8, -0.5]) / np.linalg.norm([0.3, 0.8, -0.5])
    dirs = texel_directions(16)
    light = np.exp(20 * (dirs @ lobe - 1))[..., None] * np.ones(3)
    sh = np.einsum("fijk,fijc->kc", sh_basis(dirs) * texel_solid_angles(16)[..., None], light)
    assert degree1_angle_deg(sh[None], _degree1_from(lobe)[None])[0] < 0.5


def test_rmse_and_si_rmse_by_hand() -> None:
    true = np.array([[1.0, 3.0, 2.0]])  # one pixel, three channels
    pred = np.array([[1.0, 1.0, 1.0]])
    assert rmse(pred, true) == pytest.approx(math.sqrt((0 + 4 + 1) / 3))
    assert si_scale(pred, true) == pytest.approx(2.0)  # (1 + 3 + 2) / 3
    assert si_rmse(pred, true) == pytest.approx(math.sqrt((1 + 1 + 0) / 3))
    assert si_rmse(np.zeros((1, 3)), true) == pytest.approx(rmse(np.zeros((1, 3)), true))  # alpha = 0


def test_si_rmse_is_invariant_to_scaling_the_prediction() -> None:
    rng = np.random.default_rng(1)
    true = rng.uniform(0.1, 1.0, size=(4, 50, 3))
    pred = true * rng.uniform(0.8, 1.2, size=true.shape)
    base = si_rmse(pred, true)
    for k in (0.01, 0.5, 7.0):
        np.testing.assert_allclose(si_rmse(k * pred, true), base, rtol=1e-10)
    assert np.all(rmse(7.0 * pred, true) > 5 * base)
    np.testing.assert_allclose(si_rmse(3.0 * true, true), 0.0, atol=1e-12)


def test_global_baseline() -> None:
    rng = np.random.default_rng(2)
    same = random_light_sh(rng, 1).repeat(4, axis=0)  # image "a": four identical probes
    other = random_light_sh(rng, 3)  # image "b"
    true = np.concatenate([same, other])
    est = global_estimate(true, ["a"] * 4 + ["b"] * 3)
    mae = sh_mae_by_degree(est, true)
    for g in mae:
        np.testing.assert_allclose(mae[g][:4], 0.0, atol=1e-7)
        assert (mae[g][4:] > 0).all()
    np.testing.assert_allclose(est[4], other.astype(np.float64).mean(axis=0), rtol=1e-12)


def test_bootstrap_interval() -> None:
    v = np.random.default_rng(3).exponential(size=200)
    mean, lo, hi = bootstrap_ci(v, 500, 0.95, seed=7)
    assert mean == pytest.approx(v.mean()) and lo < mean < hi
    assert (mean, lo, hi) == bootstrap_ci(v, 500, 0.95, seed=7)
    # the interval is about ±1.96 standard errors wide
    se = v.std(ddof=1) / math.sqrt(v.size)
    assert 0.7 * 3.92 * se < hi - lo < 1.3 * 3.92 * se
    narrow = bootstrap_ci(v, 500, 0.5, seed=7)
    assert lo < narrow[1] < narrow[2] < hi
    assert bootstrap_ci(np.full(10, 2.5), 100) == (2.5, 2.5, 2.5)
    s = summarize(np.array([1.0, np.nan, 3.0]), 100)
    assert s["n"] == 2 and s["mean"] == 2.0
