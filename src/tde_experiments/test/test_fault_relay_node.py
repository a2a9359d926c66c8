"""
Node tests of fault_relay with rclpy in-process (no other process).

The relay runs between a fake lockstep simulator and a fake controller, all three nodes in
this process on a reserved ROS_DOMAIN_ID.
"""

import time

import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from tde_experiments.faults.relay_node import FaultRelayNode, main
from tde_experiments.faults.injector import FaultConfig, FaultInjector
from tde_ros_utils.testing import RosTestHarness

# Tier (README, Tests): needs ROS, nodes in-process over DDS.
pytestmark = pytest.mark.node

PERIOD_NS = 2_000_000
JOINTS = ['waist', 'shoulder', 'elbow']
Q0 = (0.1, 0.2, 0.3)
QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def sim_step(q, tau):
    """Fake physics: the next state depends on the command applied (closed loop)."""
    return tuple(x + 1e-3 * t for x, t in zip(q, tau))


def control(k, q):
    """Fake control law: element 0 names the state it answers, the rest depend on q."""
    return (float(k), -10.0 * q[1], -10.0 * q[2])


def predict(config: FaultConfig, n: int):
    """Run the same closed loop through the core alone: what the nodes must reproduce."""
    injector = FaultInjector(config)
    q, answers, seen = Q0, [], []
    for k in range(n):
        pending = [injector.on_state(k * PERIOD_NS, q)]
        answer = None
        while pending:
            decision = pending.pop(0)
            if decision.answer is not None:
                assert answer is None
                answer = tuple(decision.answer)
            if decision.deliver is not None:
                d = decision.deliver
                index = d.stamp_ns // PERIOD_NS
                seen.append(index)
                pending.append(injector.on_command(control(index, d.positions)))
        answers.append(answer)
        q = sim_step(q, answer)
    return answers, seen, injector.counters()


class FakeSim:
    """
    A lockstep simulator: publishes state k, steps when a command comes, then state k + 1.

    Every command is recorded against the state it arrived for; a second command for a state
    is recorded and not stepped on, so that a double answer shows. State 0 is re-sent after
    1 s without a command (the real simulator's start-up race), nothing later.
    """

    def __init__(self, context, n):
        self.node = rclpy.create_node('fake_sim', context=context)
        self.pub = self.node.create_publisher(JointState, 'sim/joint_states', QOS)
        self.sub = self.node.create_subscription(Float64MultiArray, 'sim/commands',
                                                 self._on_command, QOS)
        self.n = n
        self.k = -1
        self.q = Q0
        self.answers = [[] for _ in range(n)]
        self.resends = 0
        self._sent = 0.0

    def poll(self):
        if self.k < 0:
            if self.pub.get_subscription_count() and self.sub.get_publisher_count():
                self.k = 0
                self._publish()
        elif self.k == 0 and not self.answers[0] and time.monotonic() - self._sent > 1.0:
            self.resends += 1
            self._publish()

    @property
    def done(self):
        return bool(self.answers[-1])

    def _publish(self):
        msg = JointState()
        ns = self.k * PERIOD_NS
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        msg.name = JOINTS
        msg.position = list(self.q)
        self.pub.publish(msg)
        self._sent = time.monotonic()

    def _on_command(self, msg):
        if self.k < 0:
            raise AssertionError('command before any state')
        self.answers[self.k].append(tuple(msg.data))
        if len(self.answers[self.k]) == 1 and self.k + 1 < self.n:
            self.q = sim_step(self.q, msg.data)
            self.k += 1
            self._publish()


class FakeController:
    """Answers every joint state with one command, like the real controller."""

    def __init__(self, context):
        self.node = rclpy.create_node('fake_controller', context=context)
        self.pub = self.node.create_publisher(Float64MultiArray, 'effort_controller/commands',
                                              QOS)
        self.node.create_subscription(JointState, 'joint_states', self._on_state, QOS)
        self.seen = []

    def _on_state(self, msg):
        k = (msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec) // PERIOD_NS
        self.seen.append(k)
        self.pub.publish(Float64MultiArray(data=list(control(k, tuple(msg.position)))))


@pytest.fixture
def ros():
    """Provide a context on a reserved domain, an executor, and the nodes added to it."""
    # The fake simulator's poll runs between callbacks: a short spin step keeps it prompt.
    with RosTestHarness(spin_step=0.005) as harness:
        yield harness


def closed_loop(ros, n, **params):
    """Relay, fake simulator and fake controller; run n lockstep states."""
    relay = ros.add(FaultRelayNode(context=ros.context, parameter_overrides=[
        Parameter(name, value=value) for name, value in params.items()]))
    sim = FakeSim(ros.context, n)
    ros.add(sim.node)
    ros.polls.append(sim.poll)
    ctrl = FakeController(ros.context)
    ros.add(ctrl.node)
    assert ros.spin_until(lambda: sim.done, timeout=60.0), \
        f'lockstep stalled at state {sim.k} of {n}'
    ros.spin_for(0.3)  # a double answer to the last state would arrive now
    return relay, sim, ctrl


def check_one_answer_per_state(sim, relay):
    counts = [len(a) for a in sim.answers]
    assert counts == [1] * sim.n, \
        f'states answered other than once: {[(k, c) for k, c in enumerate(counts) if c != 1]}'
    assert relay.states == sim.n
    assert relay.resends == sim.resends
    assert relay.forwarded + relay.held_answers == sim.n


def without_startup_repeats(seen):
    """Drop the repeats of state 0 that a start-up re-send caused (never faulted)."""
    return seen[seen.count(0) - 1:] if seen.count(0) else seen


def test_pass_through_without_faults_is_exact(ros):
    n = 300
    relay, sim, ctrl = closed_loop(ros, n)
    check_one_answer_per_state(sim, relay)
    answers, seen, _ = predict(FaultConfig(), n)
    assert [a[0] for a in sim.answers] == answers    # bit for bit, the direct loop's
    assert without_startup_repeats(ctrl.seen) == list(range(n)) == seen
    assert (relay.dropped, relay.delayed, relay.stale, relay.disturbed) == (0, 0, 0, 0)
    assert relay.forwarded == n


def test_drops_spikes_noise_and_disturbance_keep_one_answer_per_state(ros):
    n = 600
    params = dict(drop_fraction=0.2, seed=11, delay_spike_period=0.2,
                  delay_spike_duration=0.007, encoder_noise_std=1e-4, disturbance_start=0.3,
                  disturbance_duration=0.2, disturbance_torque=[0.0, 0.5, -0.5])
    relay, sim, ctrl = closed_loop(ros, n, **params)
    check_one_answer_per_state(sim, relay)
    answers, seen, counters = predict(FaultConfig.from_values(params), n)
    assert [a[0] for a in sim.answers] == answers   # the same decisions as the core alone
    assert without_startup_repeats(ctrl.seen) == seen   # burst order included
    got = relay.faults.counters()
    for name in ('resends', 'delivered', 'unsolicited'):  # a start-up re-send adds to these
        assert got.pop(name) == counters.pop(name) + sim.resends * (name != 'unsolicited')
    assert got == counters
    assert relay.unsolicited == ctrl.seen.count(0) - 1
    assert relay.dropped == 120 and relay.delayed == relay.stale == 19
    assert relay.disturbed == 100


def test_spike_burst_reaches_the_controller_in_order(ros):
    n = 120   # spikes at 0.1 and 0.2 s, 9 ms: states 50..54 and 100..104 held
    relay, sim, ctrl = closed_loop(ros, n, delay_spike_period=0.1, delay_spike_duration=0.009)
    check_one_answer_per_state(sim, relay)
    assert without_startup_repeats(ctrl.seen) == list(range(n))
    for spike in (50, 100):
        for k in range(spike, spike + 5):
            assert sim.answers[k][0][0] == spike - 1     # zero-order hold of state 49
        assert sim.answers[spike + 5][0][0] == spike + 5  # the newest state's answer
    assert (relay.delayed, relay.stale) == (10, 10)


def test_relay_connects_to_the_simulator_only_once_a_controller_is_there(ros):
    relay = ros.add(FaultRelayNode(context=ros.context))
    sim = FakeSim(ros.context, 20)
    ros.add(sim.node)
    ros.polls.append(sim.poll)
    ros.spin_for(0.5)
    assert sim.pub.get_subscription_count() == 0 and sim.k == -1
    ctrl = FakeController(ros.context)
    ros.add(ctrl.node)
    assert ros.spin_until(lambda: sim.done, timeout=10.0)
    check_one_answer_per_state(sim, relay)


@pytest.mark.parametrize('name, value', [
    ('drop_fraction', 2.0),
    ('delay_spike_duration', 0.01),
    ('disturbance_torque', ['a']),
    ('executor', 'multi'),
])
def test_bad_parameter_raises_value_error(ros, name, value):
    with pytest.raises(ValueError, match=name):
        FaultRelayNode(context=ros.context, parameter_overrides=[Parameter(name, value=value)])


def test_main_exits_1_on_a_bad_parameter(ros, monkeypatch, capfd):
    monkeypatch.setenv('ROS_DOMAIN_ID', str(ros.context.get_domain_id()))
    monkeypatch.setenv('RMW_FASTRTPS_PUBLICATION_MODE', 'SYNCHRONOUS')  # main's default
    assert main(['fault_relay', '--ros-args', '-p', 'drop_fraction:=1.5']) == 1
    err = capfd.readouterr().err
    assert 'cannot start: drop_fraction = 1.5' in err
    assert 'Traceback' not in err
