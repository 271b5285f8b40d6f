"""Cameras: one small interface, an OpenCV kind and a digital-twin kind.

``read()`` returns the newest frame (RGB, H×W×3 uint8) with its capture time on the
recorder's clock. A camera that cannot be opened, delivers nothing, or stops
delivering raises :class:`CameraError` with one line saying which camera and why.
"""

from __future__ import annotations

import os
import threading
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path

# FFmpeg inside OpenCV would print its own lines about a bad file; CameraError says it in one.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")

import cv2
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from al5d.errors import AL5DError
from al5d.profile import Profile
from al5d.sim.clock import Clock
from al5d.sim.emulator import SSC32Emulator
from collect.twin import VIEWPOINTS, Realism, TwinRenderer, Viewpoint


class CameraError(AL5DError):
    """A camera cannot be opened, delivers nothing, or stopped delivering."""


@dataclass
class Frame:
    image: np.ndarray
    t: float  # capture time, seconds on the recorder's clock
    index: int


class CameraConfig(BaseModel):
    """One camera as a user describes it (command line or ``--camera-config`` YAML)."""

    model_config = ConfigDict(extra="forbid")
    source: str | int | None = Field(None, description="V4L2 index, device path or video file; none: twin")
    width: int = Field(640, gt=0, description="capture width asked of the camera (twins: render width)")
    height: int = Field(480, gt=0, description="capture height asked of the camera (twins: render height)")
    fps: float = Field(30.0, gt=0)
    fourcc: str | None = Field("MJPG", description="asked of the camera where it offers it")
    loop: bool = Field(True, description="video files: start again at the end")
    viewpoint: Viewpoint | None = Field(None, description="twin cameras: where it looks from")


class Camera(ABC):
    def __init__(self, name: str) -> None:
        self.name = name

    @abstractmethod
    def connect(self) -> None: ...

    @abstractmethod
    def read(self) -> Frame: ...

    def disconnect(self) -> None:  # noqa: B027 - most cameras have nothing to release
        pass


class OpenCVCamera(Camera):
    """A V4L2 camera or a video file read by OpenCV on its own thread (newest frame kept)."""

    def __init__(
        self,
        name: str,
        config: CameraConfig,
        size: tuple[int, int] | None = None,
        stale_after: float | None = None,
    ) -> None:
        """``size`` (width, height): frames are resized to it; default the capture size."""
        super().__init__(name)
        self.config = config
        self.size = size or (config.width, config.height)
        self.stale_after = stale_after or max(1.0, 10.0 / config.fps)
        self._cap: cv2.VideoCapture | None = None
        self._latest: Frame | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._error: str | None = None
        self._is_file = False

    def connect(self) -> None:
        src = self.config.source
        if src is None:
            raise CameraError(f"camera {self.name}: no source given")
        src_v: str | int = int(src) if isinstance(src, int) or str(src).isdigit() else str(src)
        self._is_file = isinstance(src_v, str) and Path(src_v).is_file() and not src_v.startswith("/dev/")
        if isinstance(src_v, str) and not self._is_file and not Path(src_v).exists():
            raise CameraError(f"camera {self.name}: {src_v} does not exist")
        backend = cv2.CAP_ANY if self._is_file else cv2.CAP_V4L2
        cap = cv2.VideoCapture(src_v, backend)
        if not cap.isOpened():
            raise CameraError(f"camera {self.name}: cannot open {src_v}")
        if not self._is_file:
            c = self.config
            if c.fourcc:
                cap.set(cv2.CAP_PROP_FOURCC, cv2.VideoWriter_fourcc(*c.fourcc))
            cap.set(cv2.CAP_PROP_FRAME_WIDTH, c.width)
            cap.set(cv2.CAP_PROP_FRAME_HEIGHT, c.height)
            cap.set(cv2.CAP_PROP_FPS, c.fps)
        self._cap = cap
        self._thread = threading.Thread(target=self._run, name=f"camera-{self.name}", daemon=True)
        self._thread.start()
        deadline = time.monotonic() + 5.0
        while self._latest is None and time.monotonic() < deadline and self._error is None:
            time.sleep(0.005)
        if self._latest is None:
            self.disconnect()
            raise CameraError(
                f"camera {self.name}: {src_v} opened but delivered no frame"
                + (f" ({self._error})" if self._error else " within 5 s")
            )

    def _run(self) -> None:
        assert self._cap is not None
        period = 1.0 / (self._cap.get(cv2.CAP_PROP_FPS) or self.config.fps) if self._is_file else 0.0
        next_t, index = time.monotonic(), 0
        while not self._stop.is_set():
            ok, bgr = self._cap.read()
            if not ok and self._is_file and self.config.loop and index > 0:
                self._cap.set(cv2.CAP_PROP_POS_FRAMES, 0)
                ok, bgr = self._cap.read()
            if not ok:
                self._error = "the stream ended" if self._is_file else "read failed (unplugged?)"
                return
            t = time.monotonic()
            if (bgr.shape[1], bgr.shape[0]) != self.size:
                bgr = cv2.resize(bgr, self.size, interpolation=cv2.INTER_AREA)
            frame = Frame(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), t, index)
            with self._lock:
                self._latest = frame
            index += 1
            if period:  # a file plays at its own rate, like a camera
                next_t += period
                delay = next_t - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                else:
                    next_t = time.monotonic()

    def read(self) -> Frame:
        with self._lock:
            frame = self._latest
        if frame is None or time.monotonic() - frame.t > self.stale_after:
            age = "never" if frame is None else f"{time.monotonic() - frame.t:.1f} s ago"
            why = f": {self._error}" if self._error else ""
            raise CameraError(f"camera {self.name} stopped delivering frames (last one {age}){why}")
        return frame

    def disconnect(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        if self._cap is not None:
            self._cap.release()
            self._cap = None


class TwinCamera(Camera):
    """Renders the simulated arm where the emulator's servos are at the capture time."""

    EXPOSURE = 1 / 60  # seconds: how far back motion blur looks

    def __init__(
        self,
        name: str,
        profile: Profile,
        emulator: SSC32Emulator,
        clock: Clock,
        config: CameraConfig | None = None,
        realism: Realism | None = None,
        seed: int | tuple[int, ...] = 0,
    ) -> None:
        super().__init__(name)
        config = config or CameraConfig()
        view = config.viewpoint or VIEWPOINTS.get(name)
        if view is None:
            raise CameraError(
                f"camera {name}: no twin viewpoint of that name "
                f"(known: {', '.join(VIEWPOINTS)}); give a source or a viewpoint"
            )
        self.profile, self.emulator, self.clock = profile, emulator, clock
        self.view, self.config, self.realism = view, config, realism
        self.renderer = TwinRenderer(profile, view, config.width, config.height, realism, seed)
        self._index = 0

    def reseed(self, seed: int | tuple[int, ...]) -> None:
        """A fresh renderer (noise, lighting) for one episode: episode i depends on its seed only."""
        c = self.config
        self.renderer = TwinRenderer(self.profile, self.view, c.width, c.height, self.realism, seed)

    def connect(self) -> None:
        pass

    def read(self) -> Frame:
        t = self.clock.now()
        now = self.emulator.pulses(t)
        before = self.emulator.pulses(t - self.EXPOSURE)
        if 0.0 in now:
            raise CameraError(f"camera {self.name}: the simulated arm has not been positioned yet")
        image = self.renderer.render(
            self.profile.physical_from_pulses(now), self.profile.physical_from_pulses(before)
        )
        self._index += 1
        return Frame(image, t, self._index - 1)
