"""SVLightNet: the spatially-varying lighting network of Garon et al. 2019 (§4, fig. 3).

Inputs (RGB in [0, 1], i.e. LDR after exposure and camera response; ImageNet normalisation for the
pretrained DenseNet trunks is applied inside):

- ``image``      ``[B,3,256,341]``  the whole picture (the paper's 341×256, W×H);
- ``patch``      ``[B,3,150,150]``  a crop centred on the probe pixel;
- ``coord_mask`` ``[B,1,16,21]``    binary mask on the global feature grid
  (:func:`coordinate_mask`).

Data flow::

    image -> DenseNet121Trunk (3 blocks) -> 1024×16×21 ‖ mask -> 1025×16×21
          -> fire-512-1024, pool -> fire-256-256, pool -> 256×4×5 -> z_g (5120)
    patch -> DenseNet121Trunk (own weights) -> 1024×9×9
          -> fire-512-512 (9×9, skip) , pool -> fire-128-128, pool -> 128×2×2 -> z_l (512)
    [z_g ‖ z_l] -> FC 1024, ELU -> z (z_i in the paper)
    z -> FC 108 -> light_sh [B,36,3];  z -> FC 36 -> depth_sh [B,36]
    z -> FC 64 -> 4×4×4 -> decoder -> albedo [B,3,7,7], shading [B,1,7,7]
    z -> GRL(λ) -> FC 64, ELU, BN -> FC 32, ELU, BN -> FC 2 -> domain_logits [B,2]

Decoder, 4×4 -> 7×7. The paper gives three layers (conv3-128, conv3-128, conv1-4), a "2×
upsample after the first convolution to allow skip links" with the local encoder, and a 7×7 output.
Our reading: conv3-128 ('same') + ELU + BN at 4×4; a 2× upsample in the sample-spacing sense,
bilinear with aligned corners, which maps n samples to 2n−1 (4 -> 7: one new sample between each
pair, no extrapolation at the borders); a U-Net-style skip link (the paper cites U-Net) that
centre-crops the local fire-512-512 map from 9×9 to 7×7 and concatenates it; conv3-128 ('same') +
ELU + BN; conv1-4. No resampling layer is learnt, so the decoder keeps exactly three layers.

Decoder outputs. The paper's losses are on log-reflectance R and log-shading S and it puts a sigmoid
on "the 3 albedo channels" only. A sigmoid lands in (0, 1), the range of a *linear* albedo, so
``albedo`` is linear and R = log(albedo) is taken in the loss; the shading channel has no
activation, so it *is* the log-shading: it is returned as ``log_shading`` and, for convenience,
as linear ``shading = exp(log_shading)``.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from .checkpoint import CheckpointError, load_weights_file
from .densenet import DenseNet121Trunk, LoadReport, load_torchvision_state_dict
from .fire import FireEncoder
from .grl import reverse_gradient

IMAGE_HW = (256, 341)
PATCH_HW = (150, 150)
MASK_HW = (16, 21)
GLOBAL_FIRES = ((512, 1024), (256, 256))
LOCAL_FIRES = ((512, 512), (128, 128))
GLOBAL_DIM = 5120
LOCAL_DIM = 512
LATENT_DIM = 1024
N_SH = 36
DECODER_SEED_SHAPE = (4, 4, 4)
DECODER_OUT_HW = (7, 7)
DECODER_WIDTH = 128
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


def coordinate_mask(
    u: Tensor, v: Tensor, grid_hw: tuple[int, int] = MASK_HW,
    patch_extent: tuple[float, float] | None = None,
) -> Tensor:
    """Binary ``[B,1,H,W]`` mask from normalised probe coordinates ``u`` (right), ``v`` (down).

    With ``patch_extent=None`` only the cell containing the probe is 1. Given the patch's size as a
    fraction of the image (``(width, height)``, e.g. ``(150/341, 150/256)``), every cell the patch
    overlaps is 1, the paper's "elements corresponding to the local patch".
    """
    u = torch.as_tensor(u, dtype=torch.float32).reshape(-1, 1, 1)
    v = torch.as_tensor(v, dtype=torch.float32).reshape(-1, 1, 1)
    gh, gw = grid_hw
    rows = torch.arange(gh, dtype=torch.float32).reshape(1, gh, 1)
    cols = torch.arange(gw, dtype=torch.float32).reshape(1, 1, gw)
    if patch_extent is None:
        r = (v * gh).floor().clamp(0, gh - 1)
        c = (u * gw).floor().clamp(0, gw - 1)
        mask = (rows == r) & (cols == c)
    else:
        half_w, half_h = patch_extent[0] / 2, patch_extent[1] / 2
        # cell [k/n, (k+1)/n) overlaps [centre − half, centre + half]
        row_hit = ((rows + 1) / gh > v - half_h) & (rows / gh < v + half_h)
        col_hit = ((cols + 1) / gw > u - half_w) & (cols / gw < u + half_w)
        mask = row_hit & col_hit
    return mask.unsqueeze(1).float()


def _centre_crop(x: Tensor, hw: tuple[int, int]) -> Tensor:
    top = (x.shape[-2] - hw[0]) // 2
    left = (x.shape[-1] - hw[1]) // 2
    return x[..., top:top + hw[0], left:left + hw[1]]


class AlbedoShadingDecoder(nn.Module):
    """4×4×4 seed -> conv3-128 -> 2× upsample (corner-aligned) ‖ skip -> conv3-128 -> conv1-4."""

    def __init__(self, skip_ch: int, width: int = DECODER_WIDTH) -> None:
        super().__init__()
        seed_ch = DECODER_SEED_SHAPE[0]
        self.conv1 = nn.Conv2d(seed_ch, width, kernel_size=3, padding=1)
        self.norm1 = nn.BatchNorm2d(width)
        self.conv2 = nn.Conv2d(width + skip_ch, width, kernel_size=3, padding=1)
        self.norm2 = nn.BatchNorm2d(width)
        self.conv3 = nn.Conv2d(width, 4, kernel_size=1)
        self.act = nn.ELU()

    def forward(self, seed: Tensor, skip: Tensor) -> tuple[Tensor, Tensor]:
        """Return ``(albedo [B,3,7,7] in (0,1), log_shading [B,1,7,7])``."""
        x = self.norm1(self.act(self.conv1(seed)))
        out_hw = (2 * x.shape[-2] - 1, 2 * x.shape[-1] - 1)
        x = nn.functional.interpolate(x, size=out_hw, mode="bilinear", align_corners=True)
        x = torch.cat([x, _centre_crop(skip, out_hw)], dim=1)
        x = self.norm2(self.act(self.conv2(x)))
        x = self.conv3(x)
        return torch.sigmoid(x[:, :3]), x[:, 3:]


class DomainDiscriminator(nn.Module):
    """FC 64 -> ELU -> BN -> FC 32 -> ELU -> BN -> FC 2 (logits: 0 synthetic, 1 real)."""

    def __init__(self, in_dim: int = LATENT_DIM) -> None:
        super().__init__()
        self.net = nn.Sequential(
            nn.Linear(in_dim, 64), nn.ELU(), nn.BatchNorm1d(64),
            nn.Linear(64, 32), nn.ELU(), nn.BatchNorm1d(32),
            nn.Linear(32, 2),
        )

    def forward(self, z: Tensor) -> Tensor:
        return self.net(z)


class SVLightNet(nn.Module):
    """Global + local DenseNet/Fire paths, FC-1024 latent, SH/depth/intrinsics heads, GRL critic."""

    def __init__(self) -> None:
        super().__init__()
        self.global_trunk = DenseNet121Trunk(n_blocks=3)
        self.local_trunk = DenseNet121Trunk(n_blocks=3)
        trunk_ch = self.global_trunk.out_channels
        self.global_encoder = FireEncoder(trunk_ch + 1, GLOBAL_FIRES)  # +1: coordinate mask
        self.local_encoder = FireEncoder(trunk_ch, LOCAL_FIRES)
        self.latent = nn.Sequential(nn.Linear(GLOBAL_DIM + LOCAL_DIM, LATENT_DIM), nn.ELU())
        self.light_head = nn.Linear(LATENT_DIM, N_SH * 3)
        self.depth_head = nn.Linear(LATENT_DIM, N_SH)
        self.decoder_seed = nn.Linear(LATENT_DIM, DECODER_SEED_SHAPE[0] * DECODER_SEED_SHAPE[1]
                                      * DECODER_SEED_SHAPE[2])
        self.decoder = AlbedoShadingDecoder(skip_ch=LOCAL_FIRES[0][1])
        self.discriminator = DomainDiscriminator(LATENT_DIM)
        self.register_buffer("pixel_mean", torch.tensor(IMAGENET_MEAN).reshape(1, 3, 1, 1),
                             persistent=False)
        self.register_buffer("pixel_std", torch.tensor(IMAGENET_STD).reshape(1, 3, 1, 1),
                             persistent=False)

    def load_imagenet_trunks(
        self, state_dict_or_path: dict[str, Tensor] | str,
    ) -> tuple[LoadReport, LoadReport]:
        """Load torchvision densenet121 weights into both trunks; returns (global, local)."""
        if not isinstance(state_dict_or_path, dict):
            path = state_dict_or_path
            state_dict_or_path = load_weights_file(path)
            if not isinstance(state_dict_or_path, dict):
                raise CheckpointError(f"{path}: expected a state dict, found {type(state_dict_or_path).__name__}")
        return (load_torchvision_state_dict(self.global_trunk, state_dict_or_path),
                load_torchvision_state_dict(self.local_trunk, state_dict_or_path))

    def forward(self, image: Tensor, patch: Tensor, coord_mask: Tensor,
                grl_lambda: float = 1.0) -> dict[str, Tensor]:
        """Run both paths; ``grl_lambda`` scales the reversed gradient sent back to ``z``."""
        b = image.shape[0]
        _check_shape("image", image, (b, 3, *IMAGE_HW))
        _check_shape("patch", patch, (b, 3, *PATCH_HW))
        _check_shape("coord_mask", coord_mask, (b, 1, *MASK_HW))

        g = self.global_trunk((image - self.pixel_mean) / self.pixel_std)
        g = torch.cat([g, coord_mask.to(g.dtype)], dim=1)
        z_g, _ = self.global_encoder(g)
        loc = self.local_trunk((patch - self.pixel_mean) / self.pixel_std)
        z_l, local_maps = self.local_encoder(loc)
        # The FC sizes are fixed by the paper; catch any drift in the pooling arithmetic here.
        assert z_g.shape[1] == GLOBAL_DIM, f"global encoder gives {z_g.shape[1]}, not {GLOBAL_DIM}"
        assert z_l.shape[1] == LOCAL_DIM, f"local encoder gives {z_l.shape[1]}, not {LOCAL_DIM}"

        z = self.latent(torch.cat([z_g, z_l], dim=1))
        seed = self.decoder_seed(z).reshape(b, *DECODER_SEED_SHAPE)
        albedo, log_shading = self.decoder(seed, local_maps[0])
        return {
            "light_sh": self.light_head(z).reshape(b, N_SH, 3),
            "depth_sh": self.depth_head(z),
            "albedo": albedo,
            "shading": torch.exp(log_shading),
            "log_shading": log_shading,
            "domain_logits": self.discriminator(reverse_gradient(z, grl_lambda)),
            "z": z,
        }


def _check_shape(name: str, x: Tensor, expected: tuple[int, ...]) -> None:
    if tuple(x.shape) != expected:
        raise ValueError(f"{name} must have shape {expected}, got {tuple(x.shape)}")
