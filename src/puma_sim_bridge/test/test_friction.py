"""Unit tests of the implicit friction solver (pure Python, no PyBullet)."""

import math

import numpy as np
import pytest

from puma_sim_bridge.friction import FrictionSolver, kinetic_friction_level, sliding_speed


def _single(fc=4.0, fs=5.0, vs=1e-6, enabled=True):
    return FrictionSolver([fc], [fs], vs, enabled=enabled)


def test_kinetic_level_hand_values():
    # Fc + (Fs - Fc) exp(-(v/vs)^2): at 0 it is Fs, at vs it is Fc + (Fs-Fc)/e.
    assert kinetic_friction_level(0.0, 6.0, 7.5, 0.01) == 7.5
    assert kinetic_friction_level(0.01, 6.0, 7.5, 0.01) == pytest.approx(6.0 + 1.5 / math.e)
    assert kinetic_friction_level(-0.01, 6.0, 7.5, 0.01) == pytest.approx(6.0 + 1.5 / math.e)
    assert kinetic_friction_level(1.0, 6.0, 7.5, 0.01) == 6.0


def test_single_joint_sticks_below_stiction_impulse():
    # M = 2 kg m^2, dt = 1 ms -> c = dt/M = 5e-4 rad/s per N m; c*Fs = 2.5e-3 rad/s.
    # v_free = 2e-3 rad/s is stopped by f = -v_free/c = -4 N m (|f| <= Fs = 5).
    s = _single()
    f, lim, v = s.solve([[0.5]], [2e-3], 1e-3)
    assert f[0] == pytest.approx(-4.0, rel=1e-12)
    assert lim == (0.0,)
    assert abs(v[0]) < 1e-18


def test_single_joint_slides_above_stiction_impulse():
    # v_free = 1e-2 > c*Fs: slides; with vs tiny, friction is Coulomb: f = -4 N m,
    # v_next = 1e-2 - 5e-4 * 4 = 8e-3 rad/s.  Negative direction is symmetric.
    s = _single()
    f, _, v = s.solve([[0.5]], [1e-2], 1e-3)
    assert f[0] == pytest.approx(-4.0, rel=1e-12)
    assert v[0] == pytest.approx(8e-3, rel=1e-12)
    s.reset()
    f, _, v = s.solve([[0.5]], [-1e-2], 1e-3)
    assert f[0] == pytest.approx(4.0, rel=1e-12)
    assert v[0] == pytest.approx(-8e-3, rel=1e-12)


def test_breakaway_threshold_is_the_stiction_level():
    # From rest, a constant torque tau gives v_free = c * tau: sticks iff tau <= Fs.
    c = 5e-4
    for tau, sticks in [(4.99, True), (4.9999, True), (5.0001, False), (5.01, False)]:
        s = _single()
        f, _, v = s.solve([[0.5]], [c * tau], 1e-3)
        assert (abs(v[0]) < 1e-15) == sticks, tau
        if sticks:
            assert f[0] == pytest.approx(-tau, rel=1e-12)


def test_stribeck_solution_is_implicit():
    # u + c Fk(u) = a at the end-of-step speed, with u in the Stribeck region.
    fc, fs, vs, c = 6.0, 7.5, 0.01, 6e-4
    for a in (c * fs * 1.001, 0.005, 0.01, 0.03, 0.2):
        u = sliding_speed(a, c, fc, fs, vs)
        assert 0.0 < u <= a - c * fc + 1e-18
        assert u + c * kinetic_friction_level(u, fc, fs, vs) == pytest.approx(a, abs=1e-16)


def test_friction_never_reverses_velocity():
    s = FrictionSolver([6.0], [7.5], 0.01)
    rng = np.random.default_rng(1)
    for v_free in rng.uniform(-0.05, 0.05, 200):
        s.reset()
        _, _, v = s.solve([[1.0 / 0.8]], [v_free], 5e-4)
        assert v[0] * v_free >= 0.0
        assert abs(v[0]) <= abs(v_free)


def test_coupled_solution_satisfies_friction_law():
    # A coupled 3-joint case (M with off-diagonal terms) from several free velocities:
    # the result must satisfy v = v_free + dt Minv f and, per joint, either stick with
    # |f| <= Fs or slide with f = -sign(v) Fk(|v|).
    m = np.array([[1.6, 0.1, 0.05], [0.1, 1.2, 0.45], [0.05, 0.45, 0.45]])
    minv = np.linalg.inv(m)
    dt = 5e-4
    fc, fs, vs = (6.0, 6.0, 3.0), (7.5, 7.5, 3.75), 0.01
    s = FrictionSolver(fc, fs, vs)
    rng = np.random.default_rng(7)
    n_stick = n_slide = 0
    for _ in range(300):
        v_free = rng.uniform(-0.02, 0.02, 3)
        f, lim, v = s.solve(minv.tolist(), v_free.tolist(), dt)
        assert s.last_converged
        assert lim == (0.0, 0.0, 0.0)
        np.testing.assert_allclose(v, v_free + dt * minv @ np.array(f), atol=1e-13)
        for i in range(3):
            if abs(v[i]) < 1e-12:
                n_stick += 1
                assert abs(f[i]) <= fs[i] * (1 + 1e-12)
            else:
                n_slide += 1
                expected = -math.copysign(kinetic_friction_level(v[i], fc[i], fs[i], vs), v[i])
                assert f[i] == pytest.approx(expected, rel=1e-9)
    assert n_stick > 50 and n_slide > 50  # both regimes were exercised


def test_disabled_friction_gives_zero_torque():
    s = _single(enabled=False)
    f, lim, v = s.solve([[0.5]], [2e-3], 1e-3)
    assert f == (0.0,) and lim == (0.0,) and v == (2e-3,)


def test_limit_bound_is_an_inelastic_stop():
    # Upper bound 1e-3 rad/s: a joint sliding at 8e-3 after friction is stopped there by a
    # negative limit torque (1e-3 - 8e-3)/c = -14 N m; the friction stays kinetic.
    s = _single()
    f, lim, v = s.solve([[0.5]], [1e-2], 1e-3, v_lower=[-1.0], v_upper=[1e-3])
    assert v[0] == pytest.approx(1e-3, rel=1e-12)
    assert f[0] == pytest.approx(-4.0)
    assert lim[0] == pytest.approx(-14.0, rel=1e-9)
    # Moving away from the bound: no limit torque.
    s.reset()
    f, lim, v = s.solve([[0.5]], [-1e-2], 1e-3, v_lower=[-1.0], v_upper=[0.0])
    assert lim == (0.0,)
    assert v[0] == pytest.approx(-8e-3, rel=1e-12)


def test_general_n_path_matches_three_joint_path():
    m = np.array([[1.6, 0.1, 0.05], [0.1, 1.2, 0.45], [0.05, 0.45, 0.45]])
    minv = np.linalg.inv(m).tolist()
    s3 = FrictionSolver((6.0, 6.0, 3.0), (7.5, 7.5, 3.75), 0.01)
    sn = FrictionSolver((6.0, 6.0, 3.0), (7.5, 7.5, 3.75), 0.01)
    v_free = [0.004, -0.03, 0.01]
    lo, hi = [-1.0, -1.0, -1.0], [1.0, 1.0, 0.0]
    r3 = s3.solve(minv, v_free, 5e-4, lo, hi)
    rn = sn._solve_n(minv, v_free, 5e-4, lo, hi)
    for a, b in zip(r3, rn):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize('kwargs, match', [
    (dict(coulomb=[-1.0], stiction=[1.0], stribeck_velocity=0.01), 'coulomb'),
    (dict(coulomb=[2.0], stiction=[1.0], stribeck_velocity=0.01), 'stiction'),
    (dict(coulomb=[1.0], stiction=[1.0, 2.0], stribeck_velocity=0.01), 'stiction'),
    (dict(coulomb=[1.0], stiction=[1.0], stribeck_velocity=0.0), 'stribeck_velocity'),
    (dict(coulomb=[], stiction=[], stribeck_velocity=0.01), 'coulomb'),
])
def test_solver_rejects_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        FrictionSolver(**kwargs)
