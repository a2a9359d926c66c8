"""Tests of the measured signals' integral and its anti-windup (no ROS)."""

import numpy as np
import pytest

from tde_fuzzy_controller.core.config import ControllerConfig
from tde_fuzzy_controller.core.laws import LawSetup, TdeController
from tde_fuzzy_controller.core.rest import PAPER_REST
from tde_fuzzy_controller.core.signals import MeasuredSignals
from tde_fuzzy_controller.core.trajectory import quintic

L = 0.002
KP = np.array([100.0, 100.0, 100.0])
KD = np.array([20.0, 20.0, 20.0])


def _old_integral(errors, dt):
    """Return the integral as s had it before the anti-windup: 0.5 dt (e + e1) per step."""
    e_int = np.zeros(3)
    for e1, e in zip(errors[:-1], errors[1:]):
        e_int += 0.5 * dt * (e + e1)
    return e_int


def test_without_excess_the_integral_and_s_are_bit_identical_to_the_plain_trapezoid():
    rng = np.random.default_rng(3)
    q_d = rng.normal(0.0, 0.1, (50, 3))
    sig = MeasuredSignals(3)
    sig.reset(np.zeros(3))
    z = np.zeros(3)
    for row in q_d:
        sig.update(z, L, row, z, KP, KD)
    expected = _old_integral(list(q_d), L)
    np.testing.assert_array_equal(sig.integral, expected)
    np.testing.assert_array_equal(sig.s, KD * (q_d[-1] - q_d[0]) + KP * expected)


def test_conditional_integration_freezes_only_what_pushes_into_saturation():
    sig = MeasuredSignals(3)
    sig.reset(np.zeros(3))
    z = np.zeros(3)
    e = np.array([0.1, 0.1, -0.1])
    sig.update(z, L, e, z, KP, KD)           # first sample: e(0), nothing integrated
    # Joint 0: clipped from above and e > 0 (integrating pushes further): frozen.
    # Joint 1: clipped from below, e > 0 (integrating pulls out of saturation): integrated.
    # Joint 2: not clipped: integrated.
    excess = np.array([5.0, -5.0, 0.0])
    for _ in range(10):
        sig.update(z, L, e, z, KP, KD, excess)
    np.testing.assert_allclose(sig.integral, [0.0, 10 * L * 0.1, -10 * L * 0.1])
    # s keeps its formula: de - de(0) + KD (e - e(0)) + KP integral(e), here KP integral.
    np.testing.assert_allclose(sig.s, KP * sig.integral)


def _reference(t):
    """0 -> 0.6 rad (beyond the end stop at 0.3 rad) in 0.5 s, hold; at 2 s back to 0.2."""
    t0, a, b = (0.0, 0.0, 0.6) if t < 2.0 else (2.0, 0.6, 0.2)
    p, dp, ddp = quintic((t - t0) / 0.5)
    return a + (b - a) * p, (b - a) * dp / 0.5, (b - a) * ddp / 0.25


def _end_stop_loop(law, anti_windup, duration=4.0):
    """
    One joint against gravity (20 N m) with a hard end stop at 0.3 rad, limits 30 N m.

    Until 2 s the reference lies beyond the stop, so the torque saturates and the error
    cannot be removed; then it comes back to 0.2 rad, which the arm can reach. Returns
    (t, q, q_d, integral(e)) per step.
    """
    cfg = ControllerConfig(joints=('j',), law=law, kp=(100.0,), kd=(20.0,), m_bar=(0.789,),
                           effort_limits=(30.0,), k=(10.0,), gamma=(0.4,))
    # The paper's s: the reference rests between its moves, where the quiet hold would act.
    c = TdeController(LawSetup(cfg, anti_windup=anti_windup, rest=PAPER_REST))
    bias, m, stop = 20.0, 0.789, 0.3
    c.reset([0.0], [bias])
    q = dq = 0.0
    rows = []
    for k in range(int(round(duration / L))):
        t = k * L
        q_d, dq_d, ddq_d = _reference(t)
        tau = c.step(np.array([q]), L, np.array([q_d]), np.array([dq_d]),
                     np.array([ddq_d]))[0]
        a = (tau - bias) / m
        q, dq = q + dq * L + 0.5 * a * L * L, dq + a * L
        if q >= stop:
            q, dq = stop, min(dq, 0.0)
        rows.append((t, q, q_d, c._signals.integral[0]))
    return np.array(rows)


@pytest.mark.parametrize('law, ratio', [('tde_ivf', 0.5), ('tde_tsm', 0.5),
                                        ('tde_fuzzy', 0.8)])
def test_anti_windup_bounds_the_integral_and_reduces_the_recovery_overshoot(law, ratio):
    plain = _end_stop_loop(law, anti_windup=False)
    guarded = _end_stop_loop(law, anti_windup=True)
    t = plain[:, 0]
    i1, i15, i2 = (np.searchsorted(t, x) for x in (1.0, 1.5, 2.0))
    # Unprotected: integral(e) grows linearly (about 0.3 rad * t) as long as the target is
    # out of reach: without bound.
    growth = plain[[i1, i15, i2], 3]
    assert growth[0] < growth[1] < growth[2]
    assert growth[2] - growth[0] > 0.25
    # Protected: it stays bounded, near where the saturation began.
    assert np.abs(guarded[i1:i2, 3]).max() < 0.01
    # Target reachable again (0.2 rad from 2.5 s on): the overshoot beyond it is smaller.
    after = t >= 2.5
    overshoot_plain = (plain[after, 1] - 0.2).max()
    overshoot_guarded = (guarded[after, 1] - 0.2).max()
    assert overshoot_guarded < ratio * overshoot_plain, (overshoot_guarded, overshoot_plain)


def test_anti_windup_changes_nothing_while_nothing_saturates():
    from tde_fuzzy_controller.core.trajectory import ProfileConfig, QuinticProfile
    cfg = ControllerConfig(law='tde_fuzzy')
    m = 1.3 * np.array(cfg.m_bar)          # the true inertia differs from M-bar: errors
    bias = np.array([0.0, 25.0, 8.0])
    runs = []
    for anti_windup in (False, True):
        c = TdeController(LawSetup(cfg, anti_windup=anti_windup))
        c.reset([0.0, 0.0, 0.0], bias)
        profile = QuinticProfile(ProfileConfig(targets_deg=(30.0,), move_duration=1.0),
                                 [0.0, 0.0, 0.0])
        q_d, dq_d, ddq_d = np.zeros(3), np.zeros(3), np.zeros(3)
        q, dq = np.zeros(3), np.zeros(3)
        out = []
        for k in range(1000):
            profile.sample(k * L, q_d, dq_d, ddq_d)
            tau = c.step(q.copy(), L, q_d, dq_d, ddq_d)
            assert not c.saturated.any()
            out.append((tau.copy(), c.s.copy()))
            a = (tau - bias) / m
            q, dq = q + dq * L + 0.5 * a * L * L, dq + a * L
        runs.append(np.array(out))
    assert np.abs(runs[0][:, 1]).max() > 0.0
    np.testing.assert_array_equal(runs[0], runs[1])


def test_baselines_do_not_opt_in():
    from tde_fuzzy_controller.core.baselines import PidEffortController
    import inspect
    source = inspect.getsource(PidEffortController.step)
    assert 'sig.update(q, dt, q_d, dq_d, setup.sliding_kp, setup.sliding_kd)' in source


def test_a_moving_start_has_the_given_velocity_and_no_phantom_acceleration():
    v = np.array([0.18, -0.05, 0.3])
    q0 = np.array([0.3, 0.2, -0.1])
    sig = MeasuredSignals(3)
    sig.reset(q0, v, L)
    z = np.zeros(3)
    sig.update(q0, L, q0, z, KP, KD)
    np.testing.assert_allclose(sig.dq, v, rtol=1e-12)
    np.testing.assert_allclose(sig.ddq_prev, 0.0, atol=1e-9)
    np.testing.assert_array_equal(sig.s, 0.0)      # s starts at zero whatever the motion
    sig.update(q0 + v * L, L, q0, z, KP, KD)
    np.testing.assert_allclose(sig.dq, v, rtol=1e-9)
    np.testing.assert_allclose(sig.ddq_prev, 0.0, atol=1e-6)
    # At rest (no velocity given) the same moving samples show the phantom acceleration
    # v / L that a restarted controller must not see.
    rest = MeasuredSignals(3)
    rest.reset(q0)
    rest.update(q0, L, q0, z, KP, KD)
    rest.update(q0 + v * L, L, q0, z, KP, KD)
    np.testing.assert_allclose(rest.ddq_prev, v / L, rtol=1e-9)


def test_tde_reactivated_on_a_moving_arm_starts_from_the_seed_without_a_kick():
    setup = LawSetup(ControllerConfig(law='tde_fuzzy'))
    core = TdeController(setup)
    v = np.array([0.18, 0.18, 0.18])
    q0 = np.radians([20.5, 20.5, 20.5])
    tau0 = np.array([7.0, 28.0, 12.0])
    core.reset(q0, tau0, v, L)
    z = np.zeros(3)
    tau = core.step(q0, L, q0, z, z)
    # TDE part = the seed (no phantom acceleration); injection brakes the motion: Mbar KD v.
    np.testing.assert_allclose(core.tde, tau0, rtol=1e-9)
    np.testing.assert_allclose(tau, tau0 - setup.m_bar * KD * v, rtol=1e-9)
