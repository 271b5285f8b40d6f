"""The model registry; importing this package registers every model."""

from train.models import aruco, cnn, conv_vae, vit  # noqa: F401  (registration)
from train.models.base import Encoder, FrozenBackbone, InputSpec, Recipe
from train.models.registry import PAPER, create, names, resolve, weights_file
from train.models.regressor import regressor

__all__ = [
    "PAPER",
    "Encoder",
    "FrozenBackbone",
    "InputSpec",
    "Recipe",
    "create",
    "names",
    "regressor",
    "resolve",
    "weights_file",
]
