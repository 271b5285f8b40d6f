"""Files written whole or not at all: a crash leaves the previous version, never half of one."""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any


@contextmanager
def replacing(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path``; it replaces ``path`` when the block ends without error.

    The temporary name carries the process id, so jobs sharing a folder never write the same one.
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_json(path: Path, data: dict) -> None:
    with replacing(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2) + "\n")


def torch_save(path: Path, obj: Any) -> None:
    import torch

    with replacing(path) as tmp:
        torch.save(obj, tmp)
