"""SVLightNet: shapes, encoder sizes, coordinate mask, gradient reversal, determinism, training."""

from __future__ import annotations

import pytest
import torch

from svlight.train.densenet import DenseNet121
from svlight.train.grl import GradientReversal, reverse_gradient
from svlight.train.losses import total_loss
from svlight.train.model import DomainDiscriminator, SVLightNet, coordinate_mask


def _inputs(b: int, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    image = torch.rand(b, 3, 256, 341, generator=g)
    patch = torch.rand(b, 3, 150, 150, generator=g)
    mask = coordinate_mask(torch.rand(b, generator=g), torch.rand(b, generator=g))
    return image, patch, mask


@pytest.fixture(scope="module")
def model() -> SVLightNet:
    torch.manual_seed(0)
    return SVLightNet()


def test_forward_shapes_and_ranges(model: SVLightNet) -> None:
    model.train()
    out = model(*_inputs(2))
    expected = {"light_sh": (2, 36, 3), "depth_sh": (2, 36), "albedo": (2, 3, 7, 7),
                "shading": (2, 1, 7, 7), "log_shading": (2, 1, 7, 7), "domain_logits": (2, 2),
                "z": (2, 1024)}
    assert {k: tuple(v.shape) for k, v in out.items()} == expected
    assert ((out["albedo"] > 0) & (out["albedo"] < 1)).all()
    torch.testing.assert_close(out["shading"], out["log_shading"].exp())


def test_encoders_flatten_to_paper_sizes(model: SVLightNet) -> None:
    model.eval()
    with torch.inference_mode():
        z_g, g_maps = model.global_encoder(torch.zeros(1, 1025, 16, 21))
        z_l, l_maps = model.local_encoder(torch.zeros(1, 1024, 9, 9))
    assert z_g.shape == (1, 5120) and z_l.shape == (1, 512)
    assert [tuple(m.shape[1:]) for m in g_maps] == [(1024, 16, 21), (256, 8, 10)]
    assert [tuple(m.shape[1:]) for m in l_maps] == [(512, 9, 9), (128, 4, 4)]


def test_wrong_input_size_is_rejected(model: SVLightNet) -> None:
    image, patch, mask = _inputs(1)
    with pytest.raises(ValueError, match="image"):
        model(image[..., :340], patch, mask)


def test_coordinate_mask_cell_and_patch_footprint() -> None:
    m = coordinate_mask(torch.tensor([0.0, 0.5, 1.0]), torch.tensor([0.0, 0.5, 1.0]))
    assert m.shape == (3, 1, 16, 21) and (m.sum(dim=(1, 2, 3)) == 1).all()
    assert m[0, 0, 0, 0] == 1 and m[1, 0, 8, 10] == 1 and m[2, 0, 15, 20] == 1
    # 150×150 patch centred in a 341×256 image: rows cover v ∈ [0.207, 0.793] -> cells 3..12,
    # columns u ∈ [0.280, 0.720] -> cells 5..15.
    fp = coordinate_mask(torch.tensor([0.5]), torch.tensor([0.5]),
                         patch_extent=(150 / 341, 150 / 256))[0, 0]
    rows, cols = fp.nonzero(as_tuple=True)
    assert (rows.min(), rows.max(), cols.min(), cols.max()) == (3, 12, 5, 15)
    assert fp.sum() == 10 * 11


def test_gradient_reversal_flips_and_scales() -> None:
    x = torch.randn(3, 5, requires_grad=True)
    w = torch.randn(3, 5)
    y = reverse_gradient(x, 0.7)
    assert torch.equal(y, x)
    (y * w).sum().backward()
    torch.testing.assert_close(x.grad, -0.7 * w)

    x.grad = None
    (GradientReversal(2.0)(x) * w).sum().backward()
    torch.testing.assert_close(x.grad, -2.0 * w)


def test_discriminator_behind_grl_sends_minus_lambda_gradient() -> None:
    torch.manual_seed(0)
    disc = DomainDiscriminator(16)
    z = torch.randn(4, 16, requires_grad=True)
    labels = torch.tensor([0, 1, 0, 1])
    torch.nn.functional.cross_entropy(disc(z), labels).backward()
    plain_z, plain_w = z.grad.clone(), disc.net[0].weight.grad.clone()
    z.grad = None
    disc.zero_grad()
    torch.nn.functional.cross_entropy(disc(reverse_gradient(z, 0.3)), labels).backward()
    torch.testing.assert_close(z.grad, -0.3 * plain_z)
    torch.testing.assert_close(disc.net[0].weight.grad, plain_w)  # discriminator unaffected


def test_deterministic_under_manual_seed() -> None:
    inputs = _inputs(2, seed=3)
    outs = []
    for seed in (11, 11, 12):
        torch.manual_seed(seed)
        net = SVLightNet().eval()
        with torch.inference_mode():
            outs.append(net(*inputs)["light_sh"])
    assert torch.equal(outs[0], outs[1])
    assert not torch.allclose(outs[0], outs[2])


def test_load_imagenet_trunks_fills_both_paths() -> None:
    torch.manual_seed(4)
    source = DenseNet121().state_dict()
    torch.manual_seed(5)
    net = SVLightNet()
    reports = net.load_imagenet_trunks(source)
    for trunk, report in zip((net.global_trunk, net.local_trunk), reports):
        assert "classifier.weight" in report.ignored
        for k, v in trunk.state_dict().items():
            assert torch.equal(v, source[k]), k


def test_adam_steps_lower_the_total_loss() -> None:
    torch.manual_seed(0)
    net = SVLightNet().train()
    g = torch.Generator().manual_seed(1)
    image, patch, mask = _inputs(2, seed=2)
    batch = {
        "is_real": torch.tensor([False, True]),
        "light_sh": torch.randn(2, 36, 3, generator=g),
        "depth_sh": torch.randn(2, 36, generator=g),
        "albedo": torch.rand(2, 3, 7, 7, generator=g) * 0.8 + 0.1,
        "shading": torch.rand(2, 1, 7, 7, generator=g) + 0.5,
        "patch_7x7": torch.rand(2, 3, 7, 7, generator=g) * 0.8 + 0.1,
    }
    opt = torch.optim.Adam(net.parameters(), lr=1e-4, betas=(0.9, 0.999))
    losses = []
    for _ in range(4):
        loss, parts = total_loss(net(image, patch, mask), batch, n=30.0)
        assert torch.isfinite(loss)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert losses[-1] < 0.8 * losses[0], losses
