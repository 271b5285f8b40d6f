"""Import demonstrations recorded in the paper authors' layout (``../shared/real``).

Each demonstration folder holds ``_metadata.yaml``, ``_action.yaml`` and one video per
camera. Cameras dev2 → side and dev3 → front; labels are the recorded targets,
normalised with the paper's box; ``action`` = ``observation.state``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import yaml

import al5d
from al5d.config_space import COMPONENTS, WorkspaceBox
from al5d.errors import AL5DError
from collect import SPLITS
from collect.split import EpisodeEntry, Manifest, Settings, now_iso
from collect.writer import SplitWriter, as_frame, features_for

CAMERA_NAMES = {"dev2": "side", "dev3": "front"}
FPS = 10
TASK = "Move through random waypoints (UCF demonstration)"


class DemoError(AL5DError):
    """A demonstration folder is missing files or its files disagree."""


def find_demos(sources: list[Path]) -> list[Path]:
    demos: list[Path] = []
    for src in sources:
        if not src.is_dir():
            raise DemoError(f"{src} is not a folder")
        if (src / "_metadata.yaml").exists():
            demos.append(src)
        else:
            found = sorted(p.parent for p in src.glob("*/_metadata.yaml"))
            if not found:
                raise DemoError(f"{src} holds no demonstration folders (none has _metadata.yaml)")
            demos += found
    names = [d.name for d in demos]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise DemoError(f"two demonstrations share the name {sorted(dup)[0]!r}")
    return demos


def assign_demos(demos: list[Path], named: dict[str, str]) -> dict[str, str]:
    """Demo name → split. Named ones as given. The rest, in name order, go round-robin
    over the splits no ``--split`` names (over all four if every split is named)."""
    names = [d.name for d in demos]
    for demo in named:
        if demo not in names:
            raise DemoError(
                f"--split names {demo!r}, which is not among the demonstrations ({', '.join(names)})"
            )
    out = dict(named)
    rest = [n for n in sorted(names) if n not in out]
    order = [s for s in SPLITS if s not in out.values()] or list(SPLITS)
    for i, n in enumerate(rest):
        out[n] = order[i % len(order)]
    missing = [s for s in SPLITS if s not in out.values()]
    if missing:
        raise DemoError(
            f"{len(names)} demonstrations leave {', '.join(missing)} empty: "
            "each of the four datasets needs at least one"
        )
    return out


def read_demo(folder: Path) -> tuple[np.ndarray, dict[str, Path]]:
    """Physical labels (N × 6) and each camera's video, after checking they agree."""

    def load(name: str) -> object:
        path = folder / name
        if not path.exists():
            raise DemoError(f"{folder.name}: {name} is missing")
        try:
            return yaml.safe_load(path.read_text())
        except yaml.YAMLError:
            raise DemoError(f"{folder.name}: {name} is not valid YAML") from None

    meta = load("_metadata.yaml")
    actions = load("_action.yaml")
    if not isinstance(meta, dict) or "cameras" not in meta or "maxsteps" not in meta:
        raise DemoError(f"{folder.name}: _metadata.yaml needs 'cameras' and 'maxsteps'")
    if not isinstance(actions, list):
        raise DemoError(f"{folder.name}: _action.yaml must be a list of frames")
    n = int(meta["maxsteps"])
    if len(actions) != n:
        raise DemoError(f"{folder.name}: _action.yaml has {len(actions)} frames, _metadata.yaml says {n}")
    try:
        labels = np.array([[float(a["rc-position-target"][c]) for c in COMPONENTS] for a in actions])
    except (KeyError, TypeError, ValueError):
        raise DemoError(f"{folder.name}: a frame of _action.yaml lacks rc-position-target values") from None
    videos = {}
    for cam in meta["cameras"]:
        path = folder / f"video_{cam}.mp4"
        if not path.exists():
            raise DemoError(f"{folder.name}: video_{cam}.mp4 is missing")
        cap = cv2.VideoCapture(str(path))
        frames = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        cap.release()
        if frames != n:
            raise DemoError(f"{folder.name}: video_{cam}.mp4 has {frames} frames, the labels {n}")
        videos[CAMERA_NAMES.get(cam, cam)] = path
    return labels, videos


def import_demos(
    sources: list[Path],
    root: Path,
    name: str,
    named: dict[str, str],
    on_demo: Callable[[str, str, int], None] | None = None,
) -> Manifest:
    demos = find_demos(sources)
    assignment = assign_demos(demos, named)
    parsed = {d.name: read_demo(d) for d in demos}  # every check passes before anything is written
    cams = sorted({c for _, v in parsed.values() for c in v}, key=lambda c: (c != "side", c))
    box = WorkspaceBox()
    folder = root / name
    if folder.exists():
        raise DemoError(f"{folder} already exists: choose another --name or remove it")
    folder.mkdir(parents=True)
    feats = features_for(cams, 256, 256, list(COMPONENTS), with_robot_extras=False)
    writers = {sp: SplitWriter(folder / sp, f"local/{name}_{sp}", FPS, feats) for sp in SPLITS}
    settings = Settings(
        episodes=len(demos),
        fps=FPS,
        episode_seconds=0.0,
        seed=0,
        split_ratios=(0, 0, 0, 0),
        cameras=cams,
        resolution=(256, 256),
        profile="ucf",
        source="import",
    )
    manifest = Manifest(
        name=name,
        settings=settings,
        episodes=[],
        tool_version=al5d.__version__,
        created=now_iso(),
        extra={"demos": {}},
    )
    index = dict.fromkeys(SPLITS, 0)
    for i, demo in enumerate(sorted(demos, key=lambda d: (SPLITS.index(assignment[d.name]), d.name))):
        labels, videos = parsed[demo.name]
        split = assignment[demo.name]
        writer = writers[split]
        writer.begin()
        caps = {c: cv2.VideoCapture(str(p)) for c, p in videos.items()}
        try:
            norm = np.array([box.normalize(q) for q in labels])
            for k in range(len(labels)):
                images = {}
                for c, cap in caps.items():
                    ok, bgr = cap.read()
                    if not ok:
                        raise DemoError(f"{demo.name}: {c} video ended at frame {k}")
                    if bgr.shape[:2] != (256, 256):
                        bgr = cv2.resize(bgr, (256, 256), interpolation=cv2.INTER_AREA)
                    images[c] = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
                writer.add(as_frame(norm[k], norm[k], images, TASK))
        except BaseException:
            writer.discard()
            raise
        finally:
            for cap in caps.values():
                cap.release()
        writer.commit(len(labels))
        manifest.episodes.append(EpisodeEntry(episode=i, split=split, index=index[split], seed=[0, i]))
        manifest.extra["demos"][f"{split}/{index[split]}"] = demo.name
        index[split] += 1
        manifest.save(folder)
        if on_demo is not None:
            on_demo(demo.name, split, len(labels))
    return manifest
