"""Shared helpers of the collection tests."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from collect import SPLITS

os.environ.setdefault("HF_HUB_OFFLINE", "1")


def collect_args(episodes: int = 5, seconds: float = 1, *extra: str) -> list[str]:
    """A small simulated collection: 10 fps, 160×120, seed 3 (a later flag overrides these)."""
    return [
        "--sim",
        "--episodes",
        str(episodes),
        "--episode-seconds",
        f"{seconds:g}",
        "--fps",
        "10",
        "--resolution",
        "160x120",
        "--seed",
        "3",
        *extra,
    ]


SMALL = collect_args()


def load(folder: Path, split: str):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    return LeRobotDataset(f"local/x_{split}", root=folder / split, video_backend="pyav")


def numeric(folder: Path, split: str) -> dict[str, np.ndarray]:
    data = load(folder, split).hf_dataset.with_format("numpy")
    return {k: np.asarray(data[k]) for k in ("observation.state", "action", "pulses", "episode_index")}


def episodes_on_disk(folder: Path) -> int:
    total = 0
    for split in SPLITS:
        info = folder / split / "meta" / "info.json"
        if info.exists():
            total += json.loads(info.read_text())["total_episodes"]
    return total
