"""The stopping rule of adaptive probes: the SH standard error from rounds, round seeds, when to stop."""

from __future__ import annotations

import numpy as np
import pytest

from svlight.sh.convergence import StopRule, dominant_round, error_bound, loglog_slope, relative_error, round_seed


def test_estimated_error_matches_the_actual_error_of_the_mean():
    rng = np.random.default_rng(0)
    truth = rng.normal(size=(36, 3))
    sigma, rounds = 0.3, 8
    est, actual = [], []
    for _ in range(200):
        draws = truth + sigma * rng.standard_normal((rounds, 36, 3))
        est.append(relative_error(draws, 5))
        actual.append(np.linalg.norm(draws.mean(axis=0) - truth) / np.linalg.norm(truth))
    # RMS of the actual error vs the estimate: same to a few percent
    assert np.sqrt(np.mean(np.square(actual))) == pytest.approx(np.mean(est), rel=0.05)


def test_degree_two_error_uses_only_the_first_nine_coefficients():
    rounds = np.ones((4, 36, 3))
    rounds[:, 9:] += np.arange(4)[:, None, None]  # noise only above degree 2
    assert relative_error(rounds, 2) == 0.0 and relative_error(rounds, 5) > 0.0
    assert relative_error(rounds[:1], 5) == np.inf  # one round gives no variance estimate


def test_round_seeds_are_reproducible_distinct_and_uint32():
    seeds = {round_seed(s, r) for s in (0, 1, 2**40 + 1) for r in range(50)}
    assert len(seeds) == 150 and all(0 <= s < 2**32 for s in seeds)
    assert round_seed(2**40 + 1, 3) == round_seed(2**40 + 1, 3)
    assert round_seed(2**40 + 1, 3) != round_seed(1, 3)  # the high bits count


def test_stop_rule_waits_for_min_rounds_then_for_both_tolerances_or_max_spp():
    rule = StopRule(round_spp=8, min_rounds=3, max_spp=48, tol_l2=0.01, tol_l5=0.02)
    quiet = np.ones((3, 36, 3)) + 1e-4 * np.arange(3)[:, None, None]
    assert not rule.done(quiet[:2]) and rule.done(quiet)
    noisy_high = quiet.copy()
    noisy_high[:, 20:] += np.arange(3)[:, None, None]  # l <= 2 converged, l <= 5 not
    assert not rule.done(noisy_high)
    assert rule.max_rounds == 6 and rule.done(np.concatenate([noisy_high, noisy_high]))


def test_stop_rule_rejects_impossible_settings():
    with pytest.raises(ValueError, match="max_spp >= round_spp \\* min_rounds"):
        StopRule(round_spp=32, min_rounds=4, max_spp=64)


def test_the_95_percent_bound_holds_for_95_percent_of_estimates_where_the_rms_does_not():
    rng = np.random.default_rng(1)
    truth = rng.normal(size=(36, 3))
    scale = np.where(np.arange(36) < 4, 1.0, 0.1)[:, None]  # a few coefficients dominate the error
    rounds, bound_ok, rms_ok = 6, [], []
    for _ in range(400):
        draws = truth + 0.2 * scale * rng.standard_normal((rounds, 36, 3))
        actual = np.linalg.norm(draws.mean(axis=0) - truth) / np.linalg.norm(truth)
        bound_ok.append(actual <= error_bound(draws, 5, 0.95))
        rms_ok.append(actual <= relative_error(draws, 5))
    assert 0.9 <= np.mean(bound_ok) <= 0.995
    assert np.mean(rms_ok) < 0.8


def test_dominant_round_rarely_fires_on_light_tailed_rounds():
    rng = np.random.default_rng(3)
    truth = rng.normal(size=(36, 3))
    scale = np.where(np.arange(36) < 4, 1.0, 0.1)[:, None]
    for rounds in (8, 16, 32):
        alarms = [dominant_round(truth + 0.2 * scale * rng.standard_normal((rounds, 36, 3)), 5) is not None
                  for _ in range(1000)]
        assert np.mean(alarms) <= 0.005, rounds
    # Skewed but light-tailed rounds (a lognormal spread of each coefficient) are not heavy tails.
    skewed = [dominant_round(truth * np.exp(0.3 * rng.standard_normal((16, 36, 3))), 5) is not None
              for _ in range(500)]
    assert np.mean(skewed) <= 0.01


def test_a_firefly_round_is_found_and_keeps_the_rule_from_stopping():
    """One round hit a rare, huge path: the bounds say 'within', the rule must not believe them."""
    rng = np.random.default_rng(4)
    truth = rng.normal(size=(36, 3)) + 5.0
    draws = truth + 0.002 * rng.standard_normal((16, 36, 3))
    draws[11] += 0.2 * np.abs(rng.normal(size=(36, 3)))  # the firefly: 100x the round-to-round noise
    rule = StopRule(round_spp=32, min_rounds=8, max_spp=4096, tol_l2=0.05, tol_l5=0.05)
    assert error_bound(draws, 2, 0.95) <= rule.tol_l2 and error_bound(draws, 5, 0.95) <= rule.tol_l5
    assert dominant_round(draws, 5) == 11
    assert rule.heavy_tailed(draws) and not rule.within(draws) and not rule.done(draws)
    assert not rule.heavy_tailed(np.delete(draws, 11, axis=0))
    assert rule.done(np.delete(draws, 11, axis=0))
    assert dominant_round(draws[5:12], 5) is None and dominant_round(draws[4:12], 5) == 7  # 7 rounds: too few


def test_loglog_slope_of_one_over_root_spp_is_minus_a_half():
    spps = [16, 64, 256, 1024]
    assert loglog_slope(spps, [1 / np.sqrt(s) for s in spps]) == pytest.approx(-0.5)
    assert loglog_slope(spps, [0.1] * 4) == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError, match="positive errors"):
        loglog_slope(spps, [0.1, 0.0, 0.1, 0.1])
