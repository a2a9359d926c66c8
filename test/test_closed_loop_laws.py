"""
System test: each compensated TDE law in closed loop over DDS, in lockstep, 20 s protocol.

TDE-IVF, TDE-TSM and TDE-Fuzzy add Mbar K c(s) to TDC. With the same friction and gains,
each must run stable to the end (every step answered, torques finite and inside the limits)
and must track better than plain TDC on every joint: the compensator acts on exactly the TDE
error that friction causes, which is what limits TDC here.
"""

import math

import numpy as np
import pytest

L = 0.002
COMPENSATED = ('tde_ivf', 'tde_tsm', 'tde_fuzzy')


@pytest.mark.parametrize('law', COMPENSATED)
def test_law_runs_stable_to_the_end(protocol_run, controller_params, law):
    run = protocol_run(law)
    assert run.t[-1] == pytest.approx(20.0)
    np.testing.assert_allclose(np.diff(run.t), L, atol=1e-9)
    assert np.isfinite(run.effort).all()
    assert (np.abs(run.effort) <= np.array(controller_params['effort_limits']) + 1e-12).all()
    assert np.isfinite(run.sliding_variable).all()
    assert np.abs(run.position_error[-1]).max() < math.radians(0.02)


@pytest.mark.parametrize('law', COMPENSATED)
def test_law_tracks_better_than_tdc(protocol_run, law):
    tdc = protocol_run('tdc')
    run = protocol_run(law)
    assert (run.max_error_deg() < tdc.max_error_deg()).all(), \
        (law, run.max_error_deg(), tdc.max_error_deg())
    assert (run.rms_error_deg() < tdc.rms_error_deg()).all()
    # The sliding variable is what the compensators drive to zero.
    rms_s = np.sqrt(np.mean(run.sliding_variable ** 2, axis=0))
    rms_s_tdc = np.sqrt(np.mean(tdc.sliding_variable ** 2, axis=0))
    assert (rms_s < rms_s_tdc).all()


def _tv(run):
    """Return the total variation of the commanded torque per joint, N m."""
    return np.abs(np.diff(run.effort, axis=0)).sum(axis=0)


def test_default_scenario_ranking_regression(protocol_run):
    """
    The ranking this simulator gives in the default scenario (3 kg, friction on).

    The paper's chattering finding holds: TDE-TSM's torque varies more than TDE-Fuzzy's on
    every joint. Its accuracy finding does not, with the same K for both: TDE-TSM's max
    error is smaller than TDE-Fuzzy's (README, "What the simulation reproduces"). Below
    them the tuned PID baseline and TDE-IVF (the PID better on waist and shoulder, TDE-IVF
    on the elbow), then TDC, and the computed-torque baseline, whose model has no friction,
    last by far. A change of the physics or of a law that reorders these must be looked at,
    not re-baselined.
    """
    laws = ['tde_tsm', 'tde_fuzzy', 'pid', 'tde_ivf', 'tdc', 'ctc']
    peak = {law: protocol_run(law).max_error_deg() for law in laws}
    for better, worse in [('tde_tsm', 'tde_fuzzy'), ('tde_fuzzy', 'pid'),
                          ('tde_fuzzy', 'tde_ivf'), ('pid', 'tdc'), ('tde_ivf', 'tdc'),
                          ('tdc', 'ctc')]:
        assert (peak[better] < peak[worse]).all(), (better, peak[better], worse, peak[worse])
    assert (peak['pid'][:2] < peak['tde_ivf'][:2]).all()
    assert peak['tde_ivf'][2] < peak['pid'][2]
    # measured: 1.45 / 1.98 / 2.24 times (waist / shoulder / elbow)
    assert (_tv(protocol_run('tde_tsm')) > 1.25 * _tv(protocol_run('tde_fuzzy'))).all()
    assert (_tv(protocol_run('tde_fuzzy')) > _tv(protocol_run('tdc'))).all()
