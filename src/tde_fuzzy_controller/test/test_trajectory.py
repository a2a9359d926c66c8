"""Tests of the quintic reference (no ROS)."""

import math

import numpy as np
import pytest

from tde_fuzzy_controller.core.trajectory import ProfileConfig, QuinticProfile, quintic


def _sample(profile, t, n=3):
    q, qd, qdd = np.zeros(n), np.zeros(n), np.zeros(n)
    profile.sample(t, q, qd, qdd)
    return q, qd, qdd


def test_quintic_blend_end_conditions_and_midpoint():
    assert quintic(0.0) == (0.0, 0.0, 0.0)
    assert quintic(1.0) == (1.0, 0.0, 0.0)
    p, dp, ddp = quintic(0.5)
    # 10/8 - 15/16 + 6/32 = 0.5; 30 * 0.25 * 0.25 = 1.875; 60 * 0.5 * (1 - 1.5 + 0.5) = 0
    assert p == pytest.approx(0.5)
    assert dp == pytest.approx(1.875)
    assert ddp == pytest.approx(0.0, abs=1e-12)


def test_quintic_derivatives_match_finite_differences():
    h = 1e-6
    for tau in (0.1, 0.3, 0.77):
        p, dp, ddp = quintic(tau)
        assert dp == pytest.approx((quintic(tau + h)[0] - quintic(tau - h)[0]) / (2 * h),
                                   rel=1e-6)
        assert ddp == pytest.approx((quintic(tau + h)[1] - quintic(tau - h)[1]) / (2 * h),
                                    rel=1e-5)


def test_paper_protocol_waypoints():
    profile = QuinticProfile(ProfileConfig(), start=[0.0, 0.0, 0.0])
    assert profile.duration == 20.0
    for t, deg in ((0.0, 0.0), (5.0, 30.0), (10.0, 0.0), (15.0, 45.0), (20.0, 0.0),
                   (25.0, 0.0), (2.5, 15.0), (12.5, 22.5)):
        q, qd, qdd = _sample(profile, t)
        np.testing.assert_allclose(np.degrees(q), deg, atol=1e-9, err_msg=f't={t}')
    for t in (0.0, 5.0, 10.0, 15.0, 20.0):
        q, qd, qdd = _sample(profile, t)
        np.testing.assert_allclose(qd, 0.0, atol=1e-12)
        np.testing.assert_allclose(qdd, 0.0, atol=1e-12)


def test_peak_velocity_and_acceleration_of_a_move():
    # A quintic move of amplitude A over T peaks at 15/8 A/T in velocity and
    # 10/sqrt(3) A/T^2 in acceleration.
    profile = QuinticProfile(ProfileConfig(targets_deg=(30.0,), move_duration=5.0), [0.0])
    a = math.radians(30.0)
    _, qd, _ = _sample(profile, 2.5, n=1)
    assert qd[0] == pytest.approx(15.0 / 8.0 * a / 5.0)
    tau = 0.5 - math.sqrt(3.0) / 6.0
    _, _, qdd = _sample(profile, tau * 5.0, n=1)
    assert qdd[0] == pytest.approx(10.0 / math.sqrt(3.0) * a / 25.0)
    _, qd_back, _ = _sample(profile, 7.5, n=1)
    assert qd_back[0] == pytest.approx(-qd[0])


def test_profile_starts_at_the_activation_position():
    start = [0.1, -0.2, 0.3]
    profile = QuinticProfile(ProfileConfig(targets_deg=(10.0,), move_duration=1.0), start)
    q, _, _ = _sample(profile, 0.0)
    np.testing.assert_allclose(q, start)
    q, _, _ = _sample(profile, 1.0)
    np.testing.assert_allclose(q, np.array(start) + math.radians(10.0))


@pytest.mark.parametrize('kwargs, match', [
    ({'targets_deg': ()}, 'at least one'),
    ({'targets_deg': (30.0, float('nan'))}, 'finite'),
    ({'move_duration': 0.0}, 'move_duration'),
    ({'move_duration': float('inf')}, 'move_duration'),
], ids=['no-targets', 'nan-target', 'zero-duration', 'inf-duration'])
def test_invalid_profile_is_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ProfileConfig(**kwargs).validate()
