"""Tests of the TDC step (no ROS): hand-computed values and a closed loop on a known plant."""

import math

import numpy as np
import pytest

from tde_fuzzy_controller.core.config import ControllerConfig
from tde_fuzzy_controller.core.laws import TdeController
from tde_fuzzy_controller.core.trajectory import ProfileConfig, QuinticProfile

L = 0.002


def _controller(**kwargs):
    return TdeController(ControllerConfig(**kwargs))


def test_first_tdc_step_by_hand():
    c = _controller()
    c.reset([0.0, 0.0, 0.0], tau0=[1.0, 2.0, 3.0])
    # The first sample after activation: history is the activation position, so dq = 0 and
    # ddq(t-L) = 0 if the arm has not moved.
    q = np.array([0.0, 0.0, 0.0])
    tau = c.step(q, L, np.array([0.002, 0.0, 0.0]), np.array([0.1, 0.0, 0.0]),
                 np.array([1.0, 0.0, 0.0]))
    # joint 1: tde = 1; injection = 0.789 (1 + 20 * 0.1 + 100 * 0.002) = 0.789 * 3.2
    assert tau[0] == pytest.approx(1.0 + 0.789 * 3.2)
    assert tau[1] == pytest.approx(2.0)
    assert tau[2] == pytest.approx(3.0)
    np.testing.assert_allclose(c.s, 0.0)


def test_second_tdc_step_by_hand():
    c = _controller()
    c.reset([0.0, 0.0, 0.0], tau0=[1.0, 2.0, 3.0])
    z = np.zeros(3)
    c.step(z.copy(), L, z, z, z)           # tau = (1, 2, 3): nothing to inject
    q = np.array([1e-5, 0.0, -2e-5])
    q_d = np.array([0.002, 0.0, 0.0])
    dq_d = np.array([0.1, 0.0, 0.0])
    ddq_d = np.array([1.0, 0.0, 0.0])
    tau = c.step(q, L, q_d, dq_d, ddq_d)
    # joint 1: dq = 1e-5 / 0.002 = 0.005; ddq(t-L) by eq. (18) = 1e-5 / 4e-6 = 2.5
    # tde = 1 - 0.789 * 2.5 = -0.9725
    # e = 0.00199, de = 0.095: injection = 0.789 (1 + 1.9 + 0.199) = 2.445111
    assert c.dq[0] == pytest.approx(0.005)
    assert c.ddq_prev[0] == pytest.approx(2.5)
    assert c.tde[0] == pytest.approx(-0.9725)
    assert c.injection[0] == pytest.approx(2.445111)
    assert tau[0] == pytest.approx(1.472611)
    # joint 3: dq = -0.01, ddq = -5: tde = 3 + 0.357 * 5 = 4.785;
    # e = 2e-5, de = 0.01: injection = 0.357 (0.2 + 0.002) = 0.072114
    assert tau[2] == pytest.approx(4.785 + 0.072114)
    # s = de - de(0) + KD (e - e(0)) + KP * trapezoid(e): joint 1 had e(0) = de(0) = 0
    assert c.s[0] == pytest.approx(0.095 + 20 * 0.00199 + 100 * 0.5 * L * 0.00199)


def test_unequal_intervals_use_the_general_second_difference():
    from tde_fuzzy_controller.core.laws import LawSetup
    from tde_fuzzy_controller.core.rest import PAPER_REST
    c = TdeController(LawSetup(ControllerConfig(
        joints=('a',), kp=(0.0,), kd=(0.0,), m_bar=(1.0,), effort_limits=(1e9,), k=(0.0,),
        gamma=(0.4,)), rest=PAPER_REST))
    c.reset([0.0], tau0=[0.0])
    z = np.zeros(1)
    # q = t^2 / 2 sampled at t = 0, 0.002, 0.005: ddq is 1 whatever the intervals.
    c.step(np.array([0.0]), 0.002, z, z, z)
    c.step(np.array([0.5 * 0.002 ** 2]), 0.002, z, z, z)
    c.step(np.array([0.5 * 0.005 ** 2]), 0.003, z, z, z)
    assert c.ddq_prev[0] == pytest.approx(1.0)


def test_torque_is_clipped_and_the_tde_remembers_the_clipped_torque():
    c = _controller()
    c.reset([0.0, 0.0, 0.0], tau0=[0.0, 0.0, 0.0])
    z = np.zeros(3)
    big = np.array([1.0, -1.0, 1.0])  # 1 rad of error: 100 * 0.789 = 78.9 N m > 76
    tau = c.step(z.copy(), L, big, z, z)
    np.testing.assert_allclose(tau, [76.0, -71.3, 35.7])
    np.testing.assert_array_equal(c.saturated, [True, False, False])
    assert c.effort_unsaturated[0] == pytest.approx(78.9)
    c.step(z.copy(), L, z, z, z)
    # Next step: tde = clipped 76 (not 78.9), injection 0, arm did not move.
    assert c.tde[0] == pytest.approx(76.0)


def _simulate_plant(c, m, bias, profile, n_steps):
    """Discrete plant m ddq + bias = tau with zero-order hold, exact over each period."""
    n = len(m)
    q, dq = np.zeros(n), np.zeros(n)
    q_d, dq_d, ddq_d = np.zeros(n), np.zeros(n), np.zeros(n)
    worst = np.zeros(n)
    for k in range(n_steps):
        profile.sample(k * L, q_d, dq_d, ddq_d)
        tau = c.step(q.copy(), L, q_d, dq_d, ddq_d)
        worst = np.maximum(worst, np.abs(q_d - q))
        a = (tau - bias) / m
        q = q + dq * L + 0.5 * a * L * L
        dq = dq + a * L
    return worst


def test_tdc_cancels_unknown_constant_dynamics_and_does_not_sag():
    """With M = Mbar and a constant unknown load, TDC tracks to within discretisation."""
    cfg = ControllerConfig()
    m = np.array(cfg.m_bar)
    gravity = np.array([0.0, 25.0, 8.0])  # N m, unknown to the controller
    c = TdeController(cfg)
    c.reset([0.0, 0.0, 0.0], tau0=gravity)   # seeded with the holding torque
    profile = QuinticProfile(ProfileConfig(targets_deg=(30.0,), move_duration=1.0), [0, 0, 0])
    worst = _simulate_plant(c, m, gravity, profile, 1000)
    assert np.all(worst < math.radians(0.05)), np.degrees(worst)


def test_tdc_with_unseeded_tde_sags_then_recovers():
    cfg = ControllerConfig()
    m = np.array(cfg.m_bar)
    gravity = np.array([0.0, 25.0, 8.0])
    c = TdeController(cfg)
    c.reset([0.0, 0.0, 0.0], tau0=None)
    profile = QuinticProfile(ProfileConfig(targets_deg=(0.0,), move_duration=1.0), [0, 0, 0])
    worst_start = _simulate_plant(c, m, gravity, profile, 50)
    assert worst_start[1] > math.radians(0.01)  # the shoulder sags without the seed
    # ... and TDC pulls it back: the error decays like the desired dynamics (s-plane -10).
    worst_late = _simulate_plant(c, m, gravity, profile, 1000)
    assert worst_late[1] < math.radians(0.2)


@pytest.mark.parametrize('kwargs, match', [
    ({'kp': (1.0, 2.0)}, 'kp: expected 3'),
    ({'kd': (1.0, -2.0, 3.0)}, r'kd\[1\]'),
    ({'m_bar': (0.7, 0.0, 0.3)}, r'm_bar\[1\] = 0.0: must be > 0'),
    ({'m_bar': (0.7, float('nan'), 0.3)}, 'finite'),
    ({'effort_limits': (1.0, 1.0, -1.0)}, 'effort_limits'),
    ({'law': 'lqr'}, 'unknown law'),
    ({'joints': ('a', 'a', 'b')}, 'unique'),
], ids=['kp-length', 'kd-negative', 'mbar-zero', 'mbar-nan', 'limit-negative', 'law',
        'joints'])
def test_invalid_config_is_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ControllerConfig(**kwargs).validate()


def _two_steps(law, **kwargs):
    """Activate, then one step with a known error; return the controller after step 2."""
    c = _controller(law=law, **kwargs)
    c.reset([0.0, 0.0, 0.0], tau0=[0.0, 0.0, 0.0])
    z = np.zeros(3)
    c.step(z.copy(), L, z, z, z)
    q_d = np.array([0.01, -0.02, 0.0])
    c.step(z.copy(), L, q_d, z, z)
    return c


def test_every_law_computes_the_same_sliding_variable():
    # s after step 2 with e(0) = de(0) = 0, e = q_d, de = 0:
    # s = KD e + KP * L/2 * e = (20 + 0.1) e
    for law in ('tdc', 'tde_ivf', 'tde_tsm', 'tde_fuzzy'):
        c = _two_steps(law)
        np.testing.assert_allclose(c.s, [0.201, -0.402, 0.0], err_msg=law)


def test_tdc_has_no_compensator():
    c = _two_steps('tdc')
    np.testing.assert_array_equal(c.compensator, 0.0)


def test_ivf_compensator_by_hand():
    c = _two_steps('tde_ivf')
    # Mbar K s = (0.789 * 10 * 0.201, 0.713 * 15 * -0.402, 0)
    np.testing.assert_allclose(c.compensator, [1.585890, -4.299390, 0.0], rtol=1e-12)
    np.testing.assert_allclose(c.effort, c.tde + c.injection + c.compensator)


def test_tsm_compensator_by_hand():
    c = _two_steps('tde_tsm')
    # Mbar K |s|^0.4 sgn s: 0.201^0.4 = exp(0.4 ln 0.201) = 0.526355, 0.402^0.4 = 0.694515
    expected = [0.789 * 10 * 0.201 ** 0.4, -0.713 * 15 * 0.402 ** 0.4, 0.0]
    np.testing.assert_allclose(c.compensator, expected, rtol=1e-12)
    assert c.compensator[0] == pytest.approx(7.89 * 0.526355, abs=1e-5)


def test_fuzzy_compensator_uses_the_fis():
    from tde_fuzzy_controller.fuzzy import FisConfig, MamdaniFis
    c = _two_steps('tde_fuzzy')
    fis = MamdaniFis(FisConfig.paper())
    expected = np.array([0.789 * 10, 0.713 * 15, 0.357 * 20]) * \
        np.array([fis.evaluate(0.201), fis.evaluate(-0.402), fis.evaluate(0.0)])
    np.testing.assert_allclose(c.compensator, expected, rtol=1e-12)
    assert c.compensator[0] > 0.0 > c.compensator[1]
    assert c.compensator[2] == 0.0


def _run_and_switch(switch_time, new_law='tdc', n_before=5, n_after=40, anti_windup=True):
    """Drive a controller with a constant error, switch law, record the compensator torque."""
    from dataclasses import replace
    from tde_fuzzy_controller.core.laws import LawSetup
    c = TdeController(LawSetup(ControllerConfig(law='tde_ivf', law_switch_time=switch_time),
                               anti_windup=anti_windup))
    c.reset([0.0, 0.0, 0.0], tau0=[0.0, 0.0, 0.0])
    z = np.zeros(3)
    q_d = np.array([0.01, 0.01, 0.01])
    history = []
    for k in range(n_before + n_after):
        if k == n_before:
            c.setup = LawSetup(replace(c.config, law=new_law), anti_windup=anti_windup)
        c.step(z.copy(), L, q_d if k else z, z, z)
        history.append(c.compensator.copy())
    return np.array(history), c


def test_switching_law_cross_fades_the_compensator_torque():
    history, _ = _run_and_switch(0.05)
    before = history[4]
    # The first step under the new setup keeps 1 - L/T = 96 % of the old (IVF) torque.
    assert np.all(history[5] > 0.9 * before)
    steps = np.abs(np.diff(history[4:], axis=0))
    # No step changes the compensator torque by more than its size over the fade (25
    # steps) plus the growth of s; an abrupt switch would drop it by `before` at once.
    assert steps.max() < 0.1 * before.max()
    # After the fade (25 steps) the TDC compensator is exactly zero.
    np.testing.assert_array_equal(history[5 + 25:], 0.0)


def test_switching_with_zero_fade_time_is_immediate():
    history, _ = _run_and_switch(0.0)
    assert np.all(history[4] > 0.0)
    np.testing.assert_array_equal(history[5:], 0.0)


def test_s_is_not_reset_by_a_law_switch():
    # Without anti-windup s depends on the errors only. (The arm does not move in this test,
    # so the torque of both runs saturates, at times that depend on the law; with
    # anti-windup s then also depends on when, see test_anti_windup_*.)
    _, switched = _run_and_switch(0.05, new_law='tde_tsm', anti_windup=False)
    history, same = _run_and_switch(0.05, new_law='tde_ivf', anti_windup=False)
    # Same errors, so the same s whatever the law.
    np.testing.assert_allclose(switched.s, same.s)


@pytest.mark.parametrize('law', ['tdc', 'tde_ivf', 'tde_tsm', 'tde_fuzzy'])
def test_first_torque_after_a_reactivation_is_the_seed(law):
    """The node's documented bound: re-activation jumps by |seed - last torque| only."""
    c = _controller(law=law)
    c.reset([0.0, 0.0, 0.0], tau0=[0.0, 20.0, 5.0])
    z = np.zeros(3)
    for k in range(20):   # run with errors and a moving arm, so that every state is nonzero
        c.step(np.array([1e-4 * k, -2e-4 * k, 3e-4 * k]), L, np.array([0.01, 0.02, -0.01]),
               np.array([0.1, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    assert np.abs(c.s).min() > 0.0
    seed = np.array([1.0, 18.0, 4.0])
    q0 = np.array([0.3, -0.2, 0.1])
    c.reset(q0, tau0=seed)
    # The reference restarts at rest from q0: q_d = q0, dq_d = ddq_d = 0.
    tau = c.step(q0.copy(), L, q0.copy(), z, z)
    np.testing.assert_array_equal(tau, seed)
    np.testing.assert_array_equal(c.s, 0.0)
