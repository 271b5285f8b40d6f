"""Models created by name, as in timm: ``create("resnet50-128", pretrained=True)``."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from train.errors import TrainError
from train.models.base import Encoder
from train.weights import WeightsFile

Builder = Callable[..., Encoder]
_REGISTRY: dict[str, Builder] = {}
_WEIGHTS: dict[str, WeightsFile] = {}

PAPER: tuple[str, ...] = (
    "conv-vae-128",
    "conv-vae-256",
    "vgg19-128",
    "vgg19-256",
    "resnet50-128",
    "resnet50-256",
    "vit-base-128",
    "vit-large-128",
    "aruco-128",
)


def register(name: str, weights: WeightsFile | None = None) -> Callable[[Builder], Builder]:
    """Register a builder; ``weights``: the torchvision file its pretrained form loads."""

    def deco(fn: Builder) -> Builder:
        _REGISTRY[name] = fn
        if weights is not None:
            _WEIGHTS[name] = weights
        return fn

    return deco


def weights_file(name: str) -> WeightsFile | None:
    """The weights file model ``name`` needs on disk when pretrained (None: none or bundled)."""
    return _WEIGHTS.get(name)


def names() -> list[str]:
    """Every registered model: the paper's nine first, in its order, then the extras."""
    return [n for n in PAPER if n in _REGISTRY] + sorted(n for n in _REGISTRY if n not in PAPER)


def resolve(selection: str) -> list[str]:
    """``all``, ``paper`` or a comma list → model names, each checked."""
    if selection == "all":
        return names()
    if selection == "paper":
        return list(PAPER)
    chosen = [s.strip() for s in selection.split(",") if s.strip()]
    if not chosen:
        raise TrainError("--models is empty; give all, paper or names such as conv-vae-128,aruco-128")
    for n in chosen:
        if n not in _REGISTRY:
            raise TrainError(f"unknown model {n!r}; choose from all, paper, {', '.join(names())}")
    return list(dict.fromkeys(chosen))


def create(name: str, *, pretrained: bool = True, weights_dir: Path | None = None) -> Encoder:
    """Build model ``name``; ``pretrained`` loads its ImageNet weights from disk (never the net)."""
    if name not in _REGISTRY:
        raise TrainError(f"unknown model {name!r}; choose from {', '.join(names())}")
    return _REGISTRY[name](name=name, pretrained=pretrained, weights_dir=weights_dir)
