"""The saved proprioceptor: encoder and regressor in one file, with the encoder's input spec."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from al5d.config_space import WorkspaceBox
from train.atomic import torch_save
from train.errors import TrainError
from train.models import Encoder, InputSpec, create
from train.regress import Proprioceptor

FILENAME = "proprioceptor.pt"
FORMAT = 1


def load_encoder_state(encoder: Encoder, state: dict) -> None:
    missing, unexpected = encoder.load_state_dict(state, strict=False)
    missing = [k for k in missing if not k.startswith("surrogate.")]
    if missing or unexpected:
        raise TrainError(
            f"checkpoint does not fit {encoder.name}: missing {missing[:3]}, unexpected {unexpected[:3]}"
        )


def save(
    path: Path, *, encoder: Encoder, regressor: Proprioceptor, camera: str, data: str, box: WorkspaceBox
) -> None:
    payload = {
        "format": FORMAT,
        "model": encoder.name,
        "camera": camera,
        "data": data,
        "spec": encoder.spec.to_dict(),
        "latent_dim": encoder.latent_dim,
        "encoder_state": encoder.encoder_state(),
        "regressor_state": regressor.state_dict(),
        "box": box.model_dump(),
    }
    torch_save(path, payload)


@dataclass
class Loaded:
    encoder: Encoder
    regressor: Proprioceptor
    camera: str
    box: WorkspaceBox

    @property
    def spec(self) -> InputSpec:
        return self.encoder.spec

    def predict(self, frames: list[np.ndarray]) -> np.ndarray:
        """RGB uint8 frames (any size) → normalised 6-D estimates (N, 6)."""
        prepared = np.stack([self.spec.prepare(f) for f in frames])
        return self.regressor.predict(self.encoder.encode_batch(prepared))

    def physical(self, normalised: np.ndarray) -> np.ndarray:
        return np.stack([self.box.denormalize(v) for v in normalised])


def load(model_dir: Path) -> Loaded:
    """Load ``runs/NAME/MODEL`` (or the .pt file itself); no pretrained weights are needed."""
    path = model_dir / FILENAME if model_dir.is_dir() else model_dir
    if not path.is_file():
        raise TrainError(f"{model_dir} holds no {FILENAME}; train it first with al5d-train")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:
        raise TrainError(f"{path} is not a proprioceptor file ({type(e).__name__})") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise TrainError(f"{path} is not a proprioceptor file of format {FORMAT}")
    encoder = create(payload["model"], pretrained=False)  # the backbone's weights are in the file
    load_encoder_state(encoder, payload["encoder_state"])
    encoder.eval()
    reg = Proprioceptor(payload["latent_dim"])
    reg.load_state_dict(payload["regressor_state"])
    reg.eval()
    return Loaded(encoder, reg, payload["camera"], WorkspaceBox.model_validate(payload["box"]))
