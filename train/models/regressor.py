"""The proprioception regressor f: latent → 64 → 64 → 6, retrained from scratch per encoder."""

from __future__ import annotations

from torch import nn

from train.models.base import mlp


def regressor(latent_dim: int, hidden: int = 64) -> nn.Sequential:
    return mlp([latent_dim, hidden, hidden, 6])
