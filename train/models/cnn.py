"""Proprioception-tuned CNNs: a frozen ImageNet backbone and a trained reductor (VGG-19,
ResNet-50 as in the paper, and EfficientNet-Lite0 for edge devices)."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

import torch
from torch import nn

from train import weights
from train.models.base import IMAGENET_MEAN, IMAGENET_STD, FrozenBackbone, InputSpec, Recipe, mlp
from train.models.registry import register

IMAGENET_256 = InputSpec(256, IMAGENET_MEAN, IMAGENET_STD)
IMAGENET_224 = InputSpec(224, IMAGENET_MEAN, IMAGENET_STD)


class VGG19(FrozenBackbone):
    family: ClassVar[str] = "vgg19"
    recipe: ClassVar[Recipe] = Recipe(lr=1e-3, batch_size=32)


class ResNet50(FrozenBackbone):
    family: ClassVar[str] = "resnet50"
    recipe: ClassVar[Recipe] = Recipe(lr=1e-3, batch_size=32)


class EffNetLite0(FrozenBackbone):
    family: ClassVar[str] = "effnet-lite0"
    recipe: ClassVar[Recipe] = Recipe(lr=1e-3, batch_size=32)


def torchvision_net(arch: str, pretrained: bool, weights_dir: Path | None) -> nn.Module:
    """torchvision's ``arch`` with ImageNet weights from disk (``pretrained``) or random ones."""
    import torchvision

    model = getattr(torchvision.models, arch)(weights=None)
    if pretrained:
        model.load_state_dict(weights.load_state(weights.find(weights.TORCHVISION[arch], weights_dir)))
    return model


def vgg19(name: str, latent: int, pretrained: bool, weights_dir: Path | None) -> VGG19:
    # .features at 256 px: 512x8x8 = 32768 values, then Linear → ReLU → Linear (= z).
    backbone = torchvision_net("vgg19", pretrained, weights_dir).features
    reductor = nn.Sequential(nn.Linear(512 * 8 * 8, latent), nn.ReLU(), nn.Linear(latent, latent))
    surrogate = nn.Sequential(nn.ReLU(), nn.Linear(latent, 6))
    return VGG19(name, IMAGENET_256, latent, backbone, reductor, surrogate)


def resnet50(name: str, latent: int, pretrained: bool, weights_dir: Path | None) -> ResNet50:
    # Everything up to and including the average pool: 2048 values.
    net = torchvision_net("resnet50", pretrained, weights_dir)
    backbone = nn.Sequential(*list(net.children())[:-1])
    reductor = mlp([2048, 512, latent])
    surrogate = nn.Sequential(nn.ReLU(), mlp([latent, 64, 16, 6]))
    return ResNet50(name, IMAGENET_256, latent, backbone, reductor, surrogate)


class _LiteFeatures(nn.Module):
    """EfficientNet-Lite0's convolutional trunk and global average pool: 1280 values."""

    def __init__(self, net: nn.Module) -> None:
        super().__init__()
        self.net = net
        self.pool = nn.AdaptiveAvgPool2d(1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.pool(self.net.extract_features(x))


def effnet_lite0(name: str, latent: int, pretrained: bool, weights_dir: Path | None) -> EffNetLite0:
    from efficientnet_lite_pytorch import EfficientNet

    net = EfficientNet.from_name("efficientnet-lite0")
    if pretrained:
        net.load_state_dict(weights.load_state(weights.effnet_lite0_file()))
    net._fc = nn.Identity()  # the classifier is never used; keep it out of the artifact's weights
    reductor = mlp([1280, 512, latent])
    surrogate = nn.Sequential(nn.ReLU(), mlp([latent, 64, 16, 6]))
    return EffNetLite0(name, IMAGENET_224, latent, _LiteFeatures(net), reductor, surrogate)


@register("vgg19-128", weights.TORCHVISION["vgg19"])
def vgg19_128(name: str, pretrained: bool = True, weights_dir: Path | None = None) -> VGG19:
    return vgg19(name, 128, pretrained, weights_dir)


@register("vgg19-256", weights.TORCHVISION["vgg19"])
def vgg19_256(name: str, pretrained: bool = True, weights_dir: Path | None = None) -> VGG19:
    return vgg19(name, 256, pretrained, weights_dir)


@register("resnet50-128", weights.TORCHVISION["resnet50"])
def resnet50_128(name: str, pretrained: bool = True, weights_dir: Path | None = None) -> ResNet50:
    return resnet50(name, 128, pretrained, weights_dir)


@register("resnet50-256", weights.TORCHVISION["resnet50"])
def resnet50_256(name: str, pretrained: bool = True, weights_dir: Path | None = None) -> ResNet50:
    return resnet50(name, 256, pretrained, weights_dir)


@register("effnet-lite0-128")
def effnet_lite0_128(name: str, pretrained: bool = True, weights_dir: Path | None = None) -> EffNetLite0:
    return effnet_lite0(name, 128, pretrained, weights_dir)
