import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import al5d
from al5d.config_space import COMPONENTS
from tests.conftest import ROOT


def test_builtin_profiles_and_paths_agree():
    for name in ("default", "ucf"):
        by_name = al5d.load_profile(name)
        by_path = al5d.load_profile(ROOT / "hardware" / f"al5d-{name}.yaml")
        assert by_name == by_path
        assert by_name.rest_pulses()  # each names a reachable rest pose


def test_ucf_reproduces_the_recorded_pulses(real_demos: Path):
    profile = al5d.load_profile("ucf")
    frames = mismatches = 0
    for action in sorted(real_demos.glob("*/_action.yaml")):
        for entry in yaml.safe_load(action.read_text()):
            target = entry["rc-position-target"]
            want = [math.trunc(entry["rc-pulse-target"][str(ch)]) for ch in range(6)]
            frames += 1
            mismatches += profile.pulses([target[c] for c in COMPONENTS]) != want
    assert frames == 2655
    assert mismatches == 0


def test_ucf_base_runs_to_2540():
    p = al5d.load_profile("ucf")
    assert p.pulses([3, 5, 90, -45, 75, 50])[0] == 2540


def test_issue_example_pulses():
    p = al5d.load_profile("ucf")
    assert p.pulses([4.9, 5.1, -1.5, -43.5, 74.5, 95]) == [1523, 1715, 1577, 1333, 1327, 1075]


inner6 = st.lists(st.floats(0.02, 0.98, allow_nan=False), min_size=6, max_size=6)


def _round_trip(name, n):
    p = al5d.load_profile(name)
    phys = p.denormalize(n)
    try:
        pulses = p.pulses(phys)
    except al5d.PulseLimitError:
        assume(False)  # the default profile's wrist cannot reach a corner of the paper's box
    back = p.physical_from_pulses(pulses)
    if np.all((back >= p.workspace.low) & (back <= p.workspace.high)):
        assert p.pulses(back) == pulses  # FK lands on the very same integer pulses
    return np.abs(back - phys)


@settings(max_examples=300, deadline=None)
@given(inner6)
def test_default_round_trip_within_a_pulse_step(n):
    err = _round_trip("default", n)
    # Half a 1 µs step of each servo: 0.045° of a servo angle, 1/30 of a gripper unit.
    assert err[2] <= 0.046 and err[4] <= 0.046 and err[5] <= 1 / 30 + 1e-9
    assert err[0] <= 0.02 and err[1] <= 0.02 and err[3] <= 3 * 0.046


@settings(max_examples=300, deadline=None)
@given(inner6)
def test_ucf_round_trip_within_what_truncation_keeps(n):
    err = _round_trip("ucf", n)
    assert err[2] <= 0.046 and err[4] <= 0.046 and err[5] <= 1 / 30 + 1e-9
    # Whole-degree IK angles: each servo angle is known to ±0.5°.
    assert err[3] <= 1.5
    assert err[1] <= 0.05
    assert err[0] <= 0.15  # ±0.5° at shoulder and elbow move the wrist point this much


def test_channel_map_swaps_wrist_rotate_and_gripper(tmp_path):
    data = yaml.safe_load((ROOT / "hardware" / "al5d-default.yaml").read_text())
    data["servos"]["wrist_rotate"]["channel"], data["servos"]["gripper"]["channel"] = 5, 4
    path = tmp_path / "swapped.yaml"
    path.write_text(yaml.safe_dump(data))
    swapped, std = al5d.load_profile(path), al5d.load_profile("default")
    pose = [3, 5, 10, -45, 70, 20]
    a, b = std.pulses(pose), swapped.pulses(pose)
    assert a[:4] == b[:4] and a[4] == b[5] and a[5] == b[4]
    assert np.allclose(swapped.physical_from_pulses(b), std.physical_from_pulses(a))


def _write(tmp_path, mutate):
    data = yaml.safe_load((ROOT / "hardware" / "al5d-default.yaml").read_text())
    mutate(data)
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_malformed_yaml(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: x\nservos: [unclosed\n")
    with pytest.raises(al5d.ProfileError, match=r"bad.yaml: line \d+ is not valid YAML"):
        al5d.load_profile(path)


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda d: d["servos"]["elbow"].update(min=2000, max=1000), "servo elbow: limits must satisfy"),
        (lambda d: d["servos"]["gripper"].update(channel=0), "share a channel"),
        (lambda d: d["workspace"].update(height={"min": 5, "max": 1}), "min 5 must be below max 1"),
        (lambda d: d["rest"].update(height=9), "rest pose: height = 9 is outside"),
        (lambda d: d["servos"]["base"].update(max=1400), "rest pose: base .* outside the profile's limits"),
        (lambda d: d.update(baud="fast"), "baud"),
        (lambda d: d.update(colour="red"), "colour"),
    ],
)
def test_inconsistent_profiles_are_refused(tmp_path, mutate, message):
    with pytest.raises(al5d.ProfileError, match=message):
        al5d.load_profile(_write(tmp_path, mutate))


def test_pulse_outside_limits_is_refused():
    p = al5d.load_profile("default")
    with pytest.raises(al5d.PulseLimitError, match="base"):
        # In the box, but a tighter limit than the box needs.
        p.model_copy(
            update={
                "servos": p.servos.model_copy(update={"base": p.servos.base.model_copy(update={"max": 1600})})
            }
        ).pulses([3, 5, 60, -45, 75, 50])


def test_missing_profile_names_the_choices():
    with pytest.raises(al5d.ProfileError, match="give a YAML path or one of default, ucf"):
        al5d.load_profile("nope")
