"""
Tests of the quiet hold (core/rest.py): s shaped while the reference is at rest (no ROS).

The mechanism is shown on one joint with stiction that really sticks: the paper's law keeps
a stick-slip limit cycle at rest, the quiet hold does not. The pieces (dead zone, fading,
re-anchoring) are checked on the signals alone, and that nothing changes while the
reference moves or with ``rest.quiet`` off.
"""

import math

import numpy as np
import pytest

from tde_fuzzy_controller.core.config import ControllerConfig
from tde_fuzzy_controller.core.laws import LawSetup, TdeController
from tde_fuzzy_controller.core.rest import AT2_DEADBAND, PAPER_REST, RestConfig
from tde_fuzzy_controller.core.signals import MeasuredSignals

L = 0.002
COUNT = 2.0 * math.pi / (8192 * 120)    # rad, the AT2's encoder count
KP = np.array([100.0, 100.0, 100.0])
KD = np.array([20.0, 20.0, 20.0])
BAND = np.full(3, 1.5 * COUNT)
LAWS = ('tdc', 'tde_ivf', 'tde_tsm', 'tde_fuzzy')


class StickSlipJoint:
    """
    One joint: inertia, viscous friction, Coulomb friction with stiction and a Stribeck drop.

    It sticks when its velocity crosses zero and stays stuck while |tau| <= stiction, as the
    simulator's implicit friction does; explicit Euler in 4 substeps per control period.
    Values of the simulated waist (stiction 7.5 N m, Coulomb 6 N m, Stribeck 0.01 rad/s).
    """

    def __init__(self, inertia=1.3, viscous=3.0, coulomb=6.0, stiction=7.5, stribeck=0.01):
        self.m, self.b, self.fc, self.fs, self.vs = inertia, viscous, coulomb, stiction, stribeck
        self.q = self.v = 0.0

    def advance(self, tau: float, period: float) -> None:
        h = period / 4
        for _ in range(4):
            if self.v == 0.0 and abs(tau) <= self.fs:
                continue
            direction = math.copysign(1.0, self.v if self.v else tau)
            kinetic = self.fc + (self.fs - self.fc) * math.exp(-(self.v / self.vs) ** 2)
            v = self.v + h / self.m * (tau - self.b * self.v - kinetic * direction)
            self.v = 0.0 if self.v and v * self.v < 0.0 else v
            self.q += h * self.v

    def measured(self) -> float:
        return round(self.q / COUNT) * COUNT


def _hold(law, rest, offset_counts=3.3, seconds=6.0):
    """Hold a target offset_counts away from where the joint sticks; return tau and e."""
    cfg = ControllerConfig(joints=('j',), law=law, kp=(100.0,), kd=(20.0,), m_bar=(0.789,),
                           effort_limits=(76.0,), k=(10.0,), gamma=(0.4,))
    c = TdeController(LawSetup(cfg, rest=rest))
    arm = StickSlipJoint()
    q_d, z = np.array([offset_counts * COUNT]), np.zeros(1)
    c.reset([arm.measured()], [0.0])
    taus, errors = [], []
    for _ in range(int(round(seconds / L))):
        tau = c.step(np.array([arm.measured()]), L, q_d, z, z)[0]
        arm.advance(tau, L)
        taus.append(tau)
        errors.append((q_d[0] - arm.q) / COUNT)
    return np.array(taus), np.array(errors)


def _quietness(taus):
    """Return the torque's total variation per second and half-range over the last 3 s."""
    last = taus[-int(round(3.0 / L)):]
    return np.abs(np.diff(last)).sum() / 3.0, (last.max() - last.min()) / 2.0


@pytest.mark.parametrize('law', LAWS[1:])
def test_the_papers_law_hunts_against_stiction_at_rest(law):
    tv, half = _quietness(_hold(law, PAPER_REST)[0])
    # Stick-slip: the torque swings through the stiction band (7.5 N m), again and again.
    assert half > 6.0 and tv > 40.0, (tv, half)


@pytest.mark.parametrize('law', LAWS[1:])
def test_the_quiet_hold_holds_within_two_counts_without_hunting(law):
    taus, errors = _hold(law, RestConfig(deadband=(1.5 * COUNT,)))
    tv, half = _quietness(taus)
    assert tv < 5.0 and half < 1.5, (tv, half)
    # Pulled in from 3.3 counts by the law's own compensator, then held.
    assert np.abs(errors[-int(round(3.0 / L)):]).max() <= 2.0


def test_tdc_has_no_compensator_to_shape():
    paper, _ = _hold('tdc', PAPER_REST)
    quiet, _ = _hold('tdc', RestConfig(deadband=(1.5 * COUNT,)))
    np.testing.assert_array_equal(paper, quiet)


def _signals_run(q_d, dq_d, at_rest, q=None, fade_time=0.01):
    """Feed MeasuredSignals a reference (rows), return s per step."""
    sig = MeasuredSignals(3)
    sig.reset(np.zeros(3))
    q = np.zeros_like(q_d) if q is None else q
    out = []
    for k in range(len(q_d)):
        rest = None if at_rest is None else at_rest[k]
        sig.update(q[k], L, q_d[k], dq_d[k], KP, KD, None, rest, BAND, fade_time)
        out.append(sig.s.copy())
    return np.array(out)


def test_without_a_rest_the_papers_s_bit_for_bit():
    rng = np.random.default_rng(5)
    q_d = rng.normal(0.0, 1e-4, (200, 3))
    dq_d = rng.normal(0.0, 1e-3, (200, 3))
    never = np.zeros((200, 3), dtype=bool)
    np.testing.assert_array_equal(_signals_run(q_d, dq_d, never),
                                  _signals_run(q_d, dq_d, None))


def test_within_the_band_s_fades_with_the_time_constant():
    n = 200
    q_d = np.tile([1.0 * COUNT, -1.4 * COUNT, 3.0 * COUNT], (n, 1))
    rest = np.ones((n, 3), dtype=bool)
    rest[:10] = False                      # moving first: s and the integral build up
    s = _signals_run(q_d, np.zeros((n, 3)), rest)
    ratio = s[31:, :2] / s[30:-1, :2]
    np.testing.assert_allclose(ratio, math.exp(-L / 0.01), rtol=1e-9)
    # Beyond the band e enters s whole: s tends to KD e + KP (leaky integral of e).
    fade = math.exp(-L / 0.01)
    expected = KD[2] * q_d[0, 2] + KP[2] * L * q_d[0, 2] / (1.0 - fade)
    assert s[-1, 2] == pytest.approx(expected, rel=1e-6)


def test_entry_and_exit_keep_s_continuous():
    """At the samples where the rest begins and ends, s moves by its integral step only."""
    n, enter, leave = 80, 20, 60
    e_in = np.array([1.2 * COUNT, -0.7 * COUNT, 0.4 * COUNT])   # inside the band
    q_d = np.tile(e_in, (n, 1))
    q_d[:enter] *= np.linspace(3.0, 1.0, enter)[:, None]        # approaching the target
    rest = np.zeros((n, 3), dtype=bool)
    rest[enter:leave] = True
    dq_d = np.zeros((n, 3))
    s = _signals_run(q_d, dq_d, rest)
    paper = _signals_run(q_d, dq_d, None)
    # Entry: the paper's s of that sample but for the trapezoid of the hidden error.
    np.testing.assert_allclose(s[enter], paper[enter], atol=KP[0] * L * COUNT)
    # Without re-anchoring s would jump by KD e there (0.2 1/s per count); it moves by the
    # integral step only: at most KP L |e|, 1 % of it.
    for k in (enter, leave):
        step = np.abs(s[k] - s[k - 1])
        assert (step <= KP * L * np.abs(e_in) * 1.01 + 1e-15).all(), (k, step)
    # Inside, e is hidden: s only fades, by exp(-39 L / 10 ms) = 4e-4 until the exit.
    assert (np.abs(s[leave - 1]) < 1e-3 * np.abs(s[enter])).all()


def test_each_joint_rests_on_its_own():
    c = TdeController(ControllerConfig(law='tde_fuzzy'))
    c.reset(np.zeros(3), np.zeros(3))
    z = np.zeros(3)
    c.step(z, L, z, np.array([0.1, 0.0, 0.0]), z)
    np.testing.assert_array_equal(c._signals.at_rest, [False, True, True])
    c.step(z, L, z, z, np.array([0.0, 0.0, 1.0]))
    np.testing.assert_array_equal(c._signals.at_rest, [True, True, False])


@pytest.mark.parametrize('law', LAWS)
def test_while_the_reference_moves_the_law_is_the_papers(law):
    """A sine reference (never at rest: dq_d and ddq_d are never both 0): bit-identical."""
    t = np.arange(1, 500) * L
    w = np.array([3.0, 5.0, 7.0])
    runs = []
    for rest in (None, PAPER_REST):
        c = TdeController(LawSetup(ControllerConfig(law=law), rest=rest))
        c.reset(np.zeros(3), np.zeros(3))
        q, out = np.zeros(3), []
        for tk in t:
            q_d = 0.01 * np.sin(w * tk)
            out.append(c.step(q, L, q_d, 0.01 * w * np.cos(w * tk),
                              -0.01 * w * w * np.sin(w * tk)).copy())
            q = q + 0.9 * (q_d - q)  # a lagging arm: errors in every term
        runs.append(np.array(out))
    np.testing.assert_array_equal(runs[0], runs[1])


@pytest.mark.parametrize('rest, match', [
    (RestConfig(deadband=(1e-5, 1e-5)), r'rest.deadband: expected 3'),
    (RestConfig(deadband=(1e-5, -1e-5, 1e-5)), r'rest.deadband\[1\] = -1e-05: must be >= 0'),
    (RestConfig(deadband=(1e-5, math.nan, 1e-5)), r'rest.deadband\[1\]'),
    (RestConfig(fade_time=0.0), 'rest.fade_time'),
    (RestConfig(fade_time=math.inf), 'rest.fade_time'),
])
def test_invalid_rest_configurations_are_rejected(rest, match):
    with pytest.raises(ValueError, match=match):
        LawSetup(ControllerConfig(), rest=rest)


def test_the_default_is_the_quiet_hold_for_any_number_of_joints():
    one = ControllerConfig(joints=('a',), kp=(1.0,), kd=(1.0,), m_bar=(1.0,),
                           effort_limits=(1.0,), k=(1.0,), gamma=(0.4,))
    assert LawSetup(one).rest == RestConfig(deadband=(AT2_DEADBAND,))
    assert LawSetup(ControllerConfig()).rest == RestConfig()
    # The paper's s needs no dead band per joint.
    assert LawSetup(one, rest=PAPER_REST).rest.quiet is False


def test_parameters_build_the_rest_shaping():
    from tde_fuzzy_controller.fuzzy import FisConfig
    from tde_fuzzy_controller.ros.fis_parameters import fis_parameters
    from tde_fuzzy_controller.ros.parameters import build_settings, PARAMETERS
    values = {name: spec.default for name, spec in PARAMETERS.items()}
    values.update({name: v[0] for name, v in fis_parameters(FisConfig.paper()).items()})
    assert build_settings(values).setup.rest == RestConfig()
    values.update({'rest.quiet': False, 'rest.fade_time': 0.004})
    assert build_settings(values).setup.rest == RestConfig(quiet=False, fade_time=0.004)
    for name, value in (('rest.fade_time', 0.0), ('rest.deadband', [1e-5, -1.0, 1e-5]),
                        ('rest.deadband', [1e-5]), ('rest.quiet', 1)):
        with pytest.raises(ValueError, match=name.replace('.', r'\.')):
            build_settings(dict(values, **{name: value}))
