"""What every encoder shares: its input spec, its training recipe and its interface."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from itertools import pairwise
from typing import ClassVar, Literal

import numpy as np
import torch
from torch import nn

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)

Stage = Literal["vae", "surrogate", "none"]


@dataclass(frozen=True)
class InputSpec:
    """How a camera frame becomes the encoder's input.

    ``size`` None keeps the frame as recorded (the ArUco detector wants every pixel);
    otherwise the shorter side is resized to ``size`` and the centre cropped square, as in the
    paper's code. ``mean``/``std`` None leaves values in [0, 1].
    """

    size: int | None
    mean: tuple[float, float, float] | None = None
    std: tuple[float, float, float] | None = None

    def prepare(self, frame: np.ndarray) -> np.ndarray:
        """One HxWx3 uint8 RGB frame → the uint8 frame the encoder sees."""
        if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
            raise ValueError(f"expected an HxWx3 uint8 RGB image, got {frame.dtype} {frame.shape}")
        if self.size is None:
            return frame
        import cv2

        h, w = frame.shape[:2]
        scale = self.size / min(h, w)
        nh, nw = max(self.size, round(h * scale)), max(self.size, round(w * scale))
        interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR
        resized = cv2.resize(frame, (nw, nh), interpolation=interp)
        top, left = (nh - self.size) // 2, (nw - self.size) // 2
        return np.ascontiguousarray(resized[top : top + self.size, left : left + self.size])

    def to_tensor(self, frames: np.ndarray) -> torch.Tensor:
        """A stack of prepared uint8 frames (N, S, S, 3) → a float batch (N, 3, S, S)."""
        x = torch.from_numpy(np.ascontiguousarray(frames)).permute(0, 3, 1, 2).float().div_(255.0)
        if self.mean is not None and self.std is not None:
            mean = torch.tensor(self.mean).view(1, 3, 1, 1)
            std = torch.tensor(self.std).view(1, 3, 1, 1)
            x = (x - mean) / std
        return x

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Recipe:
    """How the encoder is trained (the paper's code's settings), and for how long by default."""

    lr: float = 1e-3
    batch_size: int = 32
    weight_decay: float = 0.0
    epochs: int = 30
    patience: int = 5  # epochs without a better validation loss before training stops


class Encoder(nn.Module):
    """Image → latent vector. Subclasses set the class attributes and implement ``forward``."""

    family: ClassVar[str]
    stage: ClassVar[Stage]  # what training it needs: VAE on *unsupervised*, surrogate on *finetune*
    recipe: ClassVar[Recipe] = Recipe()

    def __init__(self, name: str, spec: InputSpec, latent_dim: int) -> None:
        super().__init__()
        self.name, self.spec, self.latent_dim = name, spec, latent_dim

    @torch.no_grad()
    def encode_batch(self, frames: np.ndarray, device: torch.device | str = "cpu") -> np.ndarray:
        """Prepared uint8 frames (N, S, S, 3) → latents (N, latent_dim) as float32."""
        was = self.training
        self.eval()
        z = self(self.spec.to_tensor(frames).to(device)).float().cpu().numpy()
        self.train(was)
        return z

    def encoder_state(self) -> dict[str, torch.Tensor]:
        """What the saved encoder keeps (training-only parts such as a surrogate left out)."""
        return self.state_dict()


class FrozenBackbone(Encoder):
    """A pretrained backbone kept frozen (and in eval mode, BatchNorm statistics included), a
    trainable reductor to the latent, and a temporary surrogate regressor that trains it."""

    stage: ClassVar[Stage] = "surrogate"

    def __init__(
        self,
        name: str,
        spec: InputSpec,
        latent_dim: int,
        backbone: nn.Module,
        reductor: nn.Module,
        surrogate: nn.Module,
    ) -> None:
        super().__init__(name, spec, latent_dim)
        self.backbone, self.reductor, self.surrogate = backbone, reductor, surrogate
        for p in self.backbone.parameters():
            p.requires_grad_(False)
        self.backbone.eval()

    def train(self, mode: bool = True) -> FrozenBackbone:
        super().train(mode)
        self.backbone.eval()  # the reference code let frozen BatchNorm drift; never here
        return self

    @torch.no_grad()
    def features(self, x: torch.Tensor) -> torch.Tensor:
        return torch.flatten(self.backbone(x), 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.reductor(self.features(x))

    def head(self) -> nn.Sequential:
        """Reductor then surrogate: what trains on backbone features (computed once, frozen).
        It shares their parameters, so training it trains the encoder's reductor."""
        return nn.Sequential(self.reductor, self.surrogate)

    def encoder_state(self) -> dict[str, torch.Tensor]:
        return {k: v for k, v in self.state_dict().items() if not k.startswith("surrogate.")}


def mlp(sizes: list[int], *, final_act: bool = False) -> nn.Sequential:
    """Linear layers with ReLU between them (and after the last with ``final_act``)."""
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(pairwise(sizes)):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2 or final_act:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)
