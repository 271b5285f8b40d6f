"""Crash-safe LeRobot writing: a split only ever changes from one complete dataset to the next.

lerobot 0.4.4 leaves a dataset unreadable when the process dies between ``save_episode``
and ``finalize``, earlier episodes included. So each split's path is a relative symlink
to a complete version directory. A new episode is written into a fresh version: a copy
whose large files are hard links (lerobot never rewrites them; new episodes go to new
files) and whose small ``meta/`` files are real copies (``info.json`` and ``stats.json``
are rewritten in place). The version is finalized and checked, then the symlink is
switched with ``os.replace``, which is atomic. A kill at any moment leaves the split
pointing at the last complete version, which loads with a plain ``LeRobotDataset``.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

VERSIONS_DIR = ".versions"


class WriteError(OSError):
    """Writing a split failed (disk full, unwritable root, ...); earlier episodes are intact."""


def features_for(
    cameras: list[str], height: int, width: int, names: list[str], with_robot_extras: bool = True
) -> dict[str, dict[str, Any]]:
    """The collection's LeRobot features. Bookkeeping stays outside ``observation.*``."""
    vec = {"dtype": "float32", "shape": (6,), "names": list(names)}
    feats: dict[str, dict[str, Any]] = {"observation.state": dict(vec), "action": dict(vec)}
    for cam in cameras:
        feats[f"observation.images.{cam}"] = {
            "dtype": "video",
            "shape": (height, width, 3),
            "names": ["height", "width", "channels"],
        }
    if with_robot_extras:
        feats["pulses"] = {"dtype": "float32", "shape": (6,), "names": [f"ch{i}" for i in range(6)]}
        feats["time.robot"] = {"dtype": "float32", "shape": (1,), "names": None}
        for cam in cameras:
            feats[f"time.{cam}"] = {"dtype": "float32", "shape": (1,), "names": None}
    return feats


class SplitWriter:
    """Appends whole episodes to the LeRobot dataset at ``path`` (a symlink it manages)."""

    def __init__(
        self,
        path: Path,
        repo_id: str,
        fps: int,
        features: dict[str, dict[str, Any]],
        robot_type: str = "al5d",
        vcodec: str = "h264",
    ) -> None:
        self.path = Path(path)
        self.repo_id, self.fps, self.features = repo_id, fps, features
        self.robot_type, self.vcodec = robot_type, vcodec
        self.versions = self.path.parent / VERSIONS_DIR / self.path.name
        self._dataset: Any = None
        self._staging: Path | None = None

    # -- state on disk -----------------------------------------------------------------
    def current(self) -> Path | None:
        """The complete version the split points at, or None before its first episode."""
        if self.path.is_symlink():
            return self.path.resolve()
        if self.path.exists():
            raise WriteError(f"{self.path} exists and is not managed by al5d-collect")
        return None

    def num_episodes(self) -> int:
        cur = self.current()
        return _total_episodes(cur) if cur is not None else 0

    def clean_stale(self) -> None:
        """Remove versions that are not current: leftovers of an interrupted episode."""
        if not self.versions.is_dir():
            return
        cur = self.current()
        for d in self.versions.iterdir():
            if cur is None or d.resolve() != cur:
                shutil.rmtree(d, ignore_errors=True)

    # -- one episode -------------------------------------------------------------------
    def begin(self) -> None:
        quiet_libraries()
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        cur = self.current()
        n = _total_episodes(cur) if cur is not None else 0
        self.versions.mkdir(parents=True, exist_ok=True)
        staging = self.versions / f"v{n + 1:06d}-{os.getpid()}"
        if staging.exists():
            shutil.rmtree(staging)
        self._staging = staging
        try:
            if cur is None:
                self._dataset = LeRobotDataset.create(
                    self.repo_id,
                    self.fps,
                    self.features,
                    root=staging,
                    robot_type=self.robot_type,
                    use_videos=True,
                    vcodec=self.vcodec,
                    streaming_encoding=True,
                    encoder_queue_maxsize=100_000,
                )
            else:
                _link_copy(cur, staging)
                self._dataset = LeRobotDataset(
                    self.repo_id,
                    root=staging,
                    video_backend="pyav",
                    vcodec=self.vcodec,
                    streaming_encoding=True,
                    encoder_queue_maxsize=100_000,
                )
        except OSError as e:
            self.discard()
            raise WriteError(f"cannot start an episode in {self.path}: {e}") from None

    def add(self, frame: dict[str, Any]) -> None:
        try:
            self._dataset.add_frame(frame)
        except (OSError, RuntimeError) as e:
            raise WriteError(f"writing {self.path} failed: {_one_line(e)}") from None

    def commit(self, expected_frames: int) -> Path:
        """Save, finalize, check, and switch the split to the new version atomically."""
        ds, staging = self._dataset, self._staging
        assert ds is not None and staging is not None
        try:
            ds.save_episode()
            ds.finalize()
            self._dataset = None
            check_last_episode(staging, expected_frames)
            _fsync_tree(staging)
            tmp = self.path.with_name(f".{self.path.name}.link-{os.getpid()}")
            if tmp.is_symlink() or tmp.exists():
                tmp.unlink()
            os.symlink(os.path.relpath(staging, self.path.parent), tmp)
            old = self.current()
            os.replace(tmp, self.path)
            _fsync_dir(self.path.parent)
        except Exception as e:  # lerobot's encoder threads raise RuntimeError for I/O faults too
            self.discard()
            raise WriteError(f"saving an episode to {self.path} failed: {_one_line(e)}") from None
        self._staging = None
        if old is not None and old != staging:
            shutil.rmtree(old, ignore_errors=True)
        return staging

    def discard(self) -> None:
        """Drop the episode in progress; the split stays at its last complete version."""
        ds, self._dataset = self._dataset, None
        if ds is not None:
            try:
                ds.clear_episode_buffer(delete_images=False)  # stops the streaming encoder
                ds.finalize()
            except Exception:
                pass  # the staging copy goes either way
        if self._staging is not None:
            shutil.rmtree(self._staging, ignore_errors=True)
            self._staging = None


class FrameCountError(OSError):
    pass


def check_last_episode(root: Path, expected: int) -> None:
    """Every camera's video of the newest episode holds exactly ``expected`` frames."""
    import av
    import pandas as pd

    meta_files = sorted((root / "meta" / "episodes").rglob("*.parquet"))
    eps = pd.concat([pd.read_parquet(f) for f in meta_files]) if meta_files else None
    if eps is None or eps.empty:
        raise FrameCountError(f"{root}: no episode metadata after saving")
    last = eps.sort_values("episode_index").iloc[-1]
    if int(last["length"]) != expected:
        raise FrameCountError(
            f"episode {int(last['episode_index'])} has {int(last['length'])} rows, expected {expected}"
        )
    info = json.loads((root / "meta" / "info.json").read_text())
    for key, ft in info["features"].items():
        if ft["dtype"] != "video":
            continue
        chunk, file = int(last[f"videos/{key}/chunk_index"]), int(last[f"videos/{key}/file_index"])
        path = root / info["video_path"].format(video_key=key, chunk_index=chunk, file_index=file)
        t0, t1 = float(last[f"videos/{key}/from_timestamp"]), float(last[f"videos/{key}/to_timestamp"])
        with av.open(str(path)) as c:
            stream = c.streams.video[0]
            # Each version writes its episode to a file of its own: the container's count is the
            # episode's. Otherwise count the decoded frames inside the episode's time span.
            if t0 == 0.0 and stream.frames and abs(t1 * info["fps"] - stream.frames) < 0.5:
                n = stream.frames
            else:
                n = sum(1 for f in c.decode(stream) if f.time is not None and t0 - 1e-4 <= f.time < t1 - 1e-4)
        if n != expected:
            raise FrameCountError(
                f"{key}: the video of episode {int(last['episode_index'])} holds {n} "
                f"frames, the episode has {expected} rows"
            )


def _total_episodes(root: Path) -> int:
    return int(json.loads((root / "meta" / "info.json").read_text())["total_episodes"])


def _one_line(e: BaseException) -> str:
    return " ".join(str(e).split()) or type(e).__name__


def quiet_libraries() -> None:
    """libx264's statistics and HF datasets' progress bars would drown the live display."""
    import warnings

    import av
    import lerobot.utils.utils as lerobot_utils

    warnings.filterwarnings("ignore", message="The video decoding and encoding capabilities of torchvision")

    import datasets

    av.logging.set_level(av.logging.ERROR)
    av.logging.set_libav_level(av.logging.ERROR)  # encoder threads log natively
    datasets.disable_progress_bars()
    # lerobot's SuppressProgressBars turns HF's bars back on when it exits; keep them off.
    lerobot_utils.enable_progress_bar = datasets.disable_progress_bars


def _link_copy(src: Path, dst: Path) -> None:
    """Copy ``meta/`` and hard-link everything else (lerobot never rewrites those files)."""
    for dirpath, _, files in os.walk(src):
        rel = Path(dirpath).relative_to(src)
        (dst / rel).mkdir(parents=True, exist_ok=True)
        for f in files:
            s, d = Path(dirpath) / f, dst / rel / f
            if rel.parts[:1] == ("meta",):
                shutil.copy2(s, d)
            else:
                os.link(s, d)


def _fsync_tree(root: Path) -> None:
    for dirpath, _, files in os.walk(root):
        for f in files:
            fd = os.open(Path(dirpath) / f, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        _fsync_dir(Path(dirpath))


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def as_frame(
    state: np.ndarray,
    action: np.ndarray,
    images: dict[str, np.ndarray],
    task: str,
    pulses: np.ndarray | None = None,
    times: dict[str, float] | None = None,
) -> dict[str, Any]:
    frame: dict[str, Any] = {
        "observation.state": np.asarray(state, np.float32),
        "action": np.asarray(action, np.float32),
        "task": task,
    }
    for cam, img in images.items():
        frame[f"observation.images.{cam}"] = img
    if pulses is not None:
        frame["pulses"] = np.asarray(pulses, np.float32)
    for k, v in (times or {}).items():
        frame[f"time.{k}"] = np.array([v], np.float32)
    return frame
