"""ViT-Base/16 and ViT-Large/16: the frozen class-token feature, projected down to 128."""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path
from typing import ClassVar

import torch
from torch import nn

from train.models.base import FrozenBackbone, Recipe, mlp
from train.models.cnn import IMAGENET_224, torchvision_net
from train.models.registry import register
from train.weights import TORCHVISION

# The paper's appendix; the reference code's ViT-B config differs (768→512→256→128).
PROJECTIONS = {"vit_b_16": [768, 384, 192, 128], "vit_l_16": [1024, 512, 256, 128]}


class _ClassToken(nn.Module):
    """torchvision's ViT up to the encoder's output, keeping the class token (one pass only)."""

    def __init__(self, vit: nn.Module) -> None:
        super().__init__()
        self.vit = vit

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        tokens = self.vit._process_input(x)
        cls = self.vit.class_token.expand(tokens.shape[0], -1, -1)
        return self.vit.encoder(torch.cat([cls, tokens], dim=1))[:, 0]


def projection(sizes: list[int]) -> nn.Sequential:
    """Linear → BatchNorm1d → ReLU → Dropout(0.1) per step, the last step a plain Linear."""
    layers: list[nn.Module] = []
    for a, b in pairwise(sizes[:-1]):
        layers += [nn.Linear(a, b), nn.BatchNorm1d(b), nn.ReLU(), nn.Dropout(0.1)]
    layers.append(nn.Linear(sizes[-2], sizes[-1]))
    return nn.Sequential(*layers)


class ViT(FrozenBackbone):
    family: ClassVar[str] = "vit"
    recipe: ClassVar[Recipe] = Recipe(lr=1e-4, batch_size=8, weight_decay=0.01)


def vit(name: str, arch: str, pretrained: bool, weights_dir: Path | None) -> ViT:
    backbone = _ClassToken(torchvision_net(arch, pretrained, weights_dir))
    sizes = PROJECTIONS[arch]
    return ViT(name, IMAGENET_224, sizes[-1], backbone, projection(sizes), mlp([sizes[-1], 64, 64, 6]))


@register("vit-base-128", TORCHVISION["vit_b_16"])
def vit_base_128(name: str, pretrained: bool = True, weights_dir: Path | None = None) -> ViT:
    return vit(name, "vit_b_16", pretrained, weights_dir)


@register("vit-large-128", TORCHVISION["vit_l_16"])
def vit_large_128(name: str, pretrained: bool = True, weights_dir: Path | None = None) -> ViT:
    return vit(name, "vit_l_16", pretrained, weights_dir)
