"""DenseNet-121: torchvision parameter layout, trunk cut point, torchvision state-dict loading."""

from __future__ import annotations

import re

import pytest
import torch

from svlight.train.densenet import (
    DenseNet121,
    DenseNet121Trunk,
    load_torchvision_state_dict,
    trunk_out_channels,
)

# Shapes as torchvision's densenet121 has them (torchvision.models.densenet121().state_dict()).
TORCHVISION_SHAPES = {
    "features.conv0.weight": (64, 3, 7, 7),
    "features.norm0.running_var": (64,),
    "features.denseblock1.denselayer1.norm1.weight": (64,),
    "features.denseblock1.denselayer1.conv1.weight": (128, 64, 1, 1),
    "features.denseblock1.denselayer6.conv2.weight": (32, 128, 3, 3),
    "features.transition1.conv.weight": (128, 256, 1, 1),
    "features.transition2.conv.weight": (256, 512, 1, 1),
    "features.denseblock3.denselayer1.norm1.weight": (256,),
    "features.denseblock3.denselayer24.conv2.weight": (32, 128, 3, 3),
    "features.transition3.norm.weight": (1024,),
    "features.denseblock4.denselayer16.conv1.weight": (128, 992, 1, 1),
    "features.norm5.bias": (1024,),
    "classifier.weight": (1000, 1024),
    "classifier.bias": (1000,),
}
NOT_IN_TRUNK = ("features.transition3.", "features.denseblock4.", "features.norm5.", "classifier.")


def _randomise_bn_stats(model: torch.nn.Module, seed: int) -> None:
    # Fresh BN layers have mean 0 / var 1 everywhere; random stats make loading mistakes visible.
    g = torch.Generator().manual_seed(seed)
    for m in model.modules():
        if isinstance(m, torch.nn.BatchNorm2d):
            m.running_mean.copy_(torch.randn(m.running_mean.shape, generator=g) * 0.1)
            m.running_var.copy_(torch.rand(m.running_var.shape, generator=g) + 0.5)
            m.weight.data.copy_(torch.rand(m.weight.shape, generator=g) + 0.5)
            m.bias.data.copy_(torch.randn(m.bias.shape, generator=g) * 0.1)


def _to_old_style(state_dict: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """Rename to pre-0.4 torchvision keys (denselayerN.norm.1.weight), drop num_batches_tracked."""
    out = {}
    for k, v in state_dict.items():
        if k.endswith("num_batches_tracked"):
            continue
        out[re.sub(r"(denselayer\d+)\.(norm|conv)([12])\.", r"\1.\2.\3.", k)] = v
    return out


def test_full_model_matches_torchvision_layout() -> None:
    model = DenseNet121()
    sd = model.state_dict()
    assert sum(p.numel() for p in model.parameters()) == 7_978_856
    # 120 convs + 121 batch norms (5 entries each) + classifier weight and bias
    assert len(sd) == 120 + 121 * 5 + 2
    for key, shape in TORCHVISION_SHAPES.items():
        assert tuple(sd[key].shape) == shape, key


def test_trunk_is_the_full_model_up_to_denseblock3() -> None:
    full = DenseNet121().state_dict()
    trunk = DenseNet121Trunk(n_blocks=3).state_dict()
    expected = {k for k in full if not k.startswith(NOT_IN_TRUNK)}
    assert set(trunk) == expected
    assert all(trunk[k].shape == full[k].shape for k in trunk)
    assert trunk_out_channels(3) == 1024


@pytest.mark.parametrize(("hw", "out_hw"), [((256, 341), (16, 21)), ((150, 150), (9, 9))])
def test_trunk_output_size(hw: tuple[int, int], out_hw: tuple[int, int]) -> None:
    trunk = DenseNet121Trunk().eval()
    with torch.inference_mode():
        y = trunk(torch.zeros(1, 3, *hw))
    assert tuple(y.shape) == (1, 1024, *out_hw)


def test_old_style_keys_load_back_exactly(tmp_path) -> None:
    torch.manual_seed(1)
    source = DenseNet121()
    _randomise_bn_stats(source, seed=2)
    source.eval()
    old = _to_old_style(source.state_dict())
    assert "features.denseblock2.denselayer3.norm.2.running_var" in old
    path = tmp_path / "densenet121_old.pth"
    torch.save(old, path)

    torch.manual_seed(3)
    target = DenseNet121()
    report = load_torchvision_state_dict(target, path)
    target.eval()
    assert report.renamed == 58 * (4 + 4 + 1 + 1)  # per dense layer: two BNs, two convs
    assert report.ignored == []
    assert all(k.endswith("num_batches_tracked") for k in report.missing)
    x = torch.rand(1, 3, 64, 80, generator=torch.Generator().manual_seed(4))
    with torch.inference_mode():
        assert torch.equal(target(x), source(x))


def test_trunk_loads_torchvision_dict_and_lists_unused_keys() -> None:
    torch.manual_seed(5)
    source = DenseNet121()
    _randomise_bn_stats(source, seed=6)
    source.eval()
    old = _to_old_style(source.state_dict())

    trunk = DenseNet121Trunk()
    report = load_torchvision_state_dict(trunk, old)
    trunk.eval()
    assert report.ignored and all(k.startswith(NOT_IN_TRUNK) for k in report.ignored)
    assert len(report.ignored) == sum(k.startswith(NOT_IN_TRUNK) for k in old)
    names = list(dict(source.features.named_children()))
    upto_block3 = source.features[: names.index("denseblock3") + 1]
    x = torch.rand(1, 3, 96, 96, generator=torch.Generator().manual_seed(7))
    with torch.inference_mode():
        assert torch.equal(trunk(x), upto_block3(x))


def test_shape_mismatch_names_the_key() -> None:
    sd = DenseNet121().state_dict()
    sd["features.transition2.conv.weight"] = torch.zeros(256, 511, 1, 1)
    with pytest.raises(ValueError, match=r"features\.transition2\.conv\.weight"):
        load_torchvision_state_dict(DenseNet121Trunk(), sd)


def test_missing_keys_raise_unless_not_strict() -> None:
    sd = DenseNet121().state_dict()
    del sd["features.denseblock1.denselayer2.conv1.weight"]
    with pytest.raises(KeyError, match="denselayer2"):
        load_torchvision_state_dict(DenseNet121Trunk(), sd)
    report = load_torchvision_state_dict(DenseNet121Trunk(), sd, strict=False)
    assert report.missing == ["features.denseblock1.denselayer2.conv1.weight"]
