"""DenseNet-121 in plain PyTorch, parameter-compatible with torchvision's ``densenet121``.

Parameter names follow torchvision exactly (``features.conv0``, ``features.denseblock1.denselayer1
.norm1``, ``features.transition1.conv``, ``features.norm5``, ``classifier``) so that ImageNet
weights saved by torchvision load without renaming; torchvision itself is not needed.

Where the trunk stops (Garon et al. 2019, §4.1): the paper feeds "the three first blocks" of
DenseNet-121 and concatenates a 16×21 coordinate mask to the resulting feature map. A 256×341
(H×W) image is 16×21 after conv0/pool0 (÷4) and transitions 1 and 2 (÷2 each); transition3 would
halve it to 8×10. So the trunk ends right *after denseblock3*, before transition3:

====================  =======================  =====================
input (C×H×W)         after denseblock3        (after transition3)
====================  =======================  =====================
3×256×341 (global)    1024×16×21               not used (512×8×10)
3×150×150 (local)     1024×9×9                 not used (512×4×4)
====================  =======================  =====================

The output is denseblock3's raw concatenation (no BN/ReLU: in DenseNet those belong to the next
transition, which the trunk does not include).
"""

from __future__ import annotations

import re
from collections import OrderedDict
from dataclasses import dataclass, field
from os import PathLike

import torch
from torch import Tensor, nn

from svlight.train.checkpoint import CheckpointError, load_weights_file

GROWTH_RATE = 32
BN_SIZE = 4
BLOCK_CONFIG = (6, 12, 24, 16)
NUM_INIT_FEATURES = 64
NUM_CLASSES = 1000

# torchvision's pre-0.4 checkpoints wrote "norm.1.weight" for what is now "norm1.weight".
_OLD_STYLE_KEY = re.compile(
    r"^(.*denselayer\d+\.(?:norm|relu|conv))\.((?:[12])\.(?:weight|bias|running_mean|running_var))$"
)


class DenseLayer(nn.Module):
    """BN-ReLU-conv1×1 (bottleneck) then BN-ReLU-conv3×3 producing ``growth`` new channels."""

    def __init__(self, in_ch: int, growth: int = GROWTH_RATE, bn_size: int = BN_SIZE) -> None:
        super().__init__()
        mid = bn_size * growth
        self.norm1 = nn.BatchNorm2d(in_ch)
        self.relu1 = nn.ReLU(inplace=True)
        self.conv1 = nn.Conv2d(in_ch, mid, kernel_size=1, stride=1, bias=False)
        self.norm2 = nn.BatchNorm2d(mid)
        self.relu2 = nn.ReLU(inplace=True)
        self.conv2 = nn.Conv2d(mid, growth, kernel_size=3, stride=1, padding=1, bias=False)

    def forward(self, x: Tensor) -> Tensor:
        y = self.conv1(self.relu1(self.norm1(x)))
        return self.conv2(self.relu2(self.norm2(y)))


class DenseBlock(nn.ModuleDict):
    """``n_layers`` dense layers, each fed the input concatenated with all earlier outputs."""

    def __init__(self, n_layers: int, in_ch: int, growth: int = GROWTH_RATE,
                 bn_size: int = BN_SIZE) -> None:
        super().__init__()
        for i in range(n_layers):
            self[f"denselayer{i + 1}"] = DenseLayer(in_ch + i * growth, growth, bn_size)

    def forward(self, x: Tensor) -> Tensor:
        feats = [x]
        for layer in self.values():
            feats.append(layer(torch.cat(feats, dim=1)))
        return torch.cat(feats, dim=1)


class Transition(nn.Sequential):
    """BN-ReLU-conv1×1 halving the channels, then 2×2 average pooling."""

    def __init__(self, in_ch: int, out_ch: int) -> None:
        super().__init__(OrderedDict([
            ("norm", nn.BatchNorm2d(in_ch)),
            ("relu", nn.ReLU(inplace=True)),
            ("conv", nn.Conv2d(in_ch, out_ch, kernel_size=1, stride=1, bias=False)),
            ("pool", nn.AvgPool2d(kernel_size=2, stride=2)),
        ]))


def trunk_out_channels(n_blocks: int) -> int:
    """Channels leaving dense block ``n_blocks`` (1024 for the paper's three blocks)."""
    ch = NUM_INIT_FEATURES
    for i, n_layers in enumerate(BLOCK_CONFIG[:n_blocks]):
        ch += n_layers * GROWTH_RATE
        if i + 1 < n_blocks:
            ch //= 2
    return ch


def _build_features(n_blocks: int) -> nn.Sequential:
    """conv0/norm0/relu0/pool0, then dense blocks and transitions up to block ``n_blocks``."""
    if not 1 <= n_blocks <= len(BLOCK_CONFIG):
        raise ValueError(f"n_blocks must be in 1..{len(BLOCK_CONFIG)}, got {n_blocks}")
    layers: OrderedDict[str, nn.Module] = OrderedDict([
        ("conv0", nn.Conv2d(3, NUM_INIT_FEATURES, kernel_size=7, stride=2, padding=3, bias=False)),
        ("norm0", nn.BatchNorm2d(NUM_INIT_FEATURES)),
        ("relu0", nn.ReLU(inplace=True)),
        ("pool0", nn.MaxPool2d(kernel_size=3, stride=2, padding=1)),
    ])
    ch = NUM_INIT_FEATURES
    for i, n_layers in enumerate(BLOCK_CONFIG[:n_blocks]):
        layers[f"denseblock{i + 1}"] = DenseBlock(n_layers, ch)
        ch += n_layers * GROWTH_RATE
        if i + 1 < n_blocks:
            layers[f"transition{i + 1}"] = Transition(ch, ch // 2)
            ch //= 2
    if n_blocks == len(BLOCK_CONFIG):
        layers["norm5"] = nn.BatchNorm2d(ch)
    return nn.Sequential(layers)


def _init_like_torchvision(module: nn.Module) -> None:
    # Same initialisation scheme as torchvision, so a from-scratch model behaves comparably.
    for m in module.modules():
        if isinstance(m, nn.Conv2d):
            nn.init.kaiming_normal_(m.weight)
        elif isinstance(m, nn.BatchNorm2d):
            nn.init.constant_(m.weight, 1.0)
            nn.init.constant_(m.bias, 0.0)
        elif isinstance(m, nn.Linear):
            nn.init.constant_(m.bias, 0.0)


class DenseNet121(nn.Module):
    """Full DenseNet-121 classifier (growth 32, bn_size 4, blocks 6-12-24-16): 7,978,856 params."""

    def __init__(self, num_classes: int = NUM_CLASSES) -> None:
        super().__init__()
        self.features = _build_features(len(BLOCK_CONFIG))
        self.classifier = nn.Linear(trunk_out_channels(len(BLOCK_CONFIG)), num_classes)
        _init_like_torchvision(self)

    def forward(self, x: Tensor) -> Tensor:
        y = torch.relu(self.features(x))
        y = torch.flatten(nn.functional.adaptive_avg_pool2d(y, 1), 1)
        return self.classifier(y)


class DenseNet121Trunk(nn.Module):
    """The first ``n_blocks`` dense blocks of DenseNet-121, ending right after the last of them.

    With the default ``n_blocks=3``: ``[B,3,H,W] -> [B,1024,H',W']``, 256×341 -> 16×21 and
    150×150 -> 9×9 (see the module docstring).
    """

    def __init__(self, n_blocks: int = 3) -> None:
        super().__init__()
        self.n_blocks = n_blocks
        self.out_channels = trunk_out_channels(n_blocks)
        self.features = _build_features(n_blocks)
        _init_like_torchvision(self)

    def forward(self, x: Tensor) -> Tensor:
        return self.features(x)


@dataclass
class LoadReport:
    """What :func:`load_torchvision_state_dict` did, key by key (module-side names)."""

    loaded: list[str] = field(default_factory=list)
    ignored: list[str] = field(default_factory=list)  # in the file, not in the module
    missing: list[str] = field(default_factory=list)  # in the module, not in the file
    renamed: int = 0  # old-style "norm.1" keys remapped


def _modernize_key(key: str) -> str:
    m = _OLD_STYLE_KEY.match(key)
    return m.group(1) + m.group(2) if m else key


def load_torchvision_state_dict(
    module: nn.Module,
    state_dict_or_path: dict[str, Tensor] | str | PathLike[str],
    strict: bool = True,
) -> LoadReport:
    """Copy a torchvision ``densenet121`` state dict into ``module`` (a trunk or full DenseNet121).

    Old-style keys (``denselayer1.norm.1.weight``) are renamed to the current form. Keys the module
    lacks (later blocks, ``classifier``) are ignored and listed. A shape mismatch always raises
    ``ValueError`` naming the key; a module key absent from the file raises when ``strict``
    (``num_batches_tracked`` buffers excepted: old checkpoints do not have them).
    """
    if isinstance(state_dict_or_path, dict):
        source = state_dict_or_path
    else:
        source = load_weights_file(state_dict_or_path)
        if not isinstance(source, dict):
            raise CheckpointError(f"{state_dict_or_path}: expected a state dict, found {type(source).__name__}")
    report = LoadReport()
    incoming: dict[str, Tensor] = {}
    for key, value in source.items():
        new_key = _modernize_key(key)
        report.renamed += new_key != key
        incoming[new_key] = value

    target = module.state_dict()
    for key, value in incoming.items():
        if key not in target:
            report.ignored.append(key)
        elif tuple(value.shape) != tuple(target[key].shape):
            raise ValueError(
                f"shape mismatch for {key!r}: checkpoint {tuple(value.shape)}, "
                f"module {tuple(target[key].shape)}"
            )
    report.missing = [k for k in target if k not in incoming]
    hard_missing = [k for k in report.missing if not k.endswith("num_batches_tracked")]
    if strict and hard_missing:
        raise KeyError(f"{len(hard_missing)} module keys missing from the checkpoint, "
                       f"first: {hard_missing[:5]}")

    to_load = {k: v for k, v in incoming.items() if k in target}
    module.load_state_dict(to_load, strict=False)
    report.loaded = sorted(to_load)
    return report
