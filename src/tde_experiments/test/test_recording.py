"""
Bag round trip of BagRecorder and the ``record`` executable (rclpy in-process, reserved domain).

Known messages of every recorded type are published, recorded, and read back with an
independent reader (the ``mcap`` and ``mcap_ros2`` packages, decoding with the schemas embedded
in the file) and with :mod:`tde_experiments.bags.reader`.
"""

import functools
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
import yaml

from tde_experiments.bags.reader import read_bag
from tde_experiments.bags.recorder import (BagRecorder, message_definition, RUN_CONFIG_KEY,
                                           TIME_SOURCE_KEY, type_hash)
from tde_msgs.msg import ControllerState, GroundTruth
from tde_ros_utils.testing import RosTestHarness

# Tier (README, Tests): needs ROS, nodes in-process over DDS.
pytestmark = pytest.mark.node

JOINTS = ['waist', 'shoulder', 'elbow']
TOPICS = [('/joint_states', 'sensor_msgs/msg/JointState'),
          ('/effort_controller/commands', 'std_msgs/msg/Float64MultiArray'),
          ('/tde_fuzzy_controller/state', 'tde_msgs/msg/ControllerState'),
          ('/puma_sim/ground_truth', 'tde_msgs/msg/GroundTruth'),
          ('/clock', 'rosgraph_msgs/msg/Clock')]
STATE_ARRAYS = ('position_desired', 'velocity_desired', 'acceleration_desired',
                'position_measured', 'position_error', 'velocity_error', 'sliding_variable',
                'tde_estimate', 'injection', 'compensator', 'effort_unsaturated', 'effort')
STEPS = 60
PERIOD_NS = 2_000_000
CONFIG = {'law': 'tde_fuzzy', 'm_bar': [0.789, 0.713, 0.357], 'kp': [100.0] * 3}


def _value(k: int, field: int, joint: int) -> float:
    """Return a distinct, exactly representable value per step, field and joint."""
    return k * 0.5 + field * 0.015625 + joint * 0.25 - 7.0


class Peer:
    """A publisher node with one publisher per recorded topic, in the test's context."""

    def __init__(self, context):
        self.node = rclpy.create_node('recording_test_peer', context=context)
        reliable = QoSProfile(depth=100)
        latched = QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.js = self.node.create_publisher(JointState, '/joint_states', reliable)
        self.cmd = self.node.create_publisher(Float64MultiArray,
                                              '/effort_controller/commands', reliable)
        self.state = self.node.create_publisher(ControllerState,
                                                '/tde_fuzzy_controller/state', reliable)
        self.truth = self.node.create_publisher(GroundTruth, '/puma_sim/ground_truth',
                                                latched)
        self.clock = self.node.create_publisher(Clock, '/clock', reliable)
        self.all = [self.js, self.cmd, self.state, self.truth, self.clock]

    def step(self, k: int, law: str = 'tde_fuzzy') -> None:
        """Publish step ``k`` on the stamped topics (the command comes separately)."""
        ns = (k + 1) * PERIOD_NS
        sec, nanosec = divmod(ns, 1_000_000_000)
        js = JointState()
        js.header.stamp.sec, js.header.stamp.nanosec = sec, nanosec
        js.name = JOINTS
        js.position = [_value(k, 0, j) for j in range(3)]
        js.velocity = [_value(k, 1, j) for j in range(3)]
        js.effort = [_value(k, 2, j) for j in range(3)]
        self.js.publish(js)
        st = ControllerState()
        st.header.stamp = js.header.stamp
        st.joint_names = JOINTS
        st.law = law
        st.status = ControllerState.STATUS_RUNNING
        st.status_reason = f'step {k}'
        for f, name in enumerate(STATE_ARRAYS):
            setattr(st, name, [_value(k, f, j) for j in range(3)])
        st.saturated = [k % 2 == 0, False, k % 3 == 0]
        st.sample_interval = 0.002
        st.compute_time = 1e-6 * k
        self.state.publish(st)
        gt = GroundTruth()
        gt.header.stamp = js.header.stamp
        gt.joint_names = JOINTS
        gt.position = [_value(k, 3, j) + 1e-3 for j in range(3)]
        gt.velocity = [_value(k, 4, j) for j in range(3)]
        gt.friction_torque = [_value(k, 5, j) for j in range(3)]
        gt.applied_effort = [_value(k, 6, j) for j in range(3)]
        gt.payload_mass = 3.0
        gt.stability_measure = 0.5 + 1e-3 * k
        self.truth.publish(gt)
        clock = Clock()
        clock.clock = js.header.stamp
        self.clock.publish(clock)

    def command(self, k: int) -> None:
        """Publish the (unstamped) command of step ``k``."""
        self.cmd.publish(Float64MultiArray(data=[_value(k, 7, j) for j in range(3)]))


@pytest.fixture
def ros():
    """Yield the harness (RosTestHarness), the recorder node, the peer and spin_until."""
    with RosTestHarness() as harness:
        node = harness.create_node('recording_test_recorder')
        peer = Peer(harness.context)
        harness.add(peer.node)
        yield harness, node, peer, functools.partial(harness.spin_until, timeout=10.0)


def _record_lockstep(recorder, peer, spin_until, steps=STEPS):
    """Publish ``steps`` steps, each only after the recorder has written the previous one."""
    recorder.start()
    assert spin_until(lambda: all(p.get_subscription_count() > 0 for p in peer.all))
    peer.command(-1)  # before any stamp: held back, then written at the first stamp
    spin_until(lambda: False, timeout=0.3)
    for k in range(steps):
        # As in lockstep: the command of a step follows the states it answers.
        peer.step(k)
        expected = {name: k + 1 for name, _ in TOPICS}
        expected['/effort_controller/commands'] = k + 1
        assert spin_until(lambda: recorder.counts == expected), (k, recorder.counts)
        peer.command(k)
        expected['/effort_controller/commands'] = k + 2
        assert spin_until(lambda: recorder.counts == expected), (k, recorder.counts)
    recorder.close()


def _decode_independently(path):
    """Read an mcap file with mcap + mcap_ros2: messages per topic, schemas, metadata."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    messages = {}
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        schemas = {s.name: s for s in summary.schemas.values()}
        channels = {c.topic: c for c in summary.channels.values()}
        for schema, channel, message, decoded in reader.iter_decoded_messages(
                log_time_order=True):
            messages.setdefault(channel.topic, []).append((message.log_time, decoded))
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    return messages, schemas, channels, metadata, summary


def test_message_definition_has_the_msg_files_and_their_dependencies():
    text = message_definition('tde_msgs/msg/ControllerState')
    sep = '=' * 80 + '\n'
    assert text.startswith('# Internals of one control step')
    assert 'uint8 STATUS_RUNNING = 1' in text
    assert f'\n{sep}MSG: std_msgs/Header\n' in text
    assert f'\n{sep}MSG: builtin_interfaces/Time\n' in text
    assert text.count('MSG: ') == 2  # each dependency once
    assert message_definition('rosgraph_msgs/Clock').count('MSG: builtin_interfaces/Time') == 1
    assert type_hash('tde_msgs/msg/ControllerState').startswith('RIHS01_')


def test_round_trip_with_an_independent_mcap_reader(ros, tmp_path):
    _, node, peer, spin_until = ros
    out = str(tmp_path / 'bag')
    recorder = BagRecorder(node, out, TOPICS, run_config=CONFIG)
    _record_lockstep(recorder, peer, spin_until)

    # metadata.yaml: the rosbag2 (Jazzy, version 9) layout ros2 bag info/play read.
    with open(os.path.join(out, 'metadata.yaml')) as f:
        info = yaml.safe_load(f)['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['bag.mcap']
    assert info['message_count'] == 5 * STEPS + 1
    assert info['starting_time']['nanoseconds_since_epoch'] == PERIOD_NS
    assert info['duration']['nanoseconds'] == (STEPS - 1) * PERIOD_NS
    assert info['files'][0]['path'] == 'bag.mcap'
    assert json.loads(info['custom_data'][RUN_CONFIG_KEY]) == CONFIG
    assert info['custom_data'][TIME_SOURCE_KEY] == 'header'
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert set(topics) == {name for name, _ in TOPICS}
    for name, type_name in TOPICS:
        meta = topics[name]['topic_metadata']
        assert meta['type'] == type_name
        assert meta['serialization_format'] == 'cdr'
        assert meta['type_description_hash'] == type_hash(type_name)
        assert isinstance(meta['offered_qos_profiles'], list)
        assert meta['offered_qos_profiles'][0]['reliability'] == 'reliable'
        count = STEPS + 1 if name == '/effort_controller/commands' else STEPS
        assert topics[name]['message_count'] == count
    truth_qos = topics['/puma_sim/ground_truth']['topic_metadata']['offered_qos_profiles']
    assert truth_qos[0]['durability'] == 'transient_local'

    # The mcap file, read and decoded by the mcap packages with the embedded schemas.
    messages, schemas, channels, metadata, summary = _decode_independently(
        os.path.join(out, 'bag.mcap'))
    assert {name: len(v) for name, v in messages.items()} == {
        name: STEPS + (name == '/effort_controller/commands') for name, _ in TOPICS}
    for name, type_name in TOPICS:
        schema = schemas[type_name]
        assert schema.encoding == 'ros2msg'
        assert schema.data.decode() == message_definition(type_name)
        assert channels[name].message_encoding == 'cdr'
        assert 'offered_qos_profiles' in channels[name].metadata
    assert b'MSG: std_msgs/Header' in schemas['tde_msgs/msg/ControllerState'].data
    assert b'float64[] sliding_variable' in schemas['tde_msgs/msg/ControllerState'].data
    assert b'float64 stability_measure' in schemas['tde_msgs/msg/GroundTruth'].data
    assert 'rosbag2' in metadata and 'serialized_metadata' in metadata['rosbag2']
    for k, (log_time, st) in enumerate(messages['/tde_fuzzy_controller/state']):
        assert log_time == (k + 1) * PERIOD_NS  # bag time = header stamp
        assert list(st.joint_names) == JOINTS and st.law == 'tde_fuzzy'
        assert st.status == 1 and st.status_reason == f'step {k}'
        for f, field in enumerate(STATE_ARRAYS):
            assert list(getattr(st, field)) == [_value(k, f, j) for j in range(3)], field
        assert list(st.saturated) == [k % 2 == 0, False, k % 3 == 0]
        assert st.compute_time == pytest.approx(1e-6 * k)
    for k, (log_time, js) in enumerate(messages['/joint_states']):
        assert log_time == (k + 1) * PERIOD_NS
        assert list(js.name) == JOINTS
        assert list(js.position) == [_value(k, 0, j) for j in range(3)]
    for k, (log_time, gt) in enumerate(messages['/puma_sim/ground_truth']):
        assert list(gt.friction_torque) == [_value(k, 5, j) for j in range(3)]
        assert gt.stability_measure == pytest.approx(0.5 + 1e-3 * k)
    for k, (log_time, clock) in enumerate(messages['/clock']):
        assert log_time == (k + 1) * PERIOD_NS
        assert clock.clock.sec * 10**9 + clock.clock.nanosec == (k + 1) * PERIOD_NS
    commands = messages['/effort_controller/commands']
    # Unstamped: the latest stamp seen; the one before any stamp was held for the first.
    assert [t for t, _ in commands] == [PERIOD_NS] + [(k + 1) * PERIOD_NS
                                                      for k in range(STEPS)]
    assert [list(c.data) for _, c in commands] == [
        [_value(k, 7, j) for j in range(3)] for k in range(-1, STEPS)]

    # And with the project's reader.
    run = read_bag(out)
    assert run.n == STEPS and run.joint_names == JOINTS and run.law == 'tde_fuzzy'
    assert run.run_config == CONFIG
    np.testing.assert_allclose(run.t, (np.arange(STEPS) + 1) * 0.002, rtol=0, atol=1e-12)
    k = np.arange(STEPS)[:, None]
    j = np.arange(3)[None, :]
    np.testing.assert_array_equal(run.e, _value(k, 4, j))
    np.testing.assert_array_equal(run.effort, _value(k, 11, j))
    np.testing.assert_array_equal(run.q_true, _value(k, 3, j) + 1e-3)
    np.testing.assert_array_equal(run.saturated[:, 0], np.arange(STEPS) % 2 == 0)
    np.testing.assert_allclose(run.stability, 0.5 + 1e-3 * np.arange(STEPS))
    assert run.topics['/effort_controller/commands'] == (
        'std_msgs/msg/Float64MultiArray', STEPS + 1)


def test_sqlite3_storage_has_the_definitions_too(ros, tmp_path):
    _, node, peer, spin_until = ros
    out = str(tmp_path / 'bag_db3')
    recorder = BagRecorder(node, out, TOPICS, storage='sqlite3', run_config=CONFIG)
    _record_lockstep(recorder, peer, spin_until, steps=5)
    with sqlite3.connect(os.path.join(out, 'bag_db3.db3')) as db:
        rows = dict(db.execute(
            'SELECT topic_type, encoded_message_definition FROM message_definitions'))
    assert rows['tde_msgs/msg/ControllerState'] == message_definition(
        'tde_msgs/msg/ControllerState')
    run = read_bag(out)
    assert run.n == 5 and run.run_config == CONFIG and run.has_ground_truth


def test_a_topic_of_an_unknown_type_is_skipped_not_waited_for(ros, tmp_path):
    _, node, peer, spin_until = ros
    recorder = BagRecorder(node, str(tmp_path / 'bag'),
                           TOPICS[:1] + [('/odd', 'no_such_pkg/msg/Odd')])
    recorder.start()
    try:
        assert 'no_such_pkg/msg/Odd' in recorder.skipped['/odd']
        # Nothing left to discover: a caller waiting for "not pending" goes on.
        assert recorder.pending == []
        assert list(recorder.topics) == ['/joint_states']
    finally:
        recorder.close()


def test_a_bag_is_never_overwritten(ros, tmp_path):
    _, node, peer, spin_until = ros
    with pytest.raises(FileExistsError):
        BagRecorder(node, str(tmp_path), TOPICS)
    with pytest.raises(ValueError, match='nothing to record'):
        BagRecorder(node, str(tmp_path / 'new'), [])


def _record_command() -> list:
    try:
        from ament_index_python.packages import get_package_prefix
        path = os.path.join(get_package_prefix('tde_experiments'), 'lib',
                            'tde_experiments', 'record')
        if os.path.exists(path):
            return [path]
    except (ImportError, LookupError):
        pass
    return [sys.executable, '-m', 'tde_experiments.bags.record_cli']


def test_record_executable_discovers_types_and_stops_cleanly_on_ctrl_c(ros, tmp_path):
    harness, node, peer, spin_until = ros
    out = str(tmp_path / 'cli_bag')
    env = dict(os.environ, ROS_DOMAIN_ID=str(harness.domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    proc = subprocess.Popen(
        _record_command() + ['-o', out, '/joint_states', '/tde_fuzzy_controller/state',
                             '/effort_controller/commands', '--no-config'],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        # The recorder subscribes once it has seen the publishers' types in the graph.
        assert spin_until(lambda: peer.js.get_subscription_count() > 0 and
                          peer.state.get_subscription_count() > 0 and
                          peer.cmd.get_subscription_count() > 0, timeout=20.0)
        for k in range(40):
            peer.step(k)
            peer.command(k)
            spin_until(lambda: False, timeout=0.01)
        spin_until(lambda: False, timeout=1.0)
        proc.send_signal(signal.SIGINT)
        output, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, output
    assert '/tde_fuzzy_controller/state' in output and 'tde_msgs/msg/ControllerState' in output
    with open(os.path.join(out, 'metadata.yaml')) as f:
        info = yaml.safe_load(f)['rosbag2_bagfile_information']
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in info['topics_with_message_count']}
    assert counts == {'/joint_states': 40, '/tde_fuzzy_controller/state': 40,
                      '/effort_controller/commands': 40}
    run = read_bag(out)
    assert run.n == 40 and not run.has_ground_truth and run.run_config is None


def test_record_executable_stops_after_its_duration(tmp_path):
    out = str(tmp_path / 'short')
    with RosTestHarness() as harness:  # only for its reserved domain: --all records anything
        env = dict(os.environ, ROS_DOMAIN_ID=str(harness.domain_id),
                   ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        started = time.monotonic()
        done = subprocess.run(_record_command() + ['-o', out, '--duration', '1', '--all',
                                                   '--no-config'],
                              env=env, capture_output=True, text=True, timeout=30)
        assert done.returncode == 0, done.stdout + done.stderr
        assert time.monotonic() - started < 20
        assert os.path.exists(os.path.join(out, 'metadata.yaml'))
        again = subprocess.run(_record_command() + ['-o', out, '--all'], env=env,
                               capture_output=True, text=True, timeout=30)
    assert again.returncode == 1 and 'exists already' in again.stderr


def _stamp(msg, k: int) -> None:
    """Set the header stamp of ``msg`` to step ``k`` (2 ms steps from 1 s)."""
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(10**9 + k * PERIOD_NS, 10**9)


def _record_from_a_late_peer(harness, out: str, duration: float, published: dict,
                             matched: dict) -> tuple[int, str]:
    """Run ``record`` against a late /joint_states publisher; its exit code and output."""
    node = harness.create_node('record_start_peer')
    latched = QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    state_pub = node.create_publisher(ControllerState, '/tde_fuzzy_controller/state', latched)
    cmd_pub = node.create_publisher(Float64MultiArray, '/effort_controller/commands',
                                    QoSProfile(depth=100))
    for k in range(50):  # the earlier session: 100 steps' worth of history, long ago
        st = ControllerState()
        _stamp(st, k)
        state_pub.publish(st)
    env = dict(os.environ, ROS_DOMAIN_ID=str(harness.domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    proc = subprocess.Popen(
        _record_command() + ['-o', out, '--duration', str(duration), '--no-config',
                             '/joint_states', '/tde_fuzzy_controller/state',
                             '/effort_controller/commands'],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    try:
        end = time.monotonic() + 20.0

        def both_matched() -> bool:
            return bool(state_pub.get_subscription_count() and cmd_pub.get_subscription_count())

        while time.monotonic() < end and not both_matched():
            harness.spin_for(0.01)
        assert both_matched()
        matched['state'] = time.monotonic()
        k = 1000  # the live session, 1.9 s of stamps after the history
        js_pub = None
        while proc.poll() is None and time.monotonic() < end + 10.0:
            now = time.monotonic()
            if js_pub is None and now - matched['state'] > 1.5:
                js_pub = node.create_publisher(JointState, '/joint_states',
                                               QoSProfile(depth=100))
            if js_pub is not None and 'js' not in matched and js_pub.get_subscription_count():
                matched['js'] = now
            if js_pub is not None:
                js = JointState(name=JOINTS, position=[0.0] * 3)
                _stamp(js, k)
                js_pub.publish(js)
            st = ControllerState()
            _stamp(st, k)
            state_pub.publish(st)
            cmd_pub.publish(Float64MultiArray(data=[float(k)] * 3))
            published[k] = now
            k += 1
            harness.spin_for(0.005)
        output, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    return proc.returncode, output


def test_record_begins_at_the_match_without_the_history_of_earlier_sessions(tmp_path):
    """
    The first message of each topic comes within 0.5 s of its match; --duration counts then.

    As with the simulator and the controller: the controller's state topic is transient local
    and holds messages from an earlier session (stamped long before), and the joint states'
    publisher is matched 1.5 s after the state's (the simulator's participant discovered
    later). Before the fix the bag began with that old history and a gap, and the duration
    ran from start-up, so the late topic kept only part of it.
    """
    out = str(tmp_path / 'late')
    duration = 2.0
    published = {}  # step -> wall time (monotonic) of its publication
    matched = {}
    with RosTestHarness(spin_step=0.002) as harness:
        returncode, output = _record_from_a_late_peer(harness, out, duration, published,
                                                      matched)
    assert returncode == 0, output
    assert 'js' in matched, 'stopped before the late topic was matched:\n' + output
    assert 'recording began' in output, output
    messages, *_ = _decode_independently(os.path.join(out, 'late.mcap'))
    steps = {name: [(t - 10**9) // PERIOD_NS for t, _ in v] for name, v in messages.items()}
    # No message of the earlier session: the bag begins with the live data.
    assert min(steps['/tde_fuzzy_controller/state']) >= 1000, steps
    for name, key in (('/tde_fuzzy_controller/state', 'state'), ('/joint_states', 'js')):
        first = published[min(steps[name])]
        assert first - matched[key] <= 0.5, (name, first - matched[key])
    # --duration counted from the last match: the late topic has all of it.
    js_steps = steps['/joint_states']
    span = published[max(js_steps)] - published[min(js_steps)]
    assert span >= duration - 0.3, (span, output)
