"""ArUco encoding, early stopping, the baseline, jitter, validation splits and the latent cache."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from train import cache
from train.data import holdout
from train.evaluate import baseline, errors, jitter
from train.models import create
from train.regress import train_regressor


def _marker_frame(placements: dict[int, tuple[int, int]], side: int = 60, size=(640, 400)) -> np.ndarray:
    w, h = size
    frame = np.full((h, w), 255, np.uint8)
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_5X5_100)
    for k, (x, y) in placements.items():
        frame[y : y + side, x : x + side] = cv2.aruco.generateImageMarker(dictionary, k, side)
    return cv2.cvtColor(frame, cv2.COLOR_GRAY2RGB)


def test_aruco_vector_holds_known_corners_and_flags():
    placements = {0: (40, 50), 3: (300, 200), 9: (520, 300), 12: (200, 40)}  # 12: not one of the robot's
    frame = _marker_frame(placements)
    h, w = frame.shape[:2]
    z = create("aruco-128", pretrained=False).encode_batch(frame[None])[0]
    assert z.shape == (128,)
    for k in range(10):
        block = z[9 * k : 9 * k + 9]
        if k in placements:
            x, y = placements[k]
            s = 60 - 1  # OpenCV's corners sit on the outermost pixel centres
            # OpenCV's order: top-left, top-right, bottom-right, bottom-left; as (x/W, y/H)
            expected = np.array([[x, y], [x + s, y], [x + s, y + s], [x, y + s]], float) / [w, h]
            np.testing.assert_allclose(block[:8].reshape(4, 2), expected, atol=1.5 / h)
            assert block[8] == 1.0
        else:
            assert not block.any()
    assert not z[90:].any()  # the padding, untouched by id 12


def test_aruco_on_a_frame_without_markers_is_all_zero():
    z = create("aruco-128", pretrained=False).encode_batch(np.zeros((2, 120, 160, 3), np.uint8))
    assert z.shape == (2, 128) and not z.any()


def test_holdout_is_by_episode_and_falls_back_to_the_end_of_each_episode():
    eps = np.repeat(np.arange(10), 7)
    val = holdout(eps, seed=1)
    for e in range(10):
        assert val[eps == e].all() or not val[eps == e].any()  # never splits an episode
    assert len(np.unique(eps[val])) == 2
    one = np.zeros(50, int)
    val1 = holdout(one)
    assert val1.sum() == 10 and val1[-10:].all()  # contiguous: the last 20 % in time


def test_baseline_is_the_training_mean():
    rng = np.random.default_rng(0)
    train, test = rng.random((40, 6)), rng.random((15, 6))
    b = baseline(train, test)
    manual = np.abs(test - train.mean(0))
    for i, j in enumerate(b):
        assert b[j]["mae"] == pytest.approx(manual[:, i].mean())
        assert b[j]["mae_std"] == pytest.approx(manual[:, i].std())
        assert b[j]["rmse"] == pytest.approx(np.sqrt(((test - train.mean(0))[:, i] ** 2).mean()))


def test_errors_and_jitter():
    t = np.linspace(0, 1, 20)
    truth = np.stack([t] * 6, 1)
    eps = np.repeat([0, 1], 10)
    assert all(v["mae"] == 0 and v["rmse"] == 0 for v in errors(truth, truth).values())
    assert all(abs(v) < 1e-12 for v in jitter(truth, truth, eps).values())
    still = np.full((20, 6), 0.5)
    noisy = still + 0.05 * (-1) ** np.arange(20)[:, None]  # ±0.05 flicker on a still arm
    assert all(v == pytest.approx(0.1) for v in jitter(noisy, still, eps).values())
    # differences never straddle two episodes: a jump between episodes adds nothing
    jumped = truth.copy()
    jumped[10:] += 5
    assert all(abs(v) < 1e-9 for v in jitter(jumped, jumped, eps).values())


def test_regressor_learns_and_early_stopping_stops():
    rng = np.random.default_rng(0)
    z = rng.normal(size=(300, 16)).astype(np.float32)
    w = rng.normal(size=(16, 6))
    y = (1 / (1 + np.exp(-z @ w / 4))).astype(np.float32)
    eps = np.repeat(np.arange(10), 30)
    res = train_regressor(z, y, eps, max_epochs=300, patience=20)
    assert res.history.val[res.history.best_epoch] < 0.2 * res.history.val[0]
    # pure noise: validation gets worse as it overfits, so training stops well before the ceiling
    noise = rng.random((300, 6)).astype(np.float32)
    res2 = train_regressor(z, noise, eps, max_epochs=2000, patience=15)
    assert res2.history.stopped_early and len(res2.history.train) < 2000
    assert len(res2.history.train) == res2.history.best_epoch + 1 + 15
    # the weights kept are the best epoch's, not the last
    m = res2.model
    val = ~res2.train_mask
    best = float(np.mean((m.predict(z[val]) - noise[val]) ** 2))
    assert best == pytest.approx(res2.history.best_val, rel=1e-4)


def test_latent_cache_reuse_and_invalidation(tmp_path):
    path = tmp_path / "latents.h5"
    data = {"proprio": {"z": np.ones((3, 4), np.float32), "y": np.zeros((3, 6), np.float32)}}
    assert cache.load(path, "k1") is None
    cache.save(path, "k1", data)
    got = cache.load(path, "k1")
    assert got is not None and np.array_equal(got["proprio"]["z"], data["proprio"]["z"])
    assert cache.load(path, "k2") is None  # another encoder checkpoint or dataset: stale
    path.write_bytes(b"truncated")
    assert cache.load(path, "k1") is None  # a file cut short by a crash is recomputed
