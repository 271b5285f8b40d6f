"""The paper's bag of uncalibrated ArUco markers: no learning, just OpenCV's detector.

Marker id k (0-9) fills values 9k..9k+8: its four corners in OpenCV's order as (x/W, y/H),
then 1 for visible. Unseen markers, ids outside 0-9 and the padding to 128 stay 0. If one id
is seen twice, the larger detection (by area) is kept.
"""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

import numpy as np
import torch

from train.models.base import Encoder, InputSpec, Stage
from train.models.registry import register

MARKERS = 10
PER_MARKER = 9
LATENT = 128


class ArucoBag(Encoder):
    family: ClassVar[str] = "aruco"
    stage: ClassVar[Stage] = "none"

    def __init__(self, name: str) -> None:
        super().__init__(name, InputSpec(None), LATENT)
        import cv2

        params = cv2.aruco.DetectorParameters()
        self._detector = cv2.aruco.ArucoDetector(
            cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_5X5_100), params
        )

    def encode_frame(self, frame: np.ndarray) -> np.ndarray:
        import cv2

        h, w = frame.shape[:2]
        z = np.zeros(LATENT, np.float32)
        corners, ids, _ = self._detector.detectMarkers(cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY))
        if ids is None:
            return z
        best: dict[int, tuple[float, np.ndarray]] = {}
        for c, k in zip(corners, ids.ravel(), strict=True):
            if 0 <= k < MARKERS:
                pts = c.reshape(4, 2)
                area = float(cv2.contourArea(pts))
                if k not in best or area > best[k][0]:
                    best[int(k)] = (area, pts)
        for k, (_, pts) in best.items():
            z[PER_MARKER * k : PER_MARKER * k + 8] = (pts / np.array([w, h], np.float32)).ravel()
            z[PER_MARKER * k + 8] = 1.0
        return z

    def encode_batch(self, frames: np.ndarray, device: torch.device | str = "cpu") -> np.ndarray:
        return (
            np.stack([self.encode_frame(f) for f in frames])
            if len(frames)
            else np.zeros((0, LATENT), np.float32)
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        raise TypeError("the ArUco encoder works on uint8 frames: call encode_batch")


@register("aruco-128")
def aruco_128(name: str, pretrained: bool = True, weights_dir: Path | None = None) -> ArucoBag:
    return ArucoBag(name)
