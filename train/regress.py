"""The regressor stage: latent → 64 → 64 → 6 on *proprio*, early-stopped on its held-out part."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from train.data import holdout
from train.fit import EpochHook, History, fit
from train.models import regressor

MAX_EPOCHS = 2000  # the documented ceiling; early stopping ends it far sooner in practice
PATIENCE = 50
LR = 1e-3
BATCH = 64


class Proprioceptor(nn.Module):
    """Centre the latent and scale it by one number (its training part's RMS), then regress.

    Latents differ in scale by orders of magnitude between encoders (ArUco corners in [0, 1],
    VAE means unbounded), so one learning rate could not serve them all. A single scale keeps
    each component's relative size: per-component scaling would blow up a component that
    hardly varies in training (a marker seen once, a collapsed VAE dimension).
    """

    def __init__(self, latent_dim: int) -> None:
        super().__init__()
        self.register_buffer("mean", torch.zeros(latent_dim))
        self.register_buffer("std", torch.ones(()))
        self.mlp = regressor(latent_dim)

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        return self.mlp((z - self.mean) / self.std)

    def predict(self, z: np.ndarray) -> np.ndarray:
        """Estimates clipped to [0, 1]: every configuration lies in the normalised box, and an
        unfamiliar image must not produce an estimate far outside the robot's workspace."""
        self.eval()
        with torch.no_grad():
            return self(torch.from_numpy(np.asarray(z, np.float32))).clamp_(0.0, 1.0).numpy()


@dataclass
class RegressorResult:
    model: Proprioceptor
    history: History
    train_mask: np.ndarray  # rows of *proprio* the regressor trained on (the rest validated)


def train_regressor(
    z: np.ndarray,
    y: np.ndarray,
    episodes: np.ndarray,
    *,
    seed: int = 0,
    max_epochs: int = MAX_EPOCHS,
    patience: int = PATIENCE,
    on_epoch: EpochHook | None = None,
) -> RegressorResult:
    val = holdout(episodes, seed=seed)
    train = ~val
    torch.manual_seed(seed)
    model = Proprioceptor(z.shape[1])
    zt = torch.from_numpy(z.astype(np.float32))
    yt = torch.from_numpy(y.astype(np.float32))
    model.mean.copy_(zt[train].mean(0))
    rms = (zt[train] - model.mean).pow(2).sum(1).mean().sqrt() / z.shape[1] ** 0.5
    model.std.fill_(float(rms) if float(rms) > 1e-8 else 1.0)

    def loss(m: nn.Module, zb: torch.Tensor, yb: torch.Tensor) -> torch.Tensor:
        return nn.functional.mse_loss(m(zb), yb)

    # A tiny MLP: plain CPU torch beats any accelerator's transfer costs.
    history = fit(
        model,
        list(model.mlp.parameters()),
        loss,
        (zt[train], yt[train]),
        (zt[val], yt[val]),
        lr=LR,
        batch_size=BATCH,
        max_epochs=max_epochs,
        patience=patience,
        device="cpu",
        seed=seed,
        on_epoch=on_epoch,
        use_accelerate=False,
    )
    return RegressorResult(model, history, train)
