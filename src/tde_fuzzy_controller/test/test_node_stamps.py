"""
Node test: the controller node answers epoch-sized stamps with the torques of stamps from 0.

A real robot stamps its joint states with wall-clock time (~1.8e9 s). The same closed loop
(stamped_run.py: an arm, irregular stamps with non-round nanoseconds) runs against a fresh
controller node twice, stamped from 0 and from :data:`stamped_run.EPOCH`; every published
torque, sample interval and desired position must be the same, bit for bit. The node used
to take the stamps as float seconds (sec + 1e-9 nanosec), with which this test fails.
"""

import contextlib

import numpy as np
import pytest
from stamped_run import Arm, EPOCH, FAST, REPEAT, stamps
from node_harness import build, JOINTS, send_trajectory, trajectory, trajectory_publisher

from tde_ros_utils.testing import RosTestHarness

# Tier (README, Tests): needs ROS, nodes in-process over DDS.
pytestmark = pytest.mark.node

PAPER = {'reference': 'paper_protocol', 'trajectory.targets_deg': [1.0, 0.5],
         'trajectory.move_duration': 0.1}
#: reference hold: a trajectory arrives after sample 10, to start 1.234567 ms after it.
TRAJECTORY_AFTER, TRAJECTORY_DELAY_NS = 10, 1_234_567


@contextlib.contextmanager
def _controller(overrides):
    """Yield the node harness around a fresh controller node (watchdog out of the way)."""
    with RosTestHarness() as ros:
        harness = build(ros, {'state_timeout': 5.0, 'law': 'tde_fuzzy', **overrides})
        yield next(harness)
        next(harness, None)   # its checks: every torque finite and within the limits


def _run(overrides, offset_ns):
    """Close the loop over the arm through the node at the stamps offset_ns + stamps()."""
    with _controller(overrides) as harness:
        send, commands = harness.send, harness.commands
        pub = trajectory_publisher(harness) if overrides.get('reference') == 'hold' else None
        arm = Arm()
        every = stamps()
        previous = 0
        for k, rel in enumerate(every):
            arm.advance(rel - previous)
            previous = rel
            # The repeat (within REPEAT_GUARD of the answer) and the decimated sample get no
            # answer; every other one exactly one.
            answer = k not in (REPEAT, FAST)
            assert send(None, arm.measured(), effort=arm.tau, stamp_ns=offset_ns + rel,
                        timeout=0.5 if answer else 0.05) == answer, k
            if answer:
                arm.tau = np.array(commands[-1])
            if pub is not None and k == TRAJECTORY_AFTER:
                start = offset_ns + rel + TRAJECTORY_DELAY_NS
                send_trajectory(harness, pub, trajectory(
                    JOINTS, [([0.01, -0.01, 0.015], 150_000_000)], stamp_ns=start))
                assert harness.node.trajectories_accepted == 1, \
                    harness.node.last_trajectory_error
        last = harness.states[-1].header.stamp
        assert last.sec * 10**9 + last.nanosec == offset_ns + every[-1]
        steps = [(s.sample_interval, list(s.position_desired), list(s.effort))
                 for s in harness.states]
        return [list(c) for c in commands], steps


@pytest.mark.parametrize('overrides', [PAPER, {'reference': 'hold'}], ids=['paper', 'hold'])
def test_epoch_sized_stamps_give_the_torques_of_stamps_from_zero(overrides):
    commands, steps = _run(overrides, 0)
    assert len(commands) == len(stamps()) - 2
    torques = np.array(commands)
    assert np.ptp(torques, axis=0).min() > 1.0          # the arm is driven, not just held
    assert np.ptp([s[1] for s in steps], axis=0).max() > 0.005   # the reference moves
    assert _run(overrides, EPOCH) == (commands, steps)  # bit for bit
