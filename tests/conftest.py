from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
REAL = Path(os.environ.get("AL5D_REAL_DATA", ROOT.parent / "shared" / "real"))
DEMOS = REAL / "ucf-al5d-demos"
BIN = Path(sys.executable).parent


@pytest.fixture
def real_demos() -> Path:
    if not DEMOS.is_dir():
        pytest.skip(f"real recordings not found at {DEMOS} (../shared/real is absent here)")
    return DEMOS


@pytest.fixture(scope="session")
def real_collection(tmp_path_factory) -> Path:
    """The six real recordings imported once, the test split named as in docs/results.md."""
    if not DEMOS.is_dir():
        pytest.skip(f"real recordings not found at {DEMOS} (../shared/real is absent here)")
    root = tmp_path_factory.mktemp("real")
    r = run_cli(
        "al5d-datasets",
        "import-demos",
        str(DEMOS),
        "--name",
        "ucf",
        "--root",
        str(root),
        "--split",
        "test=demo-05,demo-06",
        timeout=900,
    )
    assert r.returncode == 0, r.stderr
    return root / "ucf"


def run_cli(name: str, *args: str, timeout: float = 120, **kw: object) -> subprocess.CompletedProcess[str]:
    """Run one of the project's console scripts the way a user would."""
    return subprocess.run([str(BIN / name), *args], capture_output=True, text=True, timeout=timeout, **kw)


@pytest.fixture
def sim_pty(tmp_path: Path) -> Iterator[tuple[str, Path, subprocess.Popen[str]]]:
    """``al5d-sim --pty`` in its own process: (device path, transcript path, process)."""
    transcript = tmp_path / "pty.transcript"
    proc = subprocess.Popen(
        [str(BIN / "al5d-sim"), "--pty", "--transcript", str(transcript)], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout is not None
    path = proc.stdout.readline().strip()
    assert path.startswith("/dev/"), path
    yield path, transcript, proc
    proc.terminate()
    proc.wait(timeout=10)


def write_video(path: Path, frames: int, fps: int = 30, shift: int = 0) -> Path:
    """A 160×120 mp4 whose frame k has brightness 4k mod 256 and its number (OpenCV-written)."""
    import cv2
    import numpy as np

    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (160, 120))
    for k in range(frames):
        frame = np.full((120, 160, 3), (4 * k + shift) % 256, np.uint8)
        cv2.putText(frame, str(k), (10, 60), cv2.FONT_HERSHEY_SIMPLEX, 1, (255, 255, 255), 2)
        out.write(frame)
    out.release()
    return path


@pytest.fixture(scope="session")
def short_video(tmp_path_factory) -> Path:
    """12 s at 30 fps: outlasts a first episode, not a whole collection."""
    return write_video(tmp_path_factory.mktemp("video") / "short.mp4", 360)
