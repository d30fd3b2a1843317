"""Training losses of Garon et al. 2019 (eqs. 1-5).

L = L_ish + L_dsh + L_rs-mse + L_rs-recons + λ·L_da.

Batch keys read by :func:`total_loss` (B samples, synthetic and real mixed):

- ``is_real``   ``[B]`` bool: real (unlabelled) photographs; they contribute to ``L_da`` only and
  their other targets are never read (they may hold anything, NaN included);
- ``light_sh``  ``[B,36,3]`` light SH; ``depth_sh`` ``[B,36]`` depth SH;
- ``albedo``    ``[B,3,7,7]`` linear albedo; ``shading`` ``[B,1,7,7]`` linear grey shading;
- ``patch_7x7`` ``[B,3,7,7]`` the local patch at 7×7, linear, with the exposure of ``shading``.

Choices where the paper leaves room:

- SH losses average over all 36 coefficients (degrees 0-5) per channel; the paper's sum bound
  l = 0..4 contradicts its own 36-value normaliser and the 5th-order SH it predicts.
- Albedo, shading and patch enter the intrinsic losses as logs, ``log(max(x, LOG_EPS))``.
- Cells whose shading target is NaN (masked by the dataset: a window, the sky or an emitter fills
  them, docs/dataset.md) are left out of both intrinsic losses: their albedo is no surface's and
  their log-shading target would be a radiance over ~0, which the loss would chase (loss spikes).
- ``L_da`` is the *mean* cross-entropy over the batch (the paper writes a sum), so that its scale
  does not depend on the batch size, like the other terms. It uses every sample, synthetic
  (label 0) and real (label 1).
- λ weights ``L_da`` in the total, as in eq. 5; with the model's gradient-reversal λ left at 1,
  the discriminator then learns at rate λ and the encoders receive −λ times its gradient.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor
from torch.nn import functional as F

LOG_EPS = 1e-4
DA_EPOCHS = 60.0


def da_lambda(n: float, total: float = DA_EPOCHS) -> float:
    """Domain-adaptation weight 2/(1+exp(−8n/total)) − 1: 0 at n=0, → 1 as n grows (n in epochs)."""
    return 2.0 / (1.0 + math.exp(-8.0 * n / total)) - 1.0


def _safe_log(x: Tensor) -> Tensor:
    return torch.log(x.clamp_min(LOG_EPS))


def sh_mse(pred: Tensor, target: Tensor) -> Tensor:
    """Mean squared error over every coefficient (L_i-sh for [B,36,3], L_d-sh for [B,36])."""
    return F.mse_loss(pred, target)


def _masked_mse(pred: Tensor, target: Tensor, mask: Tensor | None) -> Tensor:
    """MSE over the elements where ``mask`` (broadcast to ``pred``) is True; 0 when none is."""
    if mask is None:
        return F.mse_loss(pred, target)
    mask = mask.expand_as(pred)
    diff = torch.where(mask, pred - torch.where(mask, target, torch.zeros_like(target)), torch.zeros_like(pred))
    return (diff ** 2).sum() / mask.sum().clamp_min(1)


def shading_mask(shading_target: Tensor) -> Tensor:
    """Cells with a measured shading target (``[B,1,7,7]`` bool): NaN marks a masked cell."""
    return torch.isfinite(shading_target)


def rs_mse(albedo: Tensor, log_shading: Tensor, albedo_target: Tensor,
           shading_target: Tensor) -> Tensor:
    """L_rs-mse: MSE of log-albedo plus MSE of log-shading against the targets, over measured cells."""
    mask = shading_mask(shading_target)
    return (_masked_mse(_safe_log(albedo), _safe_log(albedo_target), mask)
            + _masked_mse(log_shading, _safe_log(shading_target), mask))


def rs_recons(albedo: Tensor, log_shading: Tensor, patch: Tensor, mask: Tensor | None = None) -> Tensor:
    """L_rs-recons: MSE between log(patch) and log-albedo + log-shading (grey shading broadcast).

    ``mask`` (``[B,1,7,7]``, e.g. ``shading_mask`` of the targets) leaves cells out.
    """
    return _masked_mse(_safe_log(albedo) + log_shading, _safe_log(patch), mask)


def domain_cross_entropy(logits: Tensor, is_real: Tensor) -> Tensor:
    """L_da: mean cross-entropy of the discriminator, label 1 for real samples, 0 for synthetic."""
    return F.cross_entropy(logits, is_real.long())


def total_loss(outputs: dict[str, Tensor], batch: dict[str, Tensor],
               n: float, total: float = DA_EPOCHS) -> tuple[Tensor, dict[str, Tensor]]:
    """Eq. 5 on a mixed batch; ``n`` is the (fractional) epoch. Returns (loss, detached parts)."""
    is_real = batch["is_real"].to(torch.bool)
    syn = ~is_real
    lam = da_lambda(n, total)
    l_da = domain_cross_entropy(outputs["domain_logits"], is_real)
    if syn.any():
        # Index rather than multiply by a mask: real samples' targets may be NaN placeholders.
        l_ish = sh_mse(outputs["light_sh"][syn], batch["light_sh"][syn])
        l_dsh = sh_mse(outputs["depth_sh"][syn], batch["depth_sh"][syn])
        albedo, log_s = outputs["albedo"][syn], outputs["log_shading"][syn]
        l_rs = rs_mse(albedo, log_s, batch["albedo"][syn], batch["shading"][syn])
        l_rec = rs_recons(albedo, log_s, batch["patch_7x7"][syn], shading_mask(batch["shading"][syn]))
    else:
        l_ish = l_dsh = l_rs = l_rec = l_da.new_zeros(())
    loss = l_ish + l_dsh + l_rs + l_rec + lam * l_da
    parts = {"i_sh": l_ish, "d_sh": l_dsh, "rs_mse": l_rs, "rs_recons": l_rec, "da": l_da,
             "total": loss}
    parts = {k: v.detach() for k, v in parts.items()}
    parts["da_lambda"] = torch.tensor(lam)
    return loss, parts
