"""The paper's figures per joint (normalised units) and the jitter figure beyond them."""

from __future__ import annotations

import numpy as np

from train import JOINTS


def errors(pred: np.ndarray, truth: np.ndarray) -> dict[str, dict[str, float]]:
    """MAE ± std of the absolute error, and RMSE, per joint."""
    err = np.abs(pred - truth)
    return {
        j: {
            "mae": float(err[:, i].mean()),
            "mae_std": float(err[:, i].std()),
            "rmse": float(np.sqrt(np.mean((pred[:, i] - truth[:, i]) ** 2))),
        }
        for i, j in enumerate(JOINTS)
    }


def jitter(pred: np.ndarray, truth: np.ndarray, episodes: np.ndarray) -> dict[str, float]:
    """Mean |Δ estimate| minus mean |Δ ground truth| between consecutive frames of each episode.

    Zero for an estimate that moves exactly as much as the arm; positive for a noisy one.
    """
    d_pred, d_true = [], []
    for ep in np.unique(episodes):
        idx = np.flatnonzero(episodes == ep)
        if len(idx) > 1:
            d_pred.append(np.abs(np.diff(pred[idx], axis=0)))
            d_true.append(np.abs(np.diff(truth[idx], axis=0)))
    if not d_pred:
        return dict.fromkeys(JOINTS, float("nan"))
    dp, dt = np.concatenate(d_pred), np.concatenate(d_true)
    return {j: float(dp[:, i].mean() - dt[:, i].mean()) for i, j in enumerate(JOINTS)}


def model_figures(pred: np.ndarray, truth: np.ndarray, episodes: np.ndarray) -> dict[str, dict[str, float]]:
    figures = errors(pred, truth)
    for j, v in jitter(pred, truth, episodes).items():
        figures[j]["jitter"] = v
    return figures


def baseline(train_targets: np.ndarray, truth: np.ndarray) -> dict[str, dict[str, float]]:
    """The paper's baseline: always predict the mean of the regressor's training part."""
    mean = train_targets.mean(axis=0, keepdims=True)
    return errors(np.repeat(mean, len(truth), axis=0), truth)
