import numpy as np
import pytest

import al5d
from al5d.trajectory import MotionLimits, RandomTrajectory, coverage, format_coverage

UCF = al5d.load_profile("ucf")
PER_TENTH = np.array([0.1, 0.1, 1.5, 1.5, 0.5, 5.0])  # the real data's largest steps per 0.1 s


def test_steps_stay_within_the_real_datas_rates():
    x = RandomTrajectory(UCF, seed=1).sample(300, 10)
    assert x.shape == (3000, 6)
    assert np.all(np.abs(np.diff(x, axis=0)) <= PER_TENTH + 1e-9)


def test_acceleration_limited():
    lim = MotionLimits()
    x = RandomTrajectory(UCF, seed=2, limits=lim).sample(120, 50)
    acc = np.abs(np.diff(x, 2, axis=0)) * 50**2
    assert np.all(acc <= np.array(lim.acceleration) * 1.01)


def test_seeded_reproducible_and_rate_independent():
    a = RandomTrajectory(UCF, seed=(7, 3)).sample(60, 10)
    b = RandomTrajectory(UCF, seed=(7, 3)).sample(60, 30)[::3]
    c = RandomTrajectory(UCF, seed=(7, 4)).sample(60, 10)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_every_sample_reachable_and_in_box():
    default = al5d.load_profile("default")
    for p in (UCF, default):
        for q in RandomTrajectory(p, seed=5).sample(200, 5):
            p.pulses(q)  # raises when outside the box or the servo limits


def test_coverage_report():
    x = RandomTrajectory(UCF, seed=0).sample(1200, 10)
    hist = coverage(np.array([UCF.normalize(q) for q in x]))
    assert list(hist) == list(al5d.COMPONENTS)
    assert all(len(h) == 10 and sum(h) == 12000 for h in hist.values())
    assert all(min(h) > 0 for h in hist.values())  # twenty minutes reach every tenth
    text = format_coverage(hist)
    assert "10/10 bins" in text and "wrist_rotation" in text


def test_bad_box_is_reported():
    box = al5d.WorkspaceBox(distance={"min": 12.9, "max": 13.0}, height={"min": 4.9, "max": 5.0})
    profile = UCF.model_copy(update={"workspace": box})
    with pytest.raises(ValueError, match="reachable waypoint"):
        RandomTrajectory(profile, seed=0).sample(1, 10)
