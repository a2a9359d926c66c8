"""Node tests of tde_fuzzy_controller with rclpy in-process (no other process)."""

import os
from typing import Callable, NamedTuple

import domain_coordinator
import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from tde_fuzzy_controller.node import TdeFuzzyControllerNode
from tde_msgs.msg import ControllerState

JOINTS = ['waist', 'shoulder', 'elbow']


class Harness(NamedTuple):
    """The node under test and the peer's tools around it."""

    node: TdeFuzzyControllerNode
    send: Callable
    commands: list
    states: list
    peer: object
    spin_until: Callable


@pytest.fixture
def harness():
    """Start the controller node and a peer that feeds it states and records its output."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    context = rclpy.Context()
    domain = domain_coordinator.domain_id()  # a free ROS_DOMAIN_ID, reserved
    rclpy.init(context=context, domain_id=domain.__enter__())
    node = TdeFuzzyControllerNode(context=context)
    peer = rclpy.create_node('peer', context=context)
    commands, states = [], []
    peer.create_subscription(Float64MultiArray, '/effort_controller/commands',
                             lambda m: commands.append(list(m.data)), 10)
    peer.create_subscription(ControllerState, '/tde_fuzzy_controller/state',
                             states.append, 10)
    pub = peer.create_publisher(JointState, '/joint_states', 10)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(peer)

    def spin_until(predicate, timeout=5.0):
        import time
        end = time.monotonic() + timeout
        while time.monotonic() < end and not predicate():
            executor.spin_once(timeout_sec=0.01)
        return predicate()

    # Wait for discovery between the two nodes.
    assert spin_until(lambda: pub.get_subscription_count() > 0 and
                      node._cmd_pub.get_subscription_count() > 0)

    def send(t, positions, names=JOINTS, effort=None):
        msg = JointState()
        msg.header.stamp.sec = int(t)
        msg.header.stamp.nanosec = int(round((t - int(t)) * 1e9))
        msg.name = list(names)
        msg.position = [float(x) for x in positions]
        if effort is not None:
            msg.effort = [float(x) for x in effort]
        before, before_states = len(commands), len(states)
        pub.publish(msg)
        spin_until(lambda: len(commands) > before and len(states) > before_states,
                   timeout=0.5)
        return len(commands) > before

    yield Harness(node, send, commands, states, peer, spin_until)
    executor.shutdown()
    node.destroy_node()
    peer.destroy_node()
    rclpy.shutdown(context=context)
    domain.__exit__(None, None, None)


def test_first_state_is_answered_with_the_seeded_holding_torque(harness):
    node, send, commands, states = harness[:4]
    assert send(0.0, [0.0, 0.0, 0.0], effort=[0.0, 20.0, 5.0])
    np.testing.assert_allclose(commands[-1], [0.0, 20.0, 5.0])
    assert states[-1].status == ControllerState.STATUS_RUNNING


def test_reordered_names_are_mapped_by_name(harness):
    node, send, commands, _ = harness[:4]
    assert send(0.0, [0.0, 0.0, 0.0], effort=[1.0, 2.0, 3.0])
    # Elbow first: the output is still in the controller's joint order.
    assert send(0.002, [3.0, 1.0, 2.0], names=['elbow', 'waist', 'shoulder'],
                effort=[3.0, 1.0, 2.0])
    np.testing.assert_allclose(node._q, [1.0, 2.0, 3.0])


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
    node, send, commands, _ = harness[:4]
    assert send(0.0, [0.0, 0.0, 0.0])
    assert send(0.0, [0.0, 0.0, 0.0])
    assert node.steps == 1
    assert commands[0] == commands[1]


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
], ids=['kp-length', 'mbar-negative', 'law', 'limits-nan', 'rate', 'initial-effort'])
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
    from tde_fuzzy_controller.fis import FisConfig
    from tde_fuzzy_controller.fis_io import write_fis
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
    from tde_fuzzy_controller.fis import FisConfig
    from tde_fuzzy_controller.fis_io import write_fis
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
    from tde_fuzzy_controller.baselines import ComputedTorqueController, PidEffortController
    node, send, commands, states = harness[:4]
    assert send(0.0, [0.0, 0.0, 0.0], effort=[0.0, 20.0, 5.0])
    assert node.set_parameters([Parameter('law', value=law)])[0].successful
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
