"""The four-way split: whole episodes to unsupervised / finetune / proprio / test, seeded."""

from __future__ import annotations

import json
import os
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from al5d.errors import AL5DError
from collect import SPLITS

MANIFEST = "manifest.json"


class SplitError(AL5DError):
    pass


def now_iso() -> str:
    """The manifest's creation time: UTC, to the second."""
    return datetime.now(UTC).isoformat(timespec="seconds")


def allocate(episodes: int, ratios: tuple[float, ...]) -> dict[str, int]:
    """Episodes per split by largest remainder, at least one each."""
    if len(ratios) != len(SPLITS) or any(r < 0 for r in ratios) or sum(ratios) <= 0:
        raise SplitError(
            f"--split-ratios needs four non-negative numbers ({','.join(SPLITS)}), "
            f"got {','.join(f'{r:g}' for r in ratios)}"
        )
    if episodes < len(SPLITS):
        raise SplitError(f"--episodes {episodes}: the four datasets need at least one episode each (4)")
    quota = np.array(ratios, float) / sum(ratios) * episodes
    counts = np.floor(quota).astype(int)
    order = sorted(range(len(SPLITS)), key=lambda i: (-(quota[i] - counts[i]), i))
    for i in order[: episodes - counts.sum()]:
        counts[i] += 1
    while (counts == 0).any():  # a zero ratio still gets one episode, from the largest split
        counts[int(np.argmax(counts))] -= 1
        counts[int(np.flatnonzero(counts == 0)[0])] += 1
    return dict(zip(SPLITS, counts.tolist(), strict=True))


def assign(episodes: int, ratios: tuple[float, ...], seed: int) -> list[str]:
    """Split of each collection-wide episode number, shuffled with ``seed``."""
    labels = [s for s, n in allocate(episodes, ratios).items() for _ in range(n)]
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x5B117]))
    return [labels[i] for i in rng.permutation(episodes)]


class Settings(BaseModel):
    """What a collection was made with; ``--resume`` must match it."""

    model_config = ConfigDict(extra="forbid")
    episodes: int
    fps: int
    episode_seconds: float
    seed: int
    split_ratios: tuple[float, float, float, float]
    cameras: list[str]
    resolution: tuple[int, int] = Field(description="width, height")
    profile: str
    source: str = Field(description="'sim' or 'robot'")


class EpisodeEntry(BaseModel):
    episode: int
    split: str
    index: int
    seed: list[int]


class Manifest(BaseModel):
    name: str
    settings: Settings
    episodes: list[EpisodeEntry]
    tool_version: str
    created: str
    extra: dict[str, Any] = Field(default_factory=dict)

    @classmethod
    def plan(cls, name: str, settings: Settings, tool_version: str, **extra: Any) -> Manifest:
        splits = assign(settings.episodes, settings.split_ratios, settings.seed)
        seen: dict[str, int] = dict.fromkeys(SPLITS, 0)
        entries = []
        for i, s in enumerate(splits):
            entries.append(EpisodeEntry(episode=i, split=s, index=seen[s], seed=[settings.seed, i]))
            seen[s] += 1
        return cls(
            name=name,
            settings=settings,
            episodes=entries,
            tool_version=tool_version,
            created=now_iso(),
            extra=extra,
        )

    def save(self, folder: Path) -> None:
        tmp = folder / f".{MANIFEST}.tmp"
        tmp.write_text(self.model_dump_json(indent=2))
        os.replace(tmp, folder / MANIFEST)

    @classmethod
    def load(cls, folder: Path) -> Manifest:
        path = folder / MANIFEST
        try:
            return cls.model_validate(json.loads(path.read_text()))
        except FileNotFoundError:
            raise SplitError(f"{folder} has no {MANIFEST}: not a collection made by this toolkit") from None
        except (ValueError, OSError) as e:
            raise SplitError(f"{path} is unreadable: {str(e).splitlines()[0]}") from None

    def mismatch(self, other: Settings) -> str | None:
        """The first setting that differs from ``other``, as a sentence, or None."""
        mine = self.settings.model_dump()
        for key, value in other.model_dump().items():
            if mine[key] != value:
                return f"{key} was {mine[key]!r}, now {value!r}"
        return None
