"""
System tests: faults injected into the closed loop, in lockstep (deterministic), TDE-Fuzzy.

Simulator, controller and (where the fault is on the wire) the fault relay run as separate
processes. Each scenario runs the first target of the protocol (out to 30 deg and back,
10 s) with the fault at t = 3 s while the arm moves (or all along), and records the peak
tracking error and the recovery time:

- peak error: max over joints and steps of |q_d - q| (true position), deg;
- recovery time: the longest stretch of time, s, in which the controller was not RUNNING
  (HOLDING or FAULT) or the error was outside the band 2 x the fault-free peak (the
  fault-free run's own peak error defines what "recovered" means).

Every scenario must keep every applied torque finite and inside the limits. The figures go
to results/fault_injection.json (and the README's table).
"""

import json
import math
import os

import numpy as np
import pytest

DURATION = 10.0
ONSET = 3.0
LAW = 'tde_fuzzy'
_CONTROLLER = {'trajectory.targets_deg': [30.0]}


# The events run while the simulator is paused before its state stamped ONSET (pause_at):
# each takes effect at that step exactly, so every run is the same.

def _call_reset(loop):
    from tde_msgs.srv import ResetSimulation
    result = loop.call(ResetSimulation, '/puma_sim/reset',
                       ResetSimulation.Request(initial_positions=[0.0, 0.0, 0.0]))
    assert result.success, result.message


def _set_payload(loop):
    from rclpy.parameter import Parameter
    from rcl_interfaces.srv import SetParameters
    result = loop.call(SetParameters, '/puma_sim/set_parameters', SetParameters.Request(
        parameters=[Parameter('payload_mass', value=3.0).to_parameter_msg()]))
    assert result.results[0].successful, result.results[0].reason


def _restart_controller(loop):
    loop.kill('controller')
    loop.start('controller')


SCENARIOS = {
    'none': {},
    'drop_10_percent': {'relay': {'drop_fraction': 0.1, 'seed': 1}},
    'delay_spikes_5ms': {'relay': {'delay_spike_period': 1.0,
                                   'delay_spike_duration': 0.005}},
    'controller_restart': {'events': [(ONSET, _restart_controller)]},
    'simulator_reset': {'events': [(ONSET, _call_reset)]},
    'payload_0_to_3kg': {'sim': {'payload_mass': 0.0}, 'events': [(ONSET, _set_payload)]},
    'disturbance_pulse': {'relay': {'disturbance_start': ONSET, 'disturbance_duration': 0.1,
                                    'disturbance_torque': [20.0, 20.0, 10.0]}},
    'encoder_noise': {'relay': {'encoder_noise_std': 2e-5, 'seed': 2}},
}


@pytest.fixture(scope='module')
def fault_runs():
    """Run each scenario once per session (cached); return name -> RunResult."""
    from tde_experiments.harness import run_closed_loop
    cache = {}

    def run(name):
        if name not in cache:
            spec = SCENARIOS[name]
            cache[name] = run_closed_loop(
                LAW, DURATION, sim_params=spec.get('sim'), controller_params=_CONTROLLER,
                relay_params=spec.get('relay'), events=spec.get('events', ()),
                wall_timeout=300.0)
        return cache[name]
    return run


def _figures(run, band_deg):
    """Return (peak error, deg; longest stretch out of the band or in FAULT, s)."""
    # The ground truth of the very last step may not have arrived when the run stopped.
    have = ~np.isnan(run.true_error).any(axis=1)
    err = np.degrees(np.max(np.abs(run.true_error[have]), axis=1))
    t = run.t[have] - run.t[0]
    peak = float(np.nanmax(err))
    out = np.sort(np.concatenate([t[err > band_deg], run.fault_stamps - run.t[0],
                                  run.hold_stamps - run.t[0]]))
    if not out.size:
        return peak, 0.0
    breaks = np.flatnonzero(np.diff(out) > 0.0021)  # a step back in the band ends a stretch
    starts = np.r_[out[0], out[breaks + 1]]
    ends = np.r_[out[breaks], out[-1]]
    return peak, float((ends - starts).max() + 0.002)


def test_fault_free_run_is_the_reference(fault_runs):
    run = fault_runs('none')
    assert run.t[-1] - run.t[0] == pytest.approx(DURATION)
    assert run.fault_stamps.size == 0 and run.hold_stamps.size == 0
    peak = float(np.nanmax(np.abs(np.degrees(run.true_error))))
    assert peak < 0.05
    _record('none', peak, 0.0, 0, 0, 2.0 * peak)


@pytest.mark.parametrize('name', [n for n in SCENARIOS if n != 'none'])
def test_fault_is_survived_with_safe_torques(fault_runs, controller_params, name):
    reference = fault_runs('none')
    run = fault_runs(name)
    limits = np.array(controller_params['effort_limits'])
    assert run.t[-1] - run.t[0] >= DURATION - 1e-9
    assert np.isfinite(run.applied_effort).all()
    assert (np.abs(run.applied_effort) <= limits + 1e-9).all()
    assert np.isfinite(run.effort).all() and (np.abs(run.effort) <= limits + 1e-9).all()
    band = 2.0 * float(np.nanmax(np.abs(np.degrees(reference.true_error))))
    peak, recovery = _figures(run, band)
    print(f'{name}: peak error {peak:.4f} deg, recovery {recovery:.3f} s, '
          f'{run.hold_stamps.size} HOLDING and {run.fault_stamps.size} FAULT states')
    _record(name, peak, recovery, run.hold_stamps.size, run.fault_stamps.size, band)
    # Bounded: the arm never leaves the neighbourhood of the reference, and comes back.
    assert peak < 2.0, (name, peak)
    assert recovery < 2.0, (name, recovery)
    if name == 'simulator_reset':
        # The position jump is detected: hold, FAULT, then re-activation from the new pose.
        assert run.hold_stamps.size > 0 and run.fault_stamps.size > 0
        assert run.hold_stamps.max() < run.fault_stamps.min()
    elif name not in ('controller_restart',):
        assert run.fault_stamps.size == 0 and run.hold_stamps.size == 0, name


@pytest.mark.parametrize('name', ['drop_10_percent', 'controller_restart', 'simulator_reset',
                                  'payload_0_to_3kg'])
def test_fault_runs_are_deterministic(fault_runs, name):
    """A second run of the scenario gives the same torques and errors, to the bit."""
    from tde_experiments.harness import run_closed_loop
    first = fault_runs(name)
    spec = SCENARIOS[name]
    again = run_closed_loop(LAW, DURATION, sim_params=spec.get('sim'),
                            controller_params=_CONTROLLER, relay_params=spec.get('relay'),
                            events=spec.get('events', ()), wall_timeout=300.0)
    n = min(len(first.t), len(again.t))  # the last step or two may be cut at the end
    assert n >= 0.9 * DURATION * 500  # RUNNING steps (a restart or a FAULT has fewer)
    np.testing.assert_array_equal(again.t[:n], first.t[:n])
    np.testing.assert_array_equal(again.effort[:n], first.effort[:n])
    np.testing.assert_array_equal(again.true_error[:n - 2], first.true_error[:n - 2])
    np.testing.assert_array_equal(again.fault_stamps, first.fault_stamps)
    np.testing.assert_array_equal(again.hold_stamps, first.hold_stamps)
    m = min(len(first.applied_effort), len(again.applied_effort))
    np.testing.assert_array_equal(again.applied_effort[:m], first.applied_effort[:m])


def _record(name, peak, recovery, holds, faults, band):
    path = os.path.join('results', 'fault_injection.json')
    os.makedirs('results', exist_ok=True)
    data = {}
    if os.path.exists(path):
        with open(path) as f:
            data = json.load(f)
    data[name] = {'peak_error_deg': peak, 'recovery_time_s': recovery,
                  'holding_states': int(holds), 'fault_states': int(faults),
                  'band_deg': band,
                  'law': LAW, 'duration_s': DURATION, 'onset_s': ONSET}
    with open(path, 'w') as f:
        json.dump(data, f, indent=2, sort_keys=True)
    assert math.isfinite(peak)


def test_events_need_lockstep():
    from tde_experiments.harness import run_closed_loop
    with pytest.raises(ValueError, match='lockstep'):
        run_closed_loop(LAW, 1.0, sim_params={'mode': 'realtime'},
                        events=[(0.5, _restart_controller)])
