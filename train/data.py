"""The four datasets as training needs them: labels, episode ids, and frames at a model's size.

Only ``observation.state`` and ``observation.images.<camera>`` are read; frames are decoded
with lerobot's own decoder (``pyav`` backend), episode by episode.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from al5d.config_space import WorkspaceBox
from al5d.profile import load_profile
from collect import SPLITS
from collect.split import Manifest
from train.errors import TrainError
from train.models.base import InputSpec

if TYPE_CHECKING:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

os.environ.setdefault("HF_HUB_OFFLINE", "1")

STATE = "observation.state"
CHUNK = 32  # frames decoded per call: bounded memory at any resolution


def image_key(camera: str) -> str:
    return f"observation.images.{camera}"


@dataclass
class Split:
    """One of the four datasets of a collection."""

    name: str
    path: Path
    repo_id: str
    _last: tuple[tuple[str, InputSpec], np.ndarray] | None = field(default=None, repr=False)

    @cached_property
    def dataset(self) -> LeRobotDataset:
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        from collect.writer import quiet_libraries

        quiet_libraries()
        try:
            return LeRobotDataset(self.repo_id, root=self.path, video_backend="pyav")
        except Exception as e:
            raise TrainError(
                f"{self.path} is not a readable LeRobot dataset ({type(e).__name__}: {e})"
            ) from None

    @cached_property
    def cameras(self) -> list[str]:
        prefix = image_key("")
        return [k[len(prefix) :] for k in self.dataset.meta.video_keys if k.startswith(prefix)]

    def require_camera(self, camera: str) -> None:
        if camera not in self.cameras:
            raise TrainError(
                f"{self.path} has no camera {camera!r} (it has {', '.join(self.cameras) or 'none'})"
            )

    @cached_property
    def _table(self) -> dict[str, np.ndarray]:
        hf = self.dataset.hf_dataset.with_format("numpy")
        if STATE not in hf.column_names:
            raise TrainError(f"{self.path} has no {STATE} feature")
        return {
            "state": np.asarray(hf[STATE], np.float32).reshape(-1, 6),
            "episode": np.asarray(hf["episode_index"], np.int64),
            "frame": np.asarray(hf["frame_index"], np.int64),
        }

    @property
    def states(self) -> np.ndarray:
        return self._table["state"]

    @property
    def episodes(self) -> np.ndarray:
        return self._table["episode"]

    def __len__(self) -> int:
        return len(self.states)

    @cached_property
    def content_key(self) -> str:
        """A hash of what the dataset holds (metadata, tables, videos), independent of its path."""
        h = hashlib.sha256()
        files = sorted(
            p
            for sub in ("meta", "data", "videos")
            for p in (self.path / sub).rglob("*")
            if p.is_file() and p.name != "stats.json"
        )
        for p in files:
            h.update(str(p.relative_to(self.path)).encode())
            with p.open("rb") as f:
                h.update(hashlib.file_digest(f, "sha256").digest())
        return h.hexdigest()[:16]

    def iter_frames(self, camera: str) -> Iterator[np.ndarray]:
        """Every frame of ``camera`` in row order, as HxWx3 uint8 RGB, CHUNK at a time."""
        from lerobot.datasets.video_utils import decode_video_frames

        key = image_key(camera)
        ds = self.dataset
        fps = ds.meta.fps
        for ep in ds.meta.episodes:
            path = ds.root / ds.meta.get_video_file_path(ep["episode_index"], key)
            start = ep[f"videos/{key}/from_timestamp"]
            rows = range(ep["dataset_from_index"], ep["dataset_to_index"])
            frames = self._table["frame"][rows.start : rows.stop]
            for i in range(0, len(frames), CHUNK):
                ts = [float(start + f / fps) for f in frames[i : i + CHUNK]]
                batch = decode_video_frames(path, ts, ds.tolerance_s, backend="pyav")
                yield batch.mul(255).round_().byte().permute(0, 2, 3, 1).numpy()

    def frames(
        self, camera: str, spec: InputSpec, progress: Callable[[int], None] | None = None
    ) -> np.ndarray:
        """All frames of ``camera`` prepared for ``spec`` (N, S, S, 3) uint8; the latest kept in memory."""
        self.require_camera(camera)
        key = (camera, spec)
        # One resolution kept at a time: a 640x480 collection decoded whole is gigabytes.
        if self._last is None or self._last[0] != key:
            out: list[np.ndarray] = []
            for chunk in self.iter_frames(camera):
                out.extend(spec.prepare(f) for f in chunk)
                if progress:
                    progress(len(chunk))
            self._last = (key, np.stack(out) if out else np.zeros((0, 1, 1, 3), np.uint8))
        return self._last[1]


@dataclass
class Collection:
    """A collection folder with its four datasets, checked for one camera."""

    path: Path
    splits: dict[str, Split]

    @classmethod
    def open(cls, path: Path, camera: str) -> Collection:
        path = Path(path)
        if not path.is_dir():
            raise TrainError(f"{path} is not a collection folder (expected {', '.join(SPLITS)} inside)")
        missing = [s for s in SPLITS if not (path / s / "meta" / "info.json").is_file()]
        if missing:
            raise TrainError(
                f"{path} is missing the {', '.join(missing)} dataset(s); training needs all four"
            )
        name = path.resolve().name
        splits = {s: Split(s, path / s, f"local/{name}_{s}") for s in SPLITS}
        for s in splits.values():
            s.require_camera(camera)
        return cls(path, splits)

    def __getitem__(self, split: str) -> Split:
        return self.splits[split]

    def workspace(self) -> WorkspaceBox:
        """The box the labels were normalised with: the collection's profile's workspace."""
        try:
            return load_profile(Manifest.load(self.path).settings.profile).workspace
        except Exception:  # no manifest, or a profile file since moved: the paper's box
            return WorkspaceBox()


def holdout(episodes: np.ndarray, fraction: float = 0.2, seed: int = 0) -> np.ndarray:
    """A validation mask: whole episodes (a seeded ``fraction`` of them), never single frames.

    With fewer than two episodes, the last ``fraction`` of each episode in time instead.
    """
    unique = np.unique(episodes)
    if len(unique) >= 2:
        n_val = min(len(unique) - 1, max(1, round(fraction * len(unique))))
        val_eps = np.random.default_rng(seed).permutation(unique)[:n_val]
        return np.isin(episodes, val_eps)
    mask = np.zeros(len(episodes), bool)
    for ep in unique:
        idx = np.flatnonzero(episodes == ep)
        n_val = max(1, round(fraction * len(idx))) if len(idx) > 1 else 0
        mask[idx[len(idx) - n_val :]] = True
    return mask
