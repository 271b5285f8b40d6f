"""Cameras: OpenCV reading a real video file, and the twin renderer with its markers."""

from __future__ import annotations

import time

import cv2
import numpy as np
import pytest

import al5d
from al5d.sim.clock import SimClock
from al5d.sim.emulator import SSC32Emulator
from al5d.trajectory import RandomTrajectory
from collect.cameras import CameraConfig, CameraError, OpenCVCamera, TwinCamera
from collect.twin import VIEWPOINTS, Realism, TwinRenderer
from tests.conftest import write_video


def test_opencv_camera_reads_a_video_file(tmp_path):
    path = write_video(tmp_path / "v.mp4", 30)
    cam = OpenCVCamera("side", CameraConfig(source=str(path), width=80, height=60, loop=False))
    cam.connect()
    try:
        first = cam.read()
        assert first.image.shape == (60, 80, 3) and first.image.dtype == np.uint8
        time.sleep(0.3)
        later = cam.read()
        assert later.index > first.index and later.t > first.t  # newest frame, monotonic times
        # Brightness 4k: the frame shown is the one the file holds at that index (RGB).
        assert abs(float(later.image[5:20, 100 // 2 :, :].mean()) - 4 * later.index) < 12
        time.sleep(1.0 + cam.stale_after)  # the one-second file has ended
        with pytest.raises(CameraError, match="camera side stopped delivering frames .*stream ended"):
            cam.read()
    finally:
        cam.disconnect()


def test_opencv_camera_resizes_to_the_recorded_size(tmp_path):
    path = write_video(tmp_path / "v.mp4", 30)  # 160×120 frames
    cam = OpenCVCamera("side", CameraConfig(source=str(path), width=160, height=120), size=(64, 48))
    cam.connect()
    try:
        assert cam.read().image.shape == (48, 64, 3)
    finally:
        cam.disconnect()


def test_opencv_camera_that_cannot_be_opened(tmp_path):
    bad = tmp_path / "not-a-video.mp4"
    bad.write_bytes(b"\x00" * 100)
    with pytest.raises(CameraError, match="camera front: cannot open|delivered no frame"):
        OpenCVCamera("front", CameraConfig(source=str(bad))).connect()
    with pytest.raises(CameraError, match="does not exist"):
        OpenCVCamera("front", CameraConfig(source="/dev/video99")).connect()


def test_twin_markers_detected_when_the_arm_faces_the_camera():
    profile = al5d.load_profile("ucf")
    renderer = TwinRenderer(profile, VIEWPOINTS["side"], 640, 480, seed=1)
    detector = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_5X5_100))
    poses = RandomTrajectory(profile, seed=4).sample(100, 1)
    facing = [q for q in poses if -60 <= q[2] <= 30]  # the link sides turned to the side camera
    hits, ids_seen = 0, set()
    for q in facing:
        _, ids, _ = detector.detectMarkers(cv2.cvtColor(renderer.render(q), cv2.COLOR_RGB2GRAY))
        if ids is not None:
            hits += 1
            ids_seen |= set(ids.ravel().tolist())
    assert len(facing) >= 20
    assert hits / len(facing) > 0.6
    assert ids_seen <= set(range(10)) and len(ids_seen) >= 4


def test_twin_frames_follow_the_servos_not_the_command():
    profile = al5d.load_profile("ucf")
    clock = SimClock()
    emu = SSC32Emulator(clock)
    emu.feed(b"".join(f"#{c}P{p}".encode() for c, p in enumerate(profile.rest_pulses())) + b"\r")
    cam = TwinCamera(
        "side",
        profile,
        emu,
        clock,
        CameraConfig(width=160, height=120),
        realism=Realism(noise=0, exposure_jitter=0, jpeg_quality=None, motion_blur=False),
    )
    still = cam.read().image
    far = profile.pulses([2, 9, 60, -80, 62, 5])
    emu.feed(b"".join(f"#{c}P{p}".encode() for c, p in enumerate(far)) + b"T2000\r")
    assert np.array_equal(cam.read().image, still)  # commanded, but the servos have not moved yet
    clock.sleep(1.0)
    mid = cam.read().image
    clock.sleep(1.5)
    end = cam.read().image
    assert not np.array_equal(mid, still) and not np.array_equal(end, mid)


def test_twin_is_seeded():
    profile = al5d.load_profile("default")
    q = profile.rest.values()
    a = TwinRenderer(profile, VIEWPOINTS["front"], 128, 96, seed=(1, 2)).render(q)
    b = TwinRenderer(profile, VIEWPOINTS["front"], 128, 96, seed=(1, 2)).render(q)
    c = TwinRenderer(profile, VIEWPOINTS["front"], 128, 96, seed=(1, 3)).render(q)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
