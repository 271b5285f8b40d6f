"""Hardware profiles: everything that differs between one AL5D and the next.

A profile is a YAML file validated by :class:`Profile`. It maps the configuration
space onto servo pulses (and back) the way one physical robot needs it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from al5d import kinematics
from al5d.config_space import COMPONENTS, WorkspaceBox, as_six
from al5d.errors import ProfileError, PulseLimitError

SERVOS: tuple[str, ...] = ("base", "shoulder", "elbow", "wrist", "wrist_rotate", "gripper")
BUILTIN = ("default", "ucf")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Links(_Strict):
    """Link lengths in inches (Lynxmotion's AL5D values by default)."""

    base_height: float = Field(2.65, gt=0)
    humerus: float = Field(5.75, gt=0)
    ulna: float = Field(7.375, gt=0)
    gripper: float = Field(3.94, gt=0)


class Servo(_Strict):
    channel: int = Field(ge=0, le=31)
    min: int = Field(description="lowest pulse allowed on the wire, µs")
    max: int = Field(description="highest pulse allowed on the wire, µs")
    pulse_offset: int = Field(0, description="µs added after the angle→pulse mapping")
    angle_offset: float = Field(0.0, description="horn alignment, degrees added to the servo angle")


class Servos(_Strict):
    base: Servo
    shoulder: Servo
    elbow: Servo
    wrist: Servo
    wrist_rotate: Servo
    gripper: Servo


class PulseMapping(_Strict):
    at_0_deg: float = 500.0
    at_180_deg: float = 2500.0


class GripperMapping(_Strict):
    open_pulse: float = Field(1000.0, description="pulse at gripper = 100 (open)")
    closed_pulse: float = Field(2500.0, description="pulse at gripper = 0 (closed)")


class Motion(_Strict):
    move_time_ms: int = Field(1000, ge=1, le=65535, description="T of a single commanded move")
    jog_move_ms: int = Field(150, ge=1, le=65535, description="T of one jog step")
    safe_stop_speed: int = Field(400, ge=10, description="S (µs/s) of the move to rest on a safe stop")
    jog_step: float = Field(0.02, gt=0, le=1, description="default jog step, normalised units")


class Pose(_Strict):
    height: float
    distance: float
    heading: float
    wrist_angle: float
    wrist_rotation: float
    gripper: float

    def values(self) -> np.ndarray:
        return np.array([getattr(self, c) for c in COMPONENTS])


class Profile(_Strict):
    """One robot: port, channels, limits, offsets, geometry, workspace and rest pose."""

    name: str
    description: str = ""
    port: str = "/dev/ttyUSB0"
    baud: int = Field(115200, gt=0)
    links: Links = Links()
    servos: Servos
    pulse_mapping: PulseMapping = PulseMapping()
    gripper_mapping: GripperMapping = GripperMapping()
    quantize: Literal["round", "truncate"] = "round"
    truncate_ik_angles: bool = False
    workspace: WorkspaceBox = WorkspaceBox()
    rest: Pose
    motion: Motion = Motion()

    @model_validator(mode="after")
    def _consistent(self) -> Profile:
        channels = [self.servo(s).channel for s in SERVOS]
        if len(set(channels)) != len(channels):
            raise ValueError(f"servos share a channel: {dict(zip(SERVOS, channels, strict=True))}")
        for s in SERVOS:
            sv = self.servo(s)
            if not 0 < sv.min < sv.max <= 3000:
                raise ValueError(
                    f"servo {s}: limits must satisfy 0 < min < max <= 3000, got [{sv.min}, {sv.max}]"
                )
        try:
            self.pulses(self.rest.values())
        except ValueError as e:
            raise ValueError(f"rest pose: {e}") from None
        return self

    # -- mapping -------------------------------------------------------------------------
    def servo(self, name: str) -> Servo:
        return getattr(self.servos, name)

    @property
    def channels(self) -> list[int]:
        """Channel numbers in ascending order: the order of :meth:`pulses`' result."""
        return sorted(self.servo(s).channel for s in SERVOS)

    def servo_order(self) -> list[str]:
        """Servo names in channel order."""
        return sorted(SERVOS, key=lambda s: self.servo(s).channel)

    def pulses(self, physical: Sequence[float], *, clamp: bool = False) -> list[int]:
        """Six physical values (component order) → six integer pulses in channel order."""
        values, _ = self.workspace.check(physical, clamp=clamp)
        by_servo = self._servo_pulses(values)
        for s, p in by_servo.items():
            sv = self.servo(s)
            if not sv.min <= p <= sv.max:
                raise PulseLimitError(s, sv.channel, p, sv.min, sv.max)
        return [by_servo[s] for s in self.servo_order()]

    def servo_angles(self, physical: Sequence[float]) -> dict[str, float]:
        """Servo angles in degrees (before the angle→pulse mapping) for five servos."""
        height, distance, heading, wrist_angle, wrist_rotation, _ = as_six(physical)
        ik = kinematics.inverse(height, distance, wrist_angle, self.links.humerus, self.links.ulna)
        if self.truncate_ik_angles:
            ik = kinematics.ArmAngles(*(float(math.trunc(a)) for a in ik))
        return {
            "base": 90.0 + heading + self.servos.base.angle_offset,
            "shoulder": ik.shoulder + self.servos.shoulder.angle_offset,
            "elbow": 180.0 - ik.elbow + self.servos.elbow.angle_offset,
            "wrist": 180.0 - ik.wrist + self.servos.wrist.angle_offset,
            "wrist_rotate": wrist_rotation + self.servos.wrist_rotate.angle_offset,
        }

    def _servo_pulses(self, values: np.ndarray) -> dict[str, int]:
        out = {
            s: self._quantize(self._angle_to_pulse(a)) + self.servo(s).pulse_offset
            for s, a in self.servo_angles(values).items()
        }
        g = self.gripper_mapping
        gp = g.open_pulse + (g.closed_pulse - g.open_pulse) * (100.0 - values[5]) / 100.0
        out["gripper"] = self._quantize(gp) + self.servos.gripper.pulse_offset
        return out

    def physical_from_pulses(self, pulses: Sequence[float]) -> np.ndarray:
        """Six pulses in channel order → six physical values (forward kinematics).

        On a truncating profile each value is the middle of what truncation kept:
        a pulse p stands for [p, p+1) µs and a whole IK angle a for [a, a+1)°.
        """
        p = np.asarray(pulses, dtype=float).reshape(-1)
        if p.shape != (6,):
            raise ValueError(f"expected six pulses (channels {self.channels}), got {p.size}")
        half = 0.5 if self.quantize == "truncate" else 0.0
        by_servo = {
            s: v + half - self.servo(s).pulse_offset for s, v in zip(self.servo_order(), p, strict=True)
        }
        angle = {s: self._pulse_to_angle(by_servo[s]) - self.servo(s).angle_offset for s in SERVOS[:5]}
        ik = kinematics.ArmAngles(angle["shoulder"], 180.0 - angle["elbow"], 180.0 - angle["wrist"])
        if self.truncate_ik_angles:
            ik = kinematics.ArmAngles(*(_untruncate(a) for a in ik))
        pose = kinematics.forward(*ik, self.links.humerus, self.links.ulna)
        g = self.gripper_mapping
        gripper = 100.0 - 100.0 * (by_servo["gripper"] - g.open_pulse) / (g.closed_pulse - g.open_pulse)
        return np.array(
            [
                pose.height,
                pose.distance,
                angle["base"] - 90.0,
                pose.wrist_angle,
                angle["wrist_rotate"],
                gripper,
            ]
        )

    def normalize(self, physical: Sequence[float]) -> np.ndarray:
        return self.workspace.normalize(physical)

    def denormalize(self, normalized: Sequence[float]) -> np.ndarray:
        return self.workspace.denormalize(normalized)

    def reachable(self, physical: Sequence[float]) -> bool:
        try:
            self.pulses(physical)
        except ValueError:  # out of the box, unreachable, or past a pulse limit
            return False
        return True

    def rest_pulses(self) -> list[int]:
        return self.pulses(self.rest.values())

    def _angle_to_pulse(self, angle: float) -> float:
        m = self.pulse_mapping
        return m.at_0_deg + angle * (m.at_180_deg - m.at_0_deg) / 180.0

    def _pulse_to_angle(self, pulse: float) -> float:
        m = self.pulse_mapping
        return (pulse - m.at_0_deg) * 180.0 / (m.at_180_deg - m.at_0_deg)

    def _quantize(self, x: float) -> int:
        return math.trunc(x) if self.quantize == "truncate" else round(x)


def _untruncate(angle: float) -> float:
    """The middle of the degree that ``math.trunc`` mapped onto round(angle)."""
    whole = round(angle)
    return whole + 0.5 if whole > 0 else whole - 0.5 if whole < 0 else 0.0


def load_profile(path_or_name: str | Path = "default") -> Profile:
    """Load a profile by built-in name (``default``, ``ucf``) or by YAML path."""
    text, where = _read(path_or_name)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        line = f" line {mark.line + 1}" if mark else ""
        raise ProfileError(f"{where}:{line} is not valid YAML ({getattr(e, 'problem', e)})") from None
    if not isinstance(data, dict):
        raise ProfileError(f"{where}: expected a mapping of profile settings")
    try:
        return Profile.model_validate(data)
    except ValidationError as e:
        err = e.errors()[0]
        loc = ".".join(str(x) for x in err["loc"]) or "profile"
        msg = err["msg"].removeprefix("Value error, ")
        more = f" (and {len(e.errors()) - 1} more)" if len(e.errors()) > 1 else ""
        raise ProfileError(f"{where}: {loc}: {msg}{more}") from None


def _read(path_or_name: str | Path) -> tuple[str, str]:
    name = str(path_or_name)
    if name in BUILTIN:
        res = resources.files("al5d") / "profiles" / f"al5d-{name}.yaml"
        return res.read_text(encoding="utf-8"), f"profile '{name}'"
    path = Path(name).expanduser()
    if not path.is_file():
        raise ProfileError(f"profile '{name}' not found: give a YAML path or one of {', '.join(BUILTIN)}")
    try:
        return path.read_text(encoding="utf-8"), str(path)
    except (OSError, UnicodeDecodeError) as e:
        raise ProfileError(f"{path}: cannot read ({e})") from None
