"""Latents of *proprio* and *test* in HDF5, keyed by encoder checkpoint and dataset content."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from train.atomic import replacing

Latents = dict[str, dict[str, np.ndarray]]  # split → {"z", "y", "episode"}


def load(path: Path, key: str) -> Latents | None:
    """The cached latents if ``path`` holds them for ``key``; None when absent or stale."""
    import h5py

    if not path.is_file():
        return None
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("key") != key:
                return None
            return {s: {k: f[s][k][()] for k in f[s]} for s in f}
    except OSError:  # a file cut short by a crash: recompute
        return None


def save(path: Path, key: str, latents: Latents) -> None:
    """Write atomically: a crash leaves the previous file or none, never half of one."""
    import h5py

    with replacing(path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs["key"] = key
        for split, arrays in latents.items():
            g = f.create_group(split)
            for k, v in arrays.items():
                g.create_dataset(k, data=v)
