"""Node tests of puma_sim with rclpy in-process: lockstep stepping, bad commands, reset."""

import time
from types import SimpleNamespace

import numpy as np
import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from puma_sim_bridge.node import PumaSimNode
from tde_msgs.msg import GroundTruth
from tde_msgs.srv import ResetSimulation
from tde_ros_utils.testing import RosTestHarness

# Tier (README, Tests): needs ROS, nodes in-process over DDS.
pytestmark = pytest.mark.node


@pytest.fixture
def harness(request):
    """Start the simulator node and a peer that commands it and records its output."""
    overrides = getattr(request, 'param', {})
    with RosTestHarness() as ros:
        node = ros.add(PumaSimNode(context=ros.context, parameter_overrides=[
            Parameter(k, value=v) for k, v in overrides.items()]))
        peer = ros.create_node('peer')
        states, truths = [], []
        peer.create_subscription(JointState, '/joint_states', states.append, 100)
        peer.create_subscription(GroundTruth, '/puma_sim/ground_truth', truths.append, 100)
        pub = peer.create_publisher(Float64MultiArray, '/effort_controller/commands', 10)

        def command(values):
            before = len(states)
            msg = Float64MultiArray()
            msg.data = [float(v) for v in values]
            pub.publish(msg)
            return ros.spin_until(lambda: len(states) > before, timeout=0.5)

        yield SimpleNamespace(
            node=node, states=states, truths=truths, command=command,
            spin_until=ros.spin_until,
            reset=peer.create_client(ResetSimulation, '/puma_sim/reset'))


def _stamp(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def test_lockstep_publishes_state_zero_with_the_holding_effort(harness):
    assert harness.spin_until(lambda: len(harness.states) >= 1)
    js = harness.states[0]
    assert _stamp(js) == 0.0
    assert list(js.name) == ['waist', 'shoulder', 'elbow']
    # Held by the brake: the reported effort is the torque that holds the arm (gravity).
    np.testing.assert_allclose(js.effort, harness.node._model.bias_torque(), atol=1e-12)
    assert js.effort[1] > 1.0


def test_each_command_advances_exactly_one_period(harness):
    assert harness.spin_until(lambda: len(harness.states) >= 1)
    hold = list(harness.states[0].effort)
    for k in range(1, 4):
        assert harness.command(hold)
        assert _stamp(harness.states[-1]) == pytest.approx(0.002 * k, abs=1e-12)
    time.sleep(0.05)
    harness.spin_until(lambda: False, timeout=0.1)
    assert len(harness.states) == 4    # nothing is published without a command
    assert harness.node.steps == 3


@pytest.mark.parametrize('bad', [[1.0, 2.0], [0.0, float('nan'), 0.0], [0.0, 0.0, 0.0, 0.0],
                                 [float('inf'), 0.0, 0.0]],
                         ids=['short', 'nan', 'long', 'inf'])
def test_bad_commands_are_rejected_and_never_applied(harness, bad):
    assert harness.spin_until(lambda: len(harness.states) >= 1)
    assert not harness.command(bad)
    assert harness.node.rejected == 1
    assert harness.node.steps == 0
    np.testing.assert_array_equal(harness.node._model.applied_torque(), 0.0)


def test_published_position_is_quantized_and_truth_is_separate(harness):
    assert harness.spin_until(lambda: len(harness.states) >= 1)
    hold = np.array(harness.states[0].effort)
    for _ in range(20):
        assert harness.command(hold + np.array([9.0, 0.0, 0.0]))  # waist breaks away
    js = harness.states[-1]
    assert harness.spin_until(lambda: _stamp(harness.truths[-1]) == _stamp(js))
    gt = harness.truths[-1]
    res = harness.node._model.params.encoder_resolution
    counts = np.array(js.position) / res
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert gt.position[0] > 0.0
    assert abs(js.position[0] - gt.position[0]) <= res / 2 + 1e-15
    assert 0.0 < gt.stability_measure < 1.0


def _call(harness, request):
    future = harness.reset.call_async(request)
    assert harness.spin_until(future.done)
    return future.result()


def test_lockstep_reset_takes_effect_at_the_next_step_and_time_goes_on(harness):
    assert harness.spin_until(lambda: len(harness.states) >= 1)
    hold = list(harness.states[0].effort)
    assert harness.command(hold) and harness.command(hold)
    assert harness.reset.wait_for_service(timeout_sec=5.0)
    result = _call(harness, ResetSimulation.Request(initial_positions=[0.1, 0.2, -0.3],
                                                    payload_mass=0.0))
    assert result.success, result.message
    assert 'next step' in result.message
    # The command answering the pre-reset state is consumed by the reset: the state it
    # brings back is the reset state, one period later (time never runs backwards).
    assert harness.command(hold)
    js = harness.states[-1]
    np.testing.assert_allclose(js.position, [0.1, 0.2, -0.3], atol=1e-5)
    np.testing.assert_allclose(js.velocity, 0.0)
    assert _stamp(js) == pytest.approx(0.006, abs=1e-12)
    assert harness.node._model.payload_mass == 0.0
    # Braked again: the reported effort is the new holding torque (payload 0 kg now).
    np.testing.assert_allclose(js.effort, harness.node._model.bias_torque(), atol=1e-12)
    stamps = [_stamp(m) for m in harness.states]
    assert stamps == sorted(stamps)


def test_reset_keeps_the_payload_by_default_and_rejects_bad_requests(harness):
    assert harness.spin_until(lambda: len(harness.states) >= 1)
    assert harness.reset.wait_for_service(timeout_sec=5.0)
    result = _call(harness, ResetSimulation.Request())   # srv default: keep the payload
    assert result.success
    harness.command(list(harness.states[0].effort))
    assert harness.node._model.payload_mass == 3.0
    bad = _call(harness, ResetSimulation.Request(initial_positions=[10.0, 0.0, 0.0]))
    assert not bad.success
    assert 'joint limits' in bad.message
    bad = _call(harness, ResetSimulation.Request(payload_mass=float('nan')))
    assert not bad.success and 'payload_mass' in bad.message


@pytest.mark.parametrize('harness', [{'mode': 'realtime', 'command_timeout': 0.01}],
                         indirect=True)
def test_realtime_mode_zero_torque_after_a_command_timeout(harness):
    assert harness.spin_until(lambda: len(harness.states) >= 5)
    hold = list(harness.states[-1].effort)
    msg = Float64MultiArray()
    msg.data = hold
    harness.command(hold)
    # No more commands: after 10 ms the simulator must fall back to zero torque.
    n = len(harness.states)
    assert harness.spin_until(lambda: len(harness.states) > n + 50, timeout=5.0)
    assert harness.node.timeouts > 0
    np.testing.assert_array_equal(harness.node._model.applied_torque(), 0.0)


@pytest.mark.parametrize('harness', [{'mode': 'realtime'}], indirect=True)
def test_realtime_reset_brakes_the_arm_until_a_new_command(harness):
    assert harness.spin_until(lambda: len(harness.states) >= 5)
    harness.command(list(harness.states[-1].effort))
    n = len(harness.states)
    assert harness.spin_until(lambda: len(harness.states) > n + 20)   # timed out: zero torque
    assert harness.reset.wait_for_service(timeout_sec=5.0)
    result = _call(harness, ResetSimulation.Request(initial_positions=[0.0, 0.3, 0.0]))
    assert result.success and 'now' in result.message
    timeouts = harness.node.timeouts
    n = len(harness.states)
    assert harness.spin_until(lambda: len(harness.states) > n + 50)
    assert harness.node.timeouts == timeouts     # braked, not "timed out"
    assert harness.node.stepper.held
    np.testing.assert_allclose(harness.states[-1].position, [0.0, 0.3, 0.0], atol=1e-5)
    stamps = [_stamp(m) for m in harness.states]
    assert stamps == sorted(stamps)


@pytest.mark.parametrize('harness', [{'autostart': False}], indirect=True)
def test_without_autostart_the_first_state_waits_for_the_start_call(harness):
    from std_srvs.srv import Trigger
    assert not harness.spin_until(lambda: len(harness.states) >= 1, timeout=0.5)
    client = harness.node.create_client(Trigger, '/puma_sim/start')
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(Trigger.Request())
    assert harness.spin_until(future.done)
    assert future.result().success
    assert harness.spin_until(lambda: len(harness.states) >= 1)
    assert _stamp(harness.states[0]) == 0.0


@pytest.mark.parametrize('harness', [{'mode': 'realtime', 'timing_period': 0.2}],
                         indirect=True)
def test_realtime_timing_reports_latency_and_late_states(harness):
    from tde_msgs.msg import RealtimeTiming
    timing = []
    harness.node.create_subscription(RealtimeTiming, '/puma_sim/timing', timing.append, 100)
    assert harness.spin_until(lambda: len(harness.states) >= 3)
    # Answer every state at once for a while: no state is late, each has one latency.
    answered = [0]
    out = harness.node.create_publisher(Float64MultiArray, '/effort_controller/commands', 10)

    def answer(msg):
        answered[0] += 1
        out.publish(Float64MultiArray(data=list(msg.effort)))
    sub = harness.node.create_subscription(JointState, '/joint_states', answer, 100)
    assert harness.spin_until(lambda: out.get_subscription_count() > 0)
    assert harness.spin_until(lambda: answered[0] >= 300, timeout=10.0)
    harness.node.destroy_subscription(sub)
    # Then stop answering: every further state is late.
    n = len(timing)
    assert harness.spin_until(lambda: len(timing) >= n + 3, timeout=5.0)
    last = timing[-1]
    assert last.commands >= 300 and last.answered > 0
    assert last.late > 0 and last.timeouts > 0
    latencies = [x for m in timing for x in m.latency]
    assert len(latencies) >= 0.9 * last.answered
    assert all(0.0 <= x < 1.0 for x in latencies)
    assert all(0.0 < x < 1.0 for m in timing for x in m.publish_interval)
    assert abs(np.median([x for m in timing for x in m.publish_interval]) - 0.002) < 0.0005


def test_payload_can_change_while_running_and_bad_values_are_rejected(harness):
    assert harness.spin_until(lambda: len(harness.states) >= 1)
    results = harness.node.set_parameters([Parameter('payload_mass', value=0.0)])
    assert results[0].successful
    assert harness.node._model.payload_mass == 0.0
    for bad in (-1.0, 11.0, float('nan')):
        result = harness.node.set_parameters([Parameter('payload_mass', value=bad)])[0]
        assert not result.successful and 'payload_mass' in result.reason
    assert harness.node._model.payload_mass == 0.0
    # The robot's other parameters stay read-only.
    result = harness.node.set_parameters([Parameter('gravity', value=1.0)])[0]
    assert not result.successful
    harness.command([0.0, 0.0, 0.0])
    assert harness.spin_until(lambda: harness.truths[-1].payload_mass == 0.0)


def test_pushing_into_a_joint_limit_for_seconds_stays_finite_and_inside(harness):
    assert harness.spin_until(lambda: len(harness.states) >= 1)
    upper = harness.node._model.params.position_upper
    for _ in range(1500):  # 3 s of full torque towards the upper limits
        assert harness.command([76.0, 76.0, 38.0])
    q = np.array(harness.states[-1].position)
    truth = harness.truths[-1]
    assert np.isfinite(q).all() and np.isfinite(truth.velocity).all()
    assert np.all(np.array(truth.position) <= np.array(upper) + 1e-9)
    # At least one joint reached its stop and rests there.
    at_stop = np.isclose(truth.position, upper, atol=1e-6)
    assert at_stop.any()
    assert np.all(np.abs(np.array(truth.velocity)[at_stop]) < 1e-6)


def _trigger(harness, name):
    from std_srvs.srv import Trigger
    client = harness.node.create_client(Trigger, f'/puma_sim/{name}')
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(Trigger.Request())
    assert harness.spin_until(future.done)
    return future.result()


def _paused_flags(harness):
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_msgs.msg import Bool
    flags = []
    harness.node.create_subscription(
        Bool, '/puma_sim/paused', lambda m: flags.append(m.data),
        QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    assert harness.spin_until(lambda: flags == [False])  # latched: not paused
    return flags


@pytest.mark.parametrize('harness', [{'pause_at': 0.006}], indirect=True)
def test_pause_at_holds_that_state_until_resume_and_ignores_commands(harness):
    flags = _paused_flags(harness)
    assert harness.spin_until(lambda: len(harness.states) >= 1)
    hold = list(harness.states[0].effort)
    assert harness.command(hold) and harness.command(hold)     # states at 2 and 4 ms
    assert not harness.command(hold)                           # 6 ms is held back
    assert harness.spin_until(lambda: flags[-1] is True)
    assert [_stamp(m) for m in harness.states] == pytest.approx([0.0, 0.002, 0.004])
    assert harness.node.pauses == 1
    # Commands answer nothing while paused, and nothing is re-sent (simulated time stands).
    for _ in range(3):
        assert not harness.command([50.0, 50.0, 20.0])
    assert harness.node.ignored == 3 and harness.node.stepper.k == 3
    result = _trigger(harness, 'resume')
    assert result.success and '0.006' in result.message
    assert harness.spin_until(lambda: len(harness.states) == 4 and flags[-1] is False)
    assert _stamp(harness.states[-1]) == pytest.approx(0.006, abs=1e-12)
    # The state after the pause is the one the last valid command stepped to: bit-identical
    # to a run without the pause, and stepping goes on.
    assert harness.command(hold)
    assert _stamp(harness.states[-1]) == pytest.approx(0.008, abs=1e-12)
    assert not _trigger(harness, 'resume').success               # not paused any more


@pytest.mark.parametrize('harness', [{'pause_at': 0.004}], indirect=True)
def test_reset_and_payload_change_while_paused_take_effect_at_the_held_step(harness):
    flags = _paused_flags(harness)
    assert harness.spin_until(lambda: len(harness.states) >= 1)
    hold = list(harness.states[0].effort)
    assert harness.command(hold) and not harness.command(hold)
    assert harness.spin_until(lambda: flags[-1] is True)
    assert harness.node.set_parameters([Parameter('payload_mass', value=0.5)])[0].successful
    assert harness.reset.wait_for_service(timeout_sec=5.0)
    result = _call(harness, ResetSimulation.Request(initial_positions=[0.1, 0.2, -0.3]))
    assert result.success and 'held state' in result.message
    assert _trigger(harness, 'resume').success
    assert harness.spin_until(lambda: len(harness.states) == 3)
    js = harness.states[-1]
    # The reset replaced the held state: same stamp, new pose, at rest, braked.
    assert _stamp(js) == pytest.approx(0.004, abs=1e-12)
    np.testing.assert_allclose(js.position, [0.1, 0.2, -0.3], atol=1e-5)
    np.testing.assert_allclose(js.velocity, 0.0)
    np.testing.assert_allclose(js.effort, harness.node._model.bias_torque(), atol=1e-12)
    assert harness.spin_until(lambda: harness.truths[-1].payload_mass == 0.5)


def test_pause_service_pauses_at_the_next_step_and_bad_pause_times_are_refused(harness):
    flags = _paused_flags(harness)
    assert harness.spin_until(lambda: len(harness.states) >= 1)
    hold = list(harness.states[0].effort)
    assert not _trigger(harness, 'resume').success
    result = _trigger(harness, 'pause')
    assert result.success and 'next step' in result.message
    assert not _trigger(harness, 'pause').success               # already pausing
    assert not harness.command(hold)
    assert harness.spin_until(lambda: flags[-1] is True)
    assert 'already paused' in _trigger(harness, 'pause').message
    # pause_at must lie ahead of the simulated time (2 ms is the held state: not ahead).
    for bad, why in ((0.002, 'not ahead'), (-1.0, '>= 0'), (float('nan'), '>= 0'),
                     ('soon', '>= 0')):
        result = harness.node.set_parameters([Parameter('pause_at', value=bad)])[0]
        assert not result.successful and why in result.reason, (bad, result.reason)
    assert harness.node.set_parameters([Parameter('pause_at', value=0.01)])[0].successful
    assert harness.node.set_parameters([Parameter('pause_at', value=1)])[0].successful  # int s
    assert harness.node.set_parameters([Parameter('pause_at', value=0.01)])[0].successful
    assert _trigger(harness, 'resume').success
    assert harness.spin_until(lambda: len(harness.states) == 2)
    for _ in range(3):                                          # 4, 6, 8 ms
        assert harness.command(hold)
    assert not harness.command(hold)                            # 10 ms: paused again
    assert harness.node.pauses == 2
    assert harness.node.set_parameters([Parameter('pause_at', value=0.0)])[0].successful


@pytest.mark.parametrize('harness', [{'mode': 'realtime'}], indirect=True)
def test_realtime_mode_cannot_pause(harness):
    result = _trigger(harness, 'pause')
    assert not result.success and 'lockstep' in result.message
    result = harness.node.set_parameters([Parameter('pause_at', value=5.0)])[0]
    assert not result.successful and 'lockstep' in result.reason
