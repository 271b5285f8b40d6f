"""The paper's convolutional VAE; its latent is the mean μ(o) of the approximate posterior."""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path
from typing import ClassVar

import torch
from torch import nn

from train.models.base import Encoder, InputSpec, Recipe, Stage
from train.models.registry import register

CHANNELS = (32, 64, 128, 256, 512)
SIZE = 64  # 64 px in, 2x2x512 after five stride-2 convolutions


def _down(cin: int, cout: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride=2, padding=1), nn.BatchNorm2d(cout), nn.LeakyReLU())


def _up(cin: int, cout: int) -> nn.Sequential:
    return nn.Sequential(
        nn.ConvTranspose2d(cin, cout, 3, stride=2, padding=1, output_padding=1),
        nn.BatchNorm2d(cout),
        nn.LeakyReLU(),
    )


class ConvVAE(Encoder):
    family: ClassVar[str] = "conv-vae"
    stage: ClassVar[Stage] = "vae"
    recipe: ClassVar[Recipe] = Recipe(lr=5e-3, batch_size=64, epochs=60, patience=10)

    def __init__(self, name: str, latent_dim: int) -> None:
        # No ImageNet normalisation: nothing here is pretrained, and it reconstructs [0, 1] pixels.
        super().__init__(name, InputSpec(SIZE), latent_dim)
        chans = (3, *CHANNELS)
        self.encoder = nn.Sequential(*[_down(a, b) for a, b in pairwise(chans)])
        flat = CHANNELS[-1] * 2 * 2
        self.fc_mu = nn.Linear(flat, latent_dim)
        self.fc_var = nn.Linear(flat, latent_dim)
        self.decoder_input = nn.Linear(latent_dim, flat)
        rev = CHANNELS[::-1]
        self.decoder = nn.Sequential(*[_up(a, b) for a, b in pairwise(rev)])
        self.final = nn.Sequential(
            _up(CHANNELS[0], CHANNELS[0]), nn.Conv2d(CHANNELS[0], 3, 3, padding=1), nn.Sigmoid()
        )

    def posterior(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = torch.flatten(self.encoder(x), 1)
        return self.fc_mu(h), self.fc_var(h)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.posterior(x)[0]

    def decode(self, z: torch.Tensor) -> torch.Tensor:
        h = self.decoder_input(z).view(-1, CHANNELS[-1], 2, 2)
        return self.final(self.decoder(h))

    def loss(self, x: torch.Tensor) -> torch.Tensor:
        """Summed squared reconstruction error + KL divergence (weight 1), per image."""
        mu, log_var = self.posterior(x)
        z = mu + torch.randn_like(mu) * torch.exp(0.5 * log_var)
        recon = nn.functional.mse_loss(self.decode(z), x, reduction="sum")
        kl = -0.5 * torch.sum(1 + log_var - mu.pow(2) - log_var.exp())
        return (recon + kl) / x.shape[0]


@register("conv-vae-128")
def conv_vae_128(name: str, pretrained: bool = True, weights_dir: Path | None = None) -> ConvVAE:
    return ConvVAE(name, 128)


@register("conv-vae-256")
def conv_vae_256(name: str, pretrained: bool = True, weights_dir: Path | None = None) -> ConvVAE:
    return ConvVAE(name, 256)
