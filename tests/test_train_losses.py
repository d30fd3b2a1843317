"""Losses: analytic values of each term, the λ schedule, masking of real (unlabelled) samples."""

from __future__ import annotations

import math

import pytest
import torch

from svlight.train.losses import (
    da_lambda,
    domain_cross_entropy,
    rs_mse,
    rs_recons,
    sh_mse,
    total_loss,
)


def _outputs_and_batch(b: int, seed: int = 0) -> tuple[dict, dict]:
    g = torch.Generator().manual_seed(seed)
    outputs = {
        "light_sh": torch.randn(b, 36, 3, generator=g, requires_grad=True),
        "depth_sh": torch.randn(b, 36, generator=g, requires_grad=True),
        "albedo": (torch.rand(b, 3, 7, 7, generator=g) * 0.8 + 0.1).requires_grad_(),
        "log_shading": torch.randn(b, 1, 7, 7, generator=g, requires_grad=True),
        "domain_logits": torch.randn(b, 2, generator=g, requires_grad=True),
    }
    batch = {
        "is_real": torch.zeros(b, dtype=torch.bool),
        "light_sh": torch.randn(b, 36, 3, generator=g),
        "depth_sh": torch.randn(b, 36, generator=g),
        "albedo": torch.rand(b, 3, 7, 7, generator=g) * 0.8 + 0.1,
        "shading": torch.rand(b, 1, 7, 7, generator=g) + 0.2,
        "patch_7x7": torch.rand(b, 3, 7, 7, generator=g) * 0.8 + 0.1,
    }
    return outputs, batch


def test_da_lambda_schedule() -> None:
    assert da_lambda(0) == 0.0
    assert da_lambda(60) == pytest.approx(2 / (1 + math.exp(-8)) - 1)
    assert da_lambda(30) == pytest.approx(math.tanh(2.0))  # 2/(1+e^-x) − 1 = tanh(x/2)
    assert da_lambda(1e4) == pytest.approx(1.0, abs=1e-12)
    assert da_lambda(6, total=12) == pytest.approx(da_lambda(30))
    values = [da_lambda(n) for n in range(0, 90, 5)]
    assert all(a < b for a, b in zip(values, values[1:]))


def test_sh_mse_averages_every_coefficient() -> None:
    pred = torch.zeros(2, 36, 3)
    target = torch.zeros(2, 36, 3)
    target[0, 35, 2] = 3.0  # degree-5 coefficient counts as much as any other
    assert sh_mse(pred, target).item() == pytest.approx(9.0 / (2 * 108))


def test_rs_losses_on_log_values() -> None:
    albedo = torch.full((1, 3, 7, 7), 0.25)
    log_s = torch.full((1, 1, 7, 7), math.log(2.0))
    assert rs_mse(albedo, log_s, albedo, torch.full((1, 1, 7, 7), 2.0)).item() == pytest.approx(0.0)
    # Albedo off by a factor e and shading by e²: (1)² + (2)².
    off = rs_mse(albedo, log_s, albedo * math.e, torch.full((1, 1, 7, 7), 2.0 * math.e ** 2))
    assert off.item() == pytest.approx(5.0, rel=1e-5)
    # Patch = albedo × shading is reconstructed exactly; a patch 3× brighter is off by log 3.
    patch = albedo * 2.0
    assert rs_recons(albedo, log_s, patch).item() == pytest.approx(0.0, abs=1e-10)
    assert rs_recons(albedo, log_s, 3 * patch).item() == pytest.approx(math.log(3) ** 2, rel=1e-5)


def test_domain_cross_entropy() -> None:
    is_real = torch.tensor([False, True, True])
    assert domain_cross_entropy(torch.zeros(3, 2), is_real).item() == pytest.approx(math.log(2))
    confident = torch.tensor([[10.0, -10.0], [-10.0, 10.0], [-10.0, 10.0]])
    assert domain_cross_entropy(confident, is_real).item() < 1e-6


def test_total_is_the_weighted_sum_of_parts() -> None:
    outputs, batch = _outputs_and_batch(3)
    loss, parts = total_loss(outputs, batch, n=15.0)
    expected = (parts["i_sh"] + parts["d_sh"] + parts["rs_mse"] + parts["rs_recons"]
                + da_lambda(15.0) * parts["da"])
    torch.testing.assert_close(loss.detach(), expected)
    assert parts["da_lambda"].item() == pytest.approx(da_lambda(15.0))
    # at epoch 0 the domain term is switched off entirely
    loss0, parts0 = total_loss(outputs, batch, n=0.0)
    torch.testing.assert_close(loss0.detach(), loss.detach() - da_lambda(15.0) * parts["da"])


def test_real_samples_feed_only_the_domain_loss() -> None:
    outputs, batch = _outputs_and_batch(4)
    batch["is_real"] = torch.tensor([False, True, False, True])
    syn = ~batch["is_real"]
    for key in ("light_sh", "depth_sh", "albedo", "shading", "patch_7x7"):
        batch[key][~syn] = float("nan")  # real samples have no targets
    loss, parts = total_loss(outputs, batch, n=60.0)
    assert torch.isfinite(loss)

    # supervised parts equal those of the synthetic rows alone
    sub_out = {k: v[syn] for k, v in outputs.items()}
    sub_batch = {k: v[syn] for k, v in batch.items()}
    _, sub_parts = total_loss(sub_out, sub_batch, n=60.0)
    for k in ("i_sh", "d_sh", "rs_mse", "rs_recons"):
        torch.testing.assert_close(parts[k], sub_parts[k])

    loss.backward()
    for key in ("light_sh", "depth_sh", "albedo", "log_shading"):
        assert (outputs[key].grad[~syn] == 0).all(), key
        assert (outputs[key].grad[syn] != 0).any(), key
    assert (outputs["domain_logits"].grad[~syn] != 0).all()


def test_all_real_batch_has_only_domain_loss() -> None:
    outputs, batch = _outputs_and_batch(2)
    batch["is_real"][:] = True
    loss, parts = total_loss(outputs, batch, n=60.0)
    assert parts["i_sh"] == 0 and parts["rs_recons"] == 0
    torch.testing.assert_close(loss.detach(), da_lambda(60.0) * parts["da"])


def test_masked_shading_cells_are_left_out_of_the_intrinsic_losses() -> None:
    albedo = torch.full((1, 3, 7, 7), 0.25)
    log_s = torch.full((1, 1, 7, 7), math.log(2.0))
    target = torch.full((1, 1, 7, 7), 2.0)
    patch = albedo * 2.0
    window_patch = patch.clone()
    window_patch[..., :2, :] = 3e3  # a window in the top rows of the patch: sky over albedo ~0
    target[..., :2, :] = float("nan")  # the dataset masks those cells
    assert rs_mse(albedo, log_s, albedo, target).item() == pytest.approx(0.0, abs=1e-10)
    assert rs_recons(albedo, log_s, window_patch, torch.isfinite(target)).item() == pytest.approx(0.0, abs=1e-10)
    assert rs_recons(albedo, log_s, window_patch).item() > 10  # unmasked, the window dominates the loss
    # the measured cells still count: shading off by e on the 35 kept cells is 1 on average
    off = rs_mse(albedo, log_s, albedo, target * math.e)
    assert off.item() == pytest.approx(1.0, rel=1e-5)
    # gradients stay finite through masked cells
    log_s = log_s.clone().requires_grad_()
    rs_mse(albedo, log_s, albedo, target).backward()
    assert torch.isfinite(log_s.grad).all() and (log_s.grad[..., :2, :] == 0).all()
