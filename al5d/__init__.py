"""Drive a Lynxmotion AL5D through its SSC-32, or its byte-faithful emulator.

Light on import: nothing here pulls in torch, lerobot or OpenCV.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from al5d.config_space import COMPONENTS, UNITS, WorkspaceBox
from al5d.errors import (
    AL5DError,
    BoardError,
    OutOfRangeError,
    PortError,
    ProfileError,
    PulseLimitError,
    UnreachableError,
)
from al5d.profile import Profile, load_profile

__version__ = "0.1.0"

if TYPE_CHECKING:
    from al5d.driver import SSC32
    from al5d.robot import AL5D
    from al5d.sim.clock import RealClock, SimClock
    from al5d.sim.emulator import SSC32Emulator
    from al5d.trajectory import RandomTrajectory

_LAZY = {
    "SSC32": "al5d.driver",
    "AL5D": "al5d.robot",
    "SSC32Emulator": "al5d.sim.emulator",
    "SimClock": "al5d.sim.clock",
    "RealClock": "al5d.sim.clock",
    "RandomTrajectory": "al5d.trajectory",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'al5d' has no attribute {name!r}")


__all__ = [
    "AL5D",
    "COMPONENTS",
    "SSC32",
    "UNITS",
    "AL5DError",
    "BoardError",
    "OutOfRangeError",
    "PortError",
    "Profile",
    "ProfileError",
    "PulseLimitError",
    "RandomTrajectory",
    "RealClock",
    "SSC32Emulator",
    "SimClock",
    "UnreachableError",
    "WorkspaceBox",
    "load_profile",
]
