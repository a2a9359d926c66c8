"""
System tests: faults injected into the closed loop, in lockstep (deterministic), TDE-Fuzzy.

The scenarios and their figures (peak error, recovery time) are
``tde_experiments.faults.scenarios``: simulator, controller and (where the fault is on the
wire) the fault relay as separate processes, the fault at t = 3 s while the arm moves (or
all along). Every scenario must keep every applied torque finite and inside the limits,
and give the README's Faults table (``make faults-report`` writes it to
results/fault_injection.json) within the bands below.
"""

import numpy as np
import pytest

from tde_experiments.faults.scenarios import (DURATION, figures, LAW, reference_band,
                                              run_scenario, SCENARIOS)

#: The README's Faults table: peak error [deg], recovery [s] (None: no fault), HOLDING and
#: FAULT states. Lockstep makes every run the same to the digit here (the determinism tests
#: below check four scenarios bit for bit), so a band only has to absorb what may differ on
#: another machine (numpy or PyBullet build, CPU: the last bits of the physics). +-30 % is
#: far inside what a broken restart or supervision gives (the restart with a phantom
#: acceleration: 15-30 deg against 0.387) yet catches a change that makes a peak or a
#: recovery a third worse. Recoveries are whole 2 ms steps, so their band is at least +-2
#: periods (4 ms; 30 % of the 4 ms figures is less than one step). The state counts are
#: counts: exact.
TABLE = {
    'none': (0.0071, None, 0, 0),
    'drop_10_percent': (0.0309, 0.042, 0, 0),
    'delay_spikes_5ms': (0.0087, 0.000, 0, 0),
    'controller_restart': (0.387, 0.62, 0, 0),
    'simulator_reset': (0.145, 0.47, 5, 3),
    'payload_0_to_3kg': (0.0145, 0.004, 0, 0),
    'disturbance_pulse': (0.0316, 0.066, 0, 0),
    'encoder_noise': (0.0180, 0.004, 0, 0),
}
RELATIVE_BAND = 0.30
RECOVERY_FLOOR_S = 0.004


def _within(value, expected, floor=0.0):
    half = max(RELATIVE_BAND * expected, floor)
    return expected - half <= value <= expected + half


@pytest.fixture(scope='module')
def fault_runs():
    """Run each scenario once per session (cached); return name -> RunResult."""
    cache = {}

    def run(name):
        if name not in cache:
            cache[name] = run_scenario(name)
        return cache[name]
    return run


def _check_figures(name, run, band):
    peak, recovery = figures(run, band)
    holds, faults = run.hold_stamps.size, run.fault_stamps.size
    print(f'{name}: peak error {peak:.4f} deg, recovery {recovery:.3f} s, '
          f'{holds} HOLDING and {faults} FAULT states')
    want_peak, want_recovery, want_holds, want_faults = TABLE[name]
    assert _within(peak, want_peak), (name, 'peak', peak, want_peak)
    if want_recovery is not None:
        assert _within(recovery, want_recovery, RECOVERY_FLOOR_S), \
            (name, 'recovery', recovery, want_recovery)
    assert (holds, faults) == (want_holds, want_faults), name


def test_fault_free_run_is_the_reference(fault_runs):
    run = fault_runs('none')
    assert run.t[-1] - run.t[0] == pytest.approx(DURATION)
    _check_figures('none', run, reference_band(run))


@pytest.mark.parametrize('name', [n for n in SCENARIOS if n != 'none'])
def test_fault_is_survived_with_safe_torques(fault_runs, controller_params, name):
    run = fault_runs(name)
    limits = np.array(controller_params['effort_limits'])
    assert run.t[-1] - run.t[0] >= DURATION - 1e-9
    assert np.isfinite(run.applied_effort).all()
    assert (np.abs(run.applied_effort) <= limits + 1e-9).all()
    assert np.isfinite(run.effort).all() and (np.abs(run.effort) <= limits + 1e-9).all()
    _check_figures(name, run, reference_band(fault_runs('none')))
    if name == 'simulator_reset':
        # The position jump is detected: hold, FAULT, then re-activation from the new pose.
        assert run.hold_stamps.max() < run.fault_stamps.min()


@pytest.mark.parametrize('name', ['drop_10_percent', 'controller_restart', 'simulator_reset',
                                  'payload_0_to_3kg'])
def test_fault_runs_are_deterministic(fault_runs, name):
    """A second run of the scenario gives the same torques and errors, to the bit."""
    first = fault_runs(name)
    again = run_scenario(name)
    n = min(len(first.t), len(again.t))  # the last step or two may be cut at the end
    assert n >= 0.9 * DURATION * 500  # RUNNING steps (a restart or a FAULT has fewer)
    np.testing.assert_array_equal(again.t[:n], first.t[:n])
    np.testing.assert_array_equal(again.effort[:n], first.effort[:n])
    np.testing.assert_array_equal(again.true_error[:n - 2], first.true_error[:n - 2])
    np.testing.assert_array_equal(again.fault_stamps, first.fault_stamps)
    np.testing.assert_array_equal(again.hold_stamps, first.hold_stamps)
    m = min(len(first.applied_effort), len(again.applied_effort))
    np.testing.assert_array_equal(again.applied_effort[:m], first.applied_effort[:m])


def test_events_need_lockstep():
    from tde_experiments.harness import run_closed_loop
    restart = SCENARIOS['controller_restart']['events'][0][1]
    with pytest.raises(ValueError, match='lockstep'):
        run_closed_loop(LAW, 1.0, sim_params={'mode': 'realtime'}, events=[(0.5, restart)])
