"""Node tests of tde_fuzzy_controller with rclpy in-process (no other process)."""

import time

import fake_arm
from node_harness import JOINTS, send_trajectory, trajectory, trajectory_publisher
import numpy as np
import pytest
from rclpy.parameter import Parameter

from tde_fuzzy_controller.ros.controller_node import TdeFuzzyControllerNode
from tde_msgs.msg import ControllerState
from tde_ros_utils.testing import RosTestHarness

# Tier (README, Tests): needs ROS, nodes in-process over DDS.
pytestmark = pytest.mark.node


def test_first_state_is_answered_with_the_seeded_holding_torque(harness):
    node, send, commands, states = harness[:4]
    assert send(0.0, [0.0, 0.0, 0.0], effort=[0.0, 20.0, 5.0])
    np.testing.assert_allclose(commands[-1], [0.0, 20.0, 5.0])
    assert states[-1].status == ControllerState.STATUS_RUNNING


def test_the_state_carries_the_steps_signals_and_torque_parts(harness):
    node, send, commands, states = harness[:4]
    assert send(0.0, [0.0, 0.0, 0.0], effort=[0.0, 20.0, 5.0])
    for k, x in enumerate((0.001, 0.003, 0.004), start=1):
        assert send(0.002 * k, [x, -x, 0.5 * x])
        st, core = states[-1], node._core                   # noqa: SLF001
        expected = {'position_desired': node._q_d, 'velocity_desired': node._dq_d,  # noqa
                    'acceleration_desired': node._ddq_d, 'position_measured': [x, -x, 0.5 * x],
                    'position_error': core.e, 'velocity_error': core.de,
                    'sliding_variable': core.s, 'tde_estimate': core.tde,
                    'injection': core.injection, 'compensator': core.compensator,
                    'effort_unsaturated': core.effort_unsaturated, 'effort': commands[-1]}
        for name, values in expected.items():
            np.testing.assert_array_equal(getattr(st, name), values, err_msg=name)
        assert list(st.saturated) == core.saturated.tolist()
    # Each step's own values, not the last ones written into a shared buffer.
    assert list(states[-1].position_measured) != list(states[-2].position_measured)


def test_reordered_names_are_mapped_by_name(harness):
    node, send, commands, _ = harness[:4]
    assert send(0.0, [0.0, 0.0, 0.0], effort=[1.0, 2.0, 3.0])
    # Elbow first: the output is still in the controller's joint order.
    assert send(0.002, [0.003, 0.001, 0.002], names=['elbow', 'waist', 'shoulder'],
                effort=[3.0, 1.0, 2.0])
    np.testing.assert_allclose(node._q, [0.001, 0.002, 0.003])
    assert harness.states[-1].status == ControllerState.STATUS_RUNNING


@pytest.mark.parametrize('names, positions', [
    (['waist', 'shoulder'], [0.0, 0.0]),
    (JOINTS, [0.0, float('nan'), 0.0]),
    (JOINTS, [0.0, 0.0]),
], ids=['missing-joint', 'nan-position', 'short-positions'])
def test_bad_states_are_rejected_and_nothing_is_published(harness, names, positions):
    node, send, commands, _ = harness[:4]
    assert not send(0.0, positions, names=names)
    assert node.rejected == 1
    assert commands == []


def test_duplicate_stamp_is_answered_again_but_not_processed_twice(harness):
    import time
    from tde_fuzzy_controller.ros.controller_node import REPEAT_GUARD
    node, send, commands, _ = harness[:4]
    assert send(0.0, [0.0, 0.0, 0.0])
    # A copy right after the answer is a queued duplicate: answering it would step a
    # lockstep simulator twice. Not answered.
    assert not send(0.0, [0.0, 0.0, 0.0], timeout=0.1)
    # A re-send after a silence (the simulator's reaction to a lost answer) is answered.
    time.sleep(REPEAT_GUARD)
    assert send(0.0, [0.0, 0.0, 0.0])
    assert node.steps == 1
    assert len(commands) == 2 and commands[0] == commands[1]


def test_faster_stream_is_decimated(harness):
    node, send, commands, _ = harness[:4]
    send(0.0, [0.0, 0.0, 0.0])
    send(0.001, [0.0, 0.0, 0.0])      # 1 kHz sample: skipped
    send(0.002, [0.0, 0.0, 0.0])
    assert node.steps == 2


@pytest.mark.parametrize('param, match', [
    (Parameter('kp', value=[1.0, 2.0]), 'kp: expected 3'),
    (Parameter('m_bar', value=[0.7, -1.0, 0.3]), r'm_bar\[1\]'),
    (Parameter('law', value='lqr'), 'unknown law'),
    (Parameter('effort_limits', value=[1.0, float('nan'), 1.0]), 'finite'),
    (Parameter('control_rate', value=0.0), 'control_rate'),
    (Parameter('initial_effort', value='gravity'), 'initial_effort'),
    (Parameter('hold_steps', value=-1), 'hold_steps'),
    (Parameter('recovery_samples', value=0), 'recovery_samples'),
    (Parameter('state_timeout', value=0.0), 'state_timeout'),
    (Parameter('max_joint_velocity', value=[6.0, -1.0, 6.0]), r'max_joint_velocity\[1\]'),
    (Parameter('fault_effort', value='brake'), 'fault_effort'),
    (Parameter('position_tolerance', value=float('nan')), 'position_tolerance'),
], ids=['kp-length', 'mbar-negative', 'law', 'limits-nan', 'rate', 'initial-effort', 'hold',
        'recovery', 'timeout', 'vmax', 'fault-effort', 'tolerance'])
def test_invalid_parameters_are_rejected_with_a_reason(harness, param, match):
    import re
    node = harness.node
    before = node._settings
    result = node.set_parameters([param])[0]
    assert not result.successful
    assert re.search(match, result.reason), result.reason
    assert node._settings is before


def test_valid_parameter_change_reaches_the_core(harness):
    node = harness.node
    assert node.set_parameters([Parameter('kp', value=[50.0, 60.0, 70.0])])[0].successful
    assert node._settings.config.kp == (50.0, 60.0, 70.0)
    assert list(node.get_parameter('kp').value) == [50.0, 60.0, 70.0]


def test_joints_parameter_is_read_only(harness):
    node = harness.node
    result = node.set_parameters([Parameter('joints', value=['a', 'b', 'c'])])[0]
    assert not result.successful


@pytest.mark.parametrize('params, match', [
    ([Parameter('fis.input.Zero', value=[0.1, 0.0, -0.1])], r'fis\.input\.Zero'),
    ([Parameter('fis.input.Zero', value=[0.0, 0.1])], r'fis\.input\.Zero'),
    ([Parameter('fis.rules', value=['Zero:Zero', 'NB:Nope'])], 'Nope'),
    ([Parameter('fis.rules', value=['Zero:Zero', 'NB:PB', 'NM:NM', 'NS:NS', 'PB:NB',
                                    'PM:PM', 'PS:PS'])], r'x \*? ?fuzzy|x·fuzzy|fuzzy\(x\)'),
    ([Parameter('fis.defuzzifier', value='bisector')], 'bisector'),
    ([Parameter('fis.input_scale', value=0.0)], 'input_scale'),
    ([Parameter('gamma', value=[0.4, 1.5, 0.4])], r'gamma\[1\]'),
    ([Parameter('k', value=[10.0, -1.0, 20.0])], r'k\[1\]'),
    ([Parameter('law_switch_time', value=-1.0)], 'law_switch_time'),
], ids=['unordered-set', 'short-set', 'unknown-set', 'unstable', 'defuzzifier', 'scale',
        'gamma', 'k', 'switch-time'])
def test_invalid_fis_and_law_parameters_are_rejected(harness, params, match):
    import re
    node = harness.node
    before = node._settings
    result = node.set_parameters_atomically(params)
    assert not result.successful
    assert re.search(match, result.reason), result.reason
    assert node._settings is before


def test_unstable_fis_is_accepted_when_allowed(harness):
    node = harness.node
    rules = ['Zero:Zero', 'NB:PB', 'NM:NM', 'NS:NS', 'PB:NB', 'PM:PM', 'PS:PS']
    result = node.set_parameters_atomically([Parameter('fis.rules', value=rules),
                                             Parameter('fis.allow_unstable', value=True)])
    assert result.successful, result.reason


def test_fis_set_change_and_law_switch_reach_the_core(harness):
    node, send, commands, _ = harness[:4]
    assert node.set_parameters_atomically([
        Parameter('law', value='tde_fuzzy'),
        Parameter('fis.input.Zero', value=[-0.2, 0.0, 0.2])]).successful
    assert dict(node._settings.config.fis.input_sets)['Zero'] == (-0.2, 0.0, 0.2)
    assert send(0.0, [0.0, 0.0, 0.0], effort=[0.0, 0.0, 0.0])
    assert node._core.setup is node._settings.setup   # picked up by the next step
    assert node._core.config.law == 'tde_fuzzy'


def test_fis_file_parameter_loads_a_matlab_file(harness, tmp_path):
    from dataclasses import replace
    from tde_fuzzy_controller.fuzzy import FisConfig
    from tde_fuzzy_controller.fuzzy import write_fis
    node = harness.node
    paper = FisConfig.paper()
    sets = tuple((n, (-0.05, 0.0, 0.05) if n == 'Zero' else p) for n, p in paper.input_sets)
    path = tmp_path / 'narrow_zero.fis'
    write_fis(replace(paper, input_sets=sets), path)
    result = node.set_parameters([Parameter('fis.file', value=str(path))])[0]
    assert result.successful, result.reason
    assert dict(node._settings.config.fis.input_sets)['Zero'] == (-0.05, 0.0, 0.05)
    # The parameters are updated to show the loaded file (shortly after the call).
    assert harness.spin_until(
        lambda: list(node.get_parameter('fis.input.Zero').value) == [-0.05, 0.0, 0.05])


def test_fis_file_with_other_set_names_is_rejected(harness, tmp_path):
    from dataclasses import replace
    from tde_fuzzy_controller.fuzzy import FisConfig
    from tde_fuzzy_controller.fuzzy import write_fis
    paper = FisConfig.paper()
    renamed = replace(paper, input_sets=tuple(
        ('Z' if n == 'Zero' else n, p) for n, p in paper.input_sets),
        rules=tuple(('Z' if a == 'Zero' else a, b) for a, b in paper.rules))
    path = tmp_path / 'renamed.fis'
    write_fis(renamed, path)
    result = harness.node.set_parameters([Parameter('fis.file', value=str(path))])[0]
    assert not result.successful
    assert 'set names are fixed' in result.reason
    missing = harness.node.set_parameters(
        [Parameter('fis.file', value=str(tmp_path / 'missing.fis'))])[0]
    assert not missing.successful


def test_parameter_changes_over_the_parameter_services(harness):
    """The same validation through ROS, as `ros2 param set` does it."""
    from rclpy.parameter_client import AsyncParameterClient
    node, peer, spin_until = harness.node, harness.peer, harness.spin_until
    client = AsyncParameterClient(peer, 'tde_fuzzy_controller')
    assert client.wait_for_services(timeout_sec=5.0)
    future = client.set_parameters([Parameter('kd', value=[25.0, 25.0, 25.0]),
                                    Parameter('m_bar', value=[0.7, 0.0, 0.3])])
    assert spin_until(future.done)
    ok, bad = future.result().results
    assert ok.successful
    assert not bad.successful and 'm_bar[1]' in bad.reason
    assert node._settings.config.kd == (25.0, 25.0, 25.0)
    assert node._settings.config.m_bar == (0.789, 0.713, 0.357)
    future = client.get_parameters(['kd', 'law'])
    assert spin_until(future.done)
    values = future.result().values
    assert list(values[0].double_array_value) == [25.0, 25.0, 25.0]
    assert values[1].string_value == 'tdc'


@pytest.mark.parametrize('law', ['pid', 'ctc'])
def test_baselines_run_through_the_same_node(harness, law):
    from tde_fuzzy_controller.core.baselines import ComputedTorqueController, PidEffortController
    node, send, commands, states = harness[:4]
    assert send(0.0, [0.0, 0.0, 0.0], effort=[0.0, 20.0, 5.0])
    # ctc is handed its arm model by name: here a closed-form one (fake_arm.py).
    assert node.set_parameters_atomically([Parameter('ctc.model', value=fake_arm.FACTORY),
                                           Parameter('law', value=law)]).successful
    assert send(0.002, [0.0, 0.0, 0.0], effort=commands[-1])
    expected = PidEffortController if law == 'pid' else ComputedTorqueController
    assert isinstance(node._core, expected)
    assert states[-1].law == law
    assert np.isfinite(commands[-1]).all()
    # And back to the model-free controller.
    assert node.set_parameters([Parameter('law', value='tdc')])[0].successful
    assert send(0.004, [0.0, 0.0, 0.0], effort=commands[-1])
    assert node._core is node._tde


def test_invalid_baseline_gain_is_rejected(harness):
    node = harness.node
    result = node.set_parameters_atomically([Parameter('law', value='pid'),
                                             Parameter('pid.p', value=[1.0, -1.0, 1.0])])
    assert not result.successful
    assert 'pid.p[1]' in result.reason, result.reason


# -- input supervision (issue 6): hold, FAULT, recovery, watchdog, reset ------------------------

NAN = float('nan')
HOLDING = [0.0, 20.0, 5.0]


def _run(send, n, t0=0.0, effort=HOLDING, q=(0.0, 0.0, 0.0)):
    """Send ``n`` valid samples from ``t0`` on; return the stamp of the next."""
    for k in range(n):
        assert send(t0 + 0.002 * k, q, effort=effort)
    return t0 + 0.002 * n


def test_invalid_samples_hold_then_fault_then_recover_seeded(harness):
    node, send, commands, states = harness[:4]
    t = _run(send, 3)
    valid = commands[-1]
    # hold_steps = 5: five invalid samples are answered with the last valid torque ...
    for k in range(5):
        assert send(t, [0.0, NAN, 0.0])
        t += 0.002
        assert commands[-1] == valid
        assert states[-1].status == ControllerState.STATUS_HOLDING
        assert states[-1].status_reason.startswith(f'holding the last valid torque ({k + 1}/5)')
    # ... the sixth enters FAULT: zero torque, the reason in the state.
    assert send(t, [0.0, NAN, 0.0])
    t += 0.002
    assert commands[-1] == [0.0, 0.0, 0.0]
    assert states[-1].status == ControllerState.STATUS_FAULT
    assert 'non-finite position of shoulder' in states[-1].status_reason
    # Three consistent samples end it; the third re-activates, seeded with the reported
    # effort: the first torque after re-activation is the seed exactly.
    assert send(t, [0.0, 0.0, 0.0], effort=[0.0, 18.0, 4.0])
    assert send(t + 0.002, [0.0, 0.0, 0.0], effort=[0.0, 18.0, 4.0])
    assert states[-1].status == ControllerState.STATUS_FAULT
    assert commands[-1] == [0.0, 0.0, 0.0]
    assert send(t + 0.004, [0.0, 0.0, 0.0], effort=[0.0, 18.0, 4.0])
    assert states[-1].status == ControllerState.STATUS_RUNNING
    np.testing.assert_allclose(commands[-1], [0.0, 18.0, 4.0], rtol=0, atol=1e-12)
    assert node.activations == 2
    assert node.rejected == 6


@pytest.mark.parametrize('kwargs', [
    {'positions': [0.5, 0.0, 0.0]},
    {'positions': [0.0, 0.0, float('inf')]},
    {'positions': [0.0, 0.0, 0.0], 'velocity': [0.0]},
    {'positions': [0.0, 0.0, 0.0], 'effort': [1.0, 2.0]},
    {'positions': [0.0, 0.0, 0.0, 0.0], 'names': JOINTS + ['waist']},
    {'positions': [0.0, 0.0], 'names': ['waist', 'elbow']},
    {'positions': [0.0, 0.0, 0.0], 't': -0.003},
], ids=['jump', 'inf', 'velocity-length', 'effort-length', 'duplicate', 'missing',
        'backwards'])
def test_each_kind_of_invalid_sample_is_answered_with_the_held_torque(harness, kwargs):
    node, send, commands, states = harness[:4]
    t = _run(send, 2)
    valid = commands[-1]
    kwargs = dict(kwargs)
    t_bad = t + kwargs.pop('t', 0.0)
    assert send(t_bad, kwargs.pop('positions'), **kwargs)
    assert commands[-1] == valid
    assert states[-1].status == ControllerState.STATUS_HOLDING
    assert 'holding the last valid torque (1/5)' in states[-1].status_reason
    assert node.rejected == 1


def test_extra_joint_names_are_ignored(harness):
    node, send, _, states = harness[:4]
    assert send(0.0, [0.0, 0.0, 0.0, NAN], names=JOINTS + ['gripper'])
    assert states[-1].status == ControllerState.STATUS_RUNNING
    assert node.rejected == 0


@pytest.mark.parametrize('harness', [{'fault_effort': 'hold', 'hold_steps': 0}],
                         indirect=True)
def test_fault_effort_hold_keeps_the_last_valid_torque(harness):
    node, send, commands, states = harness[:4]
    t = _run(send, 2)
    valid = commands[-1]
    assert send(t, [0.0, NAN, 0.0])     # hold_steps 0: FAULT at once
    assert states[-1].status == ControllerState.STATUS_FAULT
    assert 'last valid torque held' in states[-1].status_reason
    assert commands[-1] == valid
    # Re-activation without a reported effort: seeded with the last published torque, so
    # the command does not jump at all.
    for k in range(3):
        assert send(t + 0.002 * (k + 1), [0.0, 0.0, 0.0])
    assert states[-1].status == ControllerState.STATUS_RUNNING
    np.testing.assert_allclose(commands[-1], valid, rtol=0, atol=1e-12)


def test_reactivation_without_effort_starts_from_the_last_published_torque(harness):
    node, send, commands, states = harness[:4]
    t = _run(send, 2)
    for k in range(6):
        assert send(t + 0.002 * k, [0.0, NAN, 0.0])
    last = commands[-1]
    assert last == [0.0, 0.0, 0.0]
    t += 0.012
    for k in range(3):
        assert send(t + 0.002 * k, [0.001, 0.0, 0.0])
    assert states[-1].status == ControllerState.STATUS_RUNNING
    # The documented bound: the jump is |seed - last published| = 0 here.
    np.testing.assert_allclose(commands[-1], last, rtol=0, atol=1e-12)
    # The reference restarted at rest from the current position.
    np.testing.assert_allclose(states[-1].position_desired, [0.001, 0.0, 0.0])


@pytest.mark.parametrize('harness', [{'state_timeout': 0.05}], indirect=True)
def test_watchdog_publishes_the_safe_torque_at_a_modest_rate_then_recovers(harness):
    node, send, commands, states, _, spin_until = harness
    t = _run(send, 2)
    before = len(commands)
    start = time.monotonic()
    spin_until(lambda: False, timeout=0.3)
    elapsed = time.monotonic() - start
    timer = commands[before:]
    assert len(timer) >= 10, len(timer)                    # it does publish meanwhile ...
    assert len(timer) <= elapsed / 0.01 + 2, len(timer)    # ... at 100 Hz at most
    assert all(c == [0.0, 0.0, 0.0] for c in timer)
    assert states[-1].status == ControllerState.STATUS_FAULT
    assert 'no joint_states for' in states[-1].status_reason
    # Fresh data: recovery after three consistent samples, then running again. (A long
    # timeout from here on, so that a slow test machine cannot restart the recovery.)
    assert node.set_parameters([Parameter('state_timeout', value=5.0)])[0].successful
    t += 1.0
    for k in range(3):
        assert send(t + 0.002 * k, [0.0, 0.0, 0.0], effort=HOLDING)
    assert states[-1].status == ControllerState.STATUS_RUNNING
    np.testing.assert_allclose(commands[-1], HOLDING, rtol=0, atol=1e-12)


def test_watchdog_is_quiet_before_the_first_state(harness):
    node, _, commands, states, _, spin_until = harness
    assert node.set_parameters([Parameter('state_timeout', value=0.02)])[0].successful
    spin_until(lambda: False, timeout=0.2)
    assert commands == []


def _call_reset(harness):
    from std_srvs.srv import Trigger
    client = harness.peer.create_client(Trigger, '/tde_fuzzy_controller/reset')
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(Trigger.Request())
    assert harness.spin_until(future.done)
    return future.result()


@pytest.mark.parametrize('harness', [{'auto_recover': False}], indirect=True)
def test_without_auto_recover_the_reset_service_rearms(harness):
    node, send, commands, states = harness[:4]
    t = _run(send, 2)
    for k in range(6):
        assert send(t + 0.002 * k, [0.0, NAN, 0.0])
    t += 0.012
    for k in range(10):
        assert send(t + 0.002 * k, [0.0, 0.0, 0.0], effort=HOLDING)
    assert states[-1].status == ControllerState.STATUS_FAULT
    assert 'call ~/reset' in states[-1].status_reason
    response = _call_reset(harness)
    assert response.success
    assert 'cleared' in response.message
    assert send(t + 0.020, [0.0, 0.0, 0.0], effort=HOLDING)
    assert states[-1].status == ControllerState.STATUS_RUNNING
    assert node.activations == 2


def test_reset_service_while_running_reactivates_at_the_next_sample(harness):
    node, send, commands, states = harness[:4]
    t = _run(send, 3)
    response = _call_reset(harness)
    assert response.success and 'running' in response.message
    assert send(t, [0.002, 0.0, 0.0], effort=[0.0, 19.0, 5.0])
    assert node.activations == 2
    assert node._trajectory.start_ns == round(t * 1e9)   # the reference restarted here
    np.testing.assert_allclose(commands[-1], [0.0, 19.0, 5.0], rtol=0, atol=1e-12)


def test_a_non_finite_torque_of_the_law_is_never_published(harness, monkeypatch):
    node, send, commands, states = harness[:4]
    t = _run(send, 2)
    monkeypatch.setattr(node._tde, 'step', lambda *a: np.array([NAN, 1.0, 1.0]))
    assert send(t, [0.0, 0.0, 0.0])
    assert commands[-1] == [0.0, 0.0, 0.0]
    assert states[-1].status == ControllerState.STATUS_FAULT
    assert 'non-finite torque computed' in states[-1].status_reason


def test_the_command_is_clipped_to_the_limits_as_the_last_step(harness, monkeypatch):
    node, send, commands, _ = harness[:4]
    t = _run(send, 2)
    monkeypatch.setattr(node._tde, 'step', lambda *a: np.array([1e3, -1e3, 5.0]))
    assert send(t, [0.0, 0.0, 0.0])
    assert commands[-1] == [76.0, -76.0, 5.0]
    # And to limits changed at run time.
    assert node.set_parameters([Parameter('effort_limits', value=[10.0, 10.0, 1.0])])[0] \
        .successful
    assert send(t + 0.002, [0.0, 0.0, 0.0])
    assert commands[-1] == [10.0, -10.0, 1.0]


def test_supervision_parameters_change_at_run_time(harness):
    node, send, commands, states = harness[:4]
    t = _run(send, 2)
    assert node.set_parameters([Parameter('hold_steps', value=0)])[0].successful
    assert send(t, [0.0, NAN, 0.0])
    assert states[-1].status == ControllerState.STATUS_FAULT
    assert commands[-1] == [0.0, 0.0, 0.0]
    assert 'FAULT, zero torque' in states[-1].status_reason


# A `ros2 param set` of each of these must be refused with a reason: wrong types, lengths,
# signs, NaN, broken fuzzy sets, an unknown law, unknown and read-only names.
INVALID_SETS = [
    Parameter('kp', value='fast'),                       # wrong type (string for doubles)
    Parameter('law', value=3),                           # wrong type (int for a string)
    Parameter('kd', value=[20.0, 20.0]),                 # wrong length
    Parameter('m_bar', value=[0.789, -0.713, 0.357]),    # sign
    Parameter('k', value=[10.0, float('nan'), 20.0]),    # NaN
    Parameter('effort_limits', value=[76.0, float('inf'), 38.0]),
    Parameter('gamma', value=[0.4, 0.0, 0.4]),           # outside (0, 1]
    Parameter('law', value='sliding_mode'),              # unknown law
    Parameter('fis.input.PS', value=[0.4, 0.2, 0.1]),    # unordered breakpoints
    Parameter('fis.output.NB', value=[-1.0, -0.8]),      # too few points
    Parameter('fis.rules', value=['Zero:Zero', 'PS:Huge']),
    Parameter('fis.input_range', value=[1.0, -1.0]),
    Parameter('control_rate', value=-500.0),
    Parameter('state_timeout', value=float('nan')),
    Parameter('hold_steps', value=2.5),
    Parameter('joints', value=['a', 'b', 'c']),          # read-only
]


def test_invalid_parameter_sets_change_nothing_in_the_output(harness):
    """Every refused set leaves the torques as in a run without any."""
    from rclpy.parameter_client import AsyncParameterClient
    node, send, commands, states, peer, spin_until = harness
    client = AsyncParameterClient(peer, 'tde_fuzzy_controller')
    assert client.wait_for_services(timeout_sec=5.0)
    positions = [[1e-4 * k, -2e-4 * k, 3e-4 * k] for k in range(40)]

    def run(t0, with_sets):
        start = len(commands)
        for k, q in enumerate(positions):
            assert send(t0 + 0.002 * k, q, effort=HOLDING)
            if with_sets and k < len(INVALID_SETS):
                future = client.set_parameters([INVALID_SETS[k]])
                assert spin_until(future.done)
                result = future.result().results[0]
                assert not result.successful, INVALID_SETS[k].name
                assert result.reason, INVALID_SETS[k].name
        return [list(c) for c in commands[start:]]
    with_sets = run(1.0, True)
    assert _call_reset(harness).success  # re-activate: reference and law start again
    without = run(2.0, False)
    assert node.rejected == 0
    # Equal to the bit: the intervals are differences of integer-ns stamps (t = 1.x s against
    # 2.x s makes no difference); a parameter that got through would change the torques.
    assert with_sets == without
    assert states[-1].status == ControllerState.STATUS_RUNNING


def test_a_node_name_remap_renames_both_nodes_without_a_clash():
    """`-r __node:=arm` (or a launch file's name=) must not give two nodes named arm."""
    with RosTestHarness(args=['controller', '--ros-args', '-r', '__node:=arm']) as ros:
        node = ros.add(TdeFuzzyControllerNode(context=ros.context))
        assert node.get_name() == 'arm'
        assert node._control.get_name() == 'arm_control'
        assert node._state_pub.topic_name == '/arm/state'
        assert node.has_parameter('law') and not node._control.has_parameter('law')


# --------------------------------------------------------------------------------------
# The reference: hold (default), trajectories on ~/joint_trajectory, paper_protocol


def test_hold_is_the_default_reference_and_holds_the_activation_position(harness):
    node, send, _, states = harness[:4]
    q0 = [0.1, -0.2, 0.3]
    for k in range(20):
        assert send(0.002 * k, q0, effort=[0.0, 20.0, 5.0])
        np.testing.assert_array_equal(states[-1].position_desired, q0)
        assert not any(states[-1].velocity_desired)
    assert node.get_parameter('reference').value == 'hold'


def test_a_trajectory_is_followed_from_the_current_desired_state(harness):
    node, send, _, states = harness[:4]
    pub = trajectory_publisher(harness)
    assert send(0.0, [0.0, 0.0, 0.0])
    # Elbow and waist only, in that order; the shoulder holds.
    send_trajectory(harness, pub, trajectory(['elbow', 'waist'], [([0.2, -0.1], 10**9)]))
    assert node.trajectories_accepted == 1, node.last_trajectory_error
    desired = []
    for k in range(1, 600):
        assert send(0.002 * k, states[-1].position_desired)
        desired.append(list(states[-1].position_desired))
    desired = np.array(desired)
    np.testing.assert_allclose(desired[-1], [-0.1, 0.0, 0.2], atol=1e-12)
    assert (desired[:, 1] == 0.0).all()
    # It left from rest: the first desired step is tiny (no jump), then it moves smoothly.
    assert np.abs(desired[0]).max() < 1e-6
    assert np.abs(np.diff(desired, axis=0)).max() < 0.2 * 2e-3 * 2.0


def test_a_bad_trajectory_is_refused_and_the_motion_goes_on(harness):
    node, send, _, states = harness[:4]
    pub = trajectory_publisher(harness)
    assert send(0.0, [0.0, 0.0, 0.0])
    send_trajectory(harness, pub, trajectory(JOINTS, [([0.3, 0.0, 0.0], 10**9)]))
    assert send(0.002, states[-1].position_desired)
    before = list(states[-1].position_desired)
    for bad in (trajectory(['waist', 'wrist'], [([0.1, 0.1], 10**9)]),
                trajectory(JOINTS, [([0.1, 9.0, 0.0], 10**9)]),
                trajectory(JOINTS, [([0.1, 0.0, 0.0], 10**9), ([0.2, 0.0, 0.0], 10**9)])):
        send_trajectory(harness, pub, bad)
    assert node.trajectories_rejected == 3 and node.trajectories_accepted == 1
    assert 'time_from_start must increase' in node.last_trajectory_error
    assert send(0.004, states[-1].position_desired)
    # Still the first trajectory: the reference moved on along it.
    assert states[-1].position_desired[0] > before[0]


@pytest.mark.parametrize('harness', [{'reference': 'paper_protocol'}], indirect=True)
def test_paper_protocol_refuses_trajectories_and_runs_the_built_in_test(harness):
    node, send, _, states = harness[:4]
    pub = trajectory_publisher(harness)
    assert send(0.0, [0.0, 0.0, 0.0])
    send_trajectory(harness, pub, trajectory(JOINTS, [([0.3, 0.0, 0.0], 10**9)]))
    assert 'reference is paper_protocol' in node.last_trajectory_error
    assert send(1.0, [0.0, 0.0, 0.0])
    assert states[-1].position_desired[0] > 0.0   # on its way to 30 deg
