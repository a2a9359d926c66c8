"""
Time in integer ns (no ROS): a run stamped from 1.8e9 s computes the torques of one from 0.

The same closed loop (stamped_run.py: an arm, and stamps with non-round nanoseconds, jitter,
a late sample, a lost one, a decimated one and a repeat) runs through Supervisor.check, the
paper_protocol reference and a controller twice, stamped from 0 and from an epoch-sized
wall-clock time. Float seconds would round those stamps differently at the two epochs; the
last test shows it: the float arithmetic the node used to do gives other intervals and other
torques there, so the comparison of the first test can fail.
"""

import numpy as np
import pytest
from stamped_run import Arm, EPOCH, FAST, SEED, stamps

from tde_fuzzy_controller.core.baselines import PidConfig, PidEffortController
from tde_fuzzy_controller.core.config import ControllerConfig
from tde_fuzzy_controller.core.laws import TdeController
from tde_fuzzy_controller.core.stamps import NS, seconds
from tde_fuzzy_controller.core.supervisor import Supervisor, SupervisorConfig, Verdict
from tde_fuzzy_controller.core.trajectory import ProfileConfig, QuinticProfile

JOINTS = ('waist', 'shoulder', 'elbow')
PERIOD = 0.002
#: A short protocol, so that the reference moves within the 0.2 s of samples.
PROFILE = ProfileConfig(targets_deg=(1.0, 0.5), move_duration=0.1)


def _controller(law: str):
    if law == 'pid':
        return PidEffortController(PidConfig())
    return TdeController(ControllerConfig(law=law))


def _closed_loop(offset_ns: int, step):
    """
    Close the loop over the arm at the stamps ``offset_ns`` + :func:`stamped_run.stamps`.

    ``step(k, t_ns, positions)`` answers sample ``k`` with a torque, or None (the last one
    stays applied); returns the torque applied after each sample.
    """
    arm = Arm()
    applied, previous = [], 0
    for k, rel in enumerate(stamps()):
        arm.advance(rel - previous)
        previous = rel
        tau = step(k, offset_ns + rel, arm.measured())
        if tau is not None:
            arm.tau = np.array(tau)
        applied.append(arm.tau.tolist())
    return applied


def _run(law: str, offset_ns: int):
    """Feed the samples stamped ``offset_ns`` + :func:`stamped_run.stamps` as the node does."""
    sup = Supervisor(JOINTS)
    core = _controller(law)
    ref = [None]
    q_d, dq_d, ddq_d = np.zeros(3), np.zeros(3), np.zeros(3)
    verdicts, intervals = [], []

    def step(k, t, position):
        verdict = sup.check(list(JOINTS), position, [], [], t, 100.0 + k * PERIOD,
                            SupervisorConfig(), PERIOD)
        verdicts.append(verdict)
        if verdict not in (Verdict.STEP, Verdict.ACTIVATE):
            return None
        if verdict == Verdict.ACTIVATE:
            core.reset(sup.q, SEED, None, PERIOD)
            ref[0] = QuinticProfile(PROFILE, sup.q, t)
        ref[0].sample_ns(t, q_d, dq_d, ddq_d)
        intervals.append(sup.dt)
        return core.step(sup.q, sup.dt, q_d, dq_d, ddq_d).tolist()
    torques = _closed_loop(offset_ns, step)
    return verdicts, intervals, torques


def _float_seconds(stamp_ns: int) -> float:
    """Return a stamp in float seconds as the node computed it before: sec + 1e-9 nanosec."""
    sec, nanosec = divmod(stamp_ns, NS)
    return sec + 1e-9 * nanosec


def _run_in_float_seconds(law: str, offset_ns: int, verdicts):
    """Run the same again, intervals and reference times from float-second stamps."""
    core = _controller(law)
    q_d, dq_d, ddq_d = np.zeros(3), np.zeros(3), np.zeros(3)
    intervals = []
    state = {}

    def step(k, t_ns, position):
        if verdicts[k] not in (Verdict.STEP, Verdict.ACTIVATE):
            return None
        t, q = _float_seconds(t_ns), np.array(position)
        if verdicts[k] == Verdict.ACTIVATE:
            core.reset(q, SEED, None, PERIOD)
            state.update(t0=t, ref=QuinticProfile(PROFILE, q))
            dt = PERIOD
        else:
            dt = t - state['t_valid']
        state['t_valid'] = t
        state['ref'].sample(t - state['t0'], q_d, dq_d, ddq_d)
        intervals.append(dt)
        return core.step(q, dt, q_d, dq_d, ddq_d).tolist()
    torques = _closed_loop(offset_ns, step)
    return intervals, torques


@pytest.mark.parametrize('law', ['tde_fuzzy', 'tdc', 'pid'])
def test_epoch_sized_stamps_give_bit_identical_torques(law):
    verdicts, intervals, torques = _run(law, 0)
    assert verdicts.count(Verdict.ACTIVATE) == 1 and verdicts.count(Verdict.REPEAT) == 1
    assert verdicts.count(Verdict.SKIP) == 1 and verdicts.count(Verdict.STEP) == 98
    assert max(intervals) == seconds(4_000_321)                    # the lost sample
    assert np.ptp(np.array(torques), axis=0).min() > 1.0           # the torques do move
    assert (np.abs(torques) < [76.0, 76.0, 38.0]).all()            # and never saturate
    assert _run(law, EPOCH) == (verdicts, intervals, torques)      # bit for bit


def test_every_interval_is_the_integer_difference_converted_once():
    _, intervals, _ = _run('tdc', EPOCH)
    every = stamps()
    valid = sorted(set(every) - {every[FAST]})    # the decimated sample is not a valid one
    assert intervals == [PERIOD] + [seconds(b - a) for a, b in zip(valid, valid[1:])]


@pytest.mark.parametrize('law', ['tde_fuzzy', 'pid'])
def test_float_seconds_would_make_the_torques_depend_on_the_epoch(law):
    """Why the test above can fail: the old float arithmetic differs between the epochs."""
    verdicts, intervals, torques = _run(law, 0)
    near = _run_in_float_seconds(law, 0, verdicts)
    far = _run_in_float_seconds(law, EPOCH, verdicts)
    # Near 0 a float second is fine-grained: the intervals agree with the integer ones.
    np.testing.assert_allclose(near[0], intervals, rtol=1e-12)
    # At 1.8e9 s it resolves 2.4e-7 s: intervals off by up to 1e-4 relative, and eq. (18)
    # divides by dt^2.
    assert far[0] != near[0]
    assert np.max(np.abs(np.array(far[0]) - intervals)) > 1e-8
    assert far[1] != near[1]
    assert np.max(np.abs(np.array(far[1]) - np.array(near[1]))) > 1e-6


def test_supervision_decides_the_same_at_any_epoch():
    """Holds, an outage, decimation and recovery in FAULT: the same verdicts and reasons."""
    z, nan = [0.0, 0.0, 0.0], float('nan')
    samples = [(0, z), (2_000_003, z), (4_000_011, [0.0, nan, 0.0]), (6_000_013, [0.5, 0, 0]),
               (8_000_017, [0.001, 0.0, 0.0]), (500_000_019, z), (501_000_023, z),
               (502_000_029, z), (504_000_031, z)]

    def decide(offset_ns):
        sup = Supervisor(JOINTS)
        return [(sup.check(list(JOINTS), q, [], [], offset_ns + rel, 1.0 + k * PERIOD,
                           SupervisorConfig(), PERIOD), sup.reason, sup.dt, sup.since_valid)
                for k, (rel, q) in enumerate(samples)]
    near = decide(0)
    assert [v for v, *_ in near] == [Verdict.ACTIVATE, Verdict.STEP, Verdict.HOLD,
                                     Verdict.HOLD, Verdict.STEP, Verdict.SAFE, Verdict.SKIP,
                                     Verdict.SAFE, Verdict.ACTIVATE]
    assert 'waist moved 0.5 rad in 0.004 s' in near[3][1]
    assert near[4][2] == seconds(6_000_014) and near[5][3] == seconds(492_000_002)
    assert decide(EPOCH) == near
