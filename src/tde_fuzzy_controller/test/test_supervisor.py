"""Tests of the input supervision state machine (no ROS): checks, hold, FAULT, recovery."""

import array
import math
import threading

import numpy as np
import pytest

from tde_fuzzy_controller.core.stamps import NS
from tde_fuzzy_controller.ros.parameters import build_settings, PARAMETERS
from tde_fuzzy_controller.core.supervisor import (FAULT, HOLDING, RUNNING, Supervisor,
                                                  SupervisorConfig, Verdict, WAITING,
                                                  WATCHDOG_PERIOD)

JOINTS = ('waist', 'shoulder', 'elbow')
L = 0.002
CFG = SupervisorConfig()
NAN = float('nan')


class Feed:
    """Drive a Supervisor like the node does: one sample per control period (``t`` in s)."""

    def __init__(self, config=CFG, joints=JOINTS):
        self.sup = Supervisor(joints)
        self.config = config
        self.t = 0.0
        self.now = 100.0   # steady wall time, s

    def send(self, position, names=JOINTS, velocity=(), effort=(), t=None, now=None,
             config=None):
        self.t = self.t + L if t is None else t
        self.now = self.now + L if now is None else now
        return self.sup.check(list(names), array.array('d', position),
                              array.array('d', velocity), array.array('d', effort),
                              round(self.t * NS), self.now, config or self.config, L)

    def watchdog(self, now, config=None):
        self.now = now
        return self.sup.watchdog(now, config or self.config)


def _running(config=CFG):
    feed = Feed(config)
    assert feed.send([0.0, 0.0, 0.0], t=0.0) == Verdict.ACTIVATE
    assert feed.sup.mode == RUNNING
    return feed


@pytest.mark.node  # the built message
def test_modes_are_numbered_like_the_controller_state_message():
    from tde_msgs.msg import ControllerState as S
    assert (WAITING, RUNNING, FAULT, HOLDING) == \
        (S.STATUS_WAITING, S.STATUS_RUNNING, S.STATUS_FAULT, S.STATUS_HOLDING)


def test_first_valid_sample_activates_and_then_samples_step():
    feed = Feed()
    assert feed.sup.mode == WAITING
    assert feed.send([0.1, 0.2, 0.3], t=0.0) == Verdict.ACTIVATE
    np.testing.assert_array_equal(feed.sup.q, [0.1, 0.2, 0.3])
    assert feed.sup.dt == L
    assert feed.send([0.101, 0.2, 0.299]) == Verdict.STEP
    np.testing.assert_array_equal(feed.sup.q, [0.101, 0.2, 0.299])
    assert feed.sup.dt == pytest.approx(L)
    assert feed.sup.reason == ''


def test_reordered_and_extra_names_are_mapped_by_name_with_a_cached_index():
    feed = _running()
    names = ['gripper', 'elbow', 'waist', 'shoulder']
    assert feed.send([9.0, 0.003, 0.001, 0.002], names=names) == Verdict.STEP
    np.testing.assert_array_equal(feed.sup.q, [0.001, 0.002, 0.003])
    index = feed.sup.index
    assert index == (2, 3, 1)
    # The same names in a new list: the cached index is reused (the very same tuple).
    assert feed.send([NAN, 0.003, 0.001, 0.002], names=list(names)) == Verdict.STEP
    assert feed.sup.index is index
    # Another order again: re-mapped.
    assert feed.send([0.001, 0.002, 0.003], names=JOINTS) == Verdict.STEP
    assert feed.sup.index == (0, 1, 2)


@pytest.mark.parametrize('kwargs, match', [
    ({'position': [0.0, NAN, 0.0]}, 'non-finite position of shoulder'),
    ({'position': [0.0, 0.0, math.inf]}, 'non-finite position of elbow'),
    ({'position': [0.0, 0.0]}, '3 names but 2 positions'),
    ({'position': [0.0, 0.0], 'names': ('waist', 'shoulder')}, r"lacks \['elbow'\]"),
    ({'position': [0.0, 0.0, 0.0, 0.0], 'names': JOINTS + ('waist',)}, 'duplicate'),
    ({'velocity': [0.0, 0.0]}, '2 velocities'),
    ({'effort': [0.0]}, '1 efforts'),
    ({'position': [0.5, 0.0, 0.0]}, 'waist moved 0.5 rad'),
], ids=['nan', 'inf', 'short-positions', 'missing-joint', 'duplicate-name',
        'short-velocity', 'short-effort', 'position-jump'])
def test_rejected_sample_is_held_while_running(kwargs, match):
    feed = _running()
    position = kwargs.pop('position', [0.0, 0.0, 0.0])
    assert feed.send(position, **kwargs) == Verdict.HOLD
    assert 'holding the last valid torque (1/5)' in feed.sup.reason
    assert re_search(match, feed.sup.reason)
    assert feed.sup.rejected == 1
    assert feed.sup.mode == RUNNING
    # The next good sample steps again, with dt from the last valid sample.
    assert feed.send([0.0, 0.0, 0.0]) == Verdict.STEP
    assert feed.sup.dt == pytest.approx(2 * L)


def re_search(pattern, text):
    import re
    return re.search(pattern, text) is not None


def test_rejected_sample_before_activation_commands_nothing():
    feed = Feed()
    assert feed.send([0.0, NAN, 0.0], t=0.0) == Verdict.IGNORE
    assert feed.sup.mode == WAITING
    assert 'waiting for a valid joint state' in feed.sup.reason
    assert feed.sup.rejected == 1
    assert not feed.watchdog(1e6)   # nothing commanded yet: no watchdog either
    assert feed.send([0.0, 0.0, 0.0]) == Verdict.ACTIVATE


def test_velocity_and_effort_of_the_right_length_are_accepted():
    feed = _running()
    assert feed.send([0.0, 0.0, 0.0], velocity=[0.0] * 3, effort=[1.0] * 3) == Verdict.STEP


def test_position_jump_bound_is_max_velocity_times_dt_plus_two_tolerances():
    feed = _running()
    bound = 6.0 * L + 2 * 0.001
    assert feed.send([bound * 0.999, 0.0, 0.0]) == Verdict.STEP
    assert feed.send([bound * 0.999 + bound * 1.001, 0.0, 0.0]) == Verdict.HOLD
    # After a held sample the bound grows with the time since the last valid sample.
    bound2 = 6.0 * 2 * L + 2 * 0.001
    assert feed.send([bound * 0.999 + bound2 * 0.999, 0.0, 0.0]) == Verdict.STEP


def test_max_joint_velocity_is_per_joint():
    config = SupervisorConfig(max_joint_velocity=(6.0, 6.0, 1.0))
    feed = _running(config)
    assert feed.send([0.0, 0.0, 0.005]) == Verdict.HOLD   # 1 rad/s: bound 0.004 rad
    assert 'elbow moved' in feed.sup.reason
    assert feed.send([0.005, 0.0, 0.0]) == Verdict.STEP


def test_stamp_checks_repeat_decimate_and_backwards():
    feed = _running()
    assert feed.send([0.0, 0.0, 0.0], t=0.002) == Verdict.STEP
    assert feed.send([0.0, 0.0, 0.0], t=0.002) == Verdict.REPEAT   # same stamp
    assert feed.send([0.0, 0.0, 0.0], t=0.003) == Verdict.SKIP     # 1 kHz: decimated
    assert feed.send([0.0, 0.0, 0.0], t=0.001) == Verdict.HOLD     # backwards
    assert 'stamp not after the last valid sample (0.001000 s before)' in feed.sup.reason
    # A repeat of the rejected sample is answered again (the held torque), not counted.
    assert feed.send([0.0, 0.0, 0.0], t=0.001) == Verdict.REPEAT
    assert feed.sup.rejected == 1
    assert feed.send([0.0, 0.0, 0.0], t=0.004) == Verdict.STEP


def test_hold_for_hold_steps_then_fault_with_the_safe_torque():
    feed = _running()
    verdicts = [feed.send([0.0, NAN, 0.0]) for _ in range(6)]
    assert verdicts == [Verdict.HOLD] * 5 + [Verdict.SAFE]
    assert feed.sup.mode == FAULT
    assert feed.sup.reason.startswith('FAULT, zero torque: 6 invalid joint states in a row')
    assert 'non-finite position of shoulder' in feed.sup.reason
    # In FAULT the reason tells the latest problem.
    assert feed.send([0.0, 0.0, NAN]) == Verdict.SAFE
    assert 'invalid joint state: non-finite position of elbow' in feed.sup.reason
    assert feed.sup.rejected == 7


def test_zero_hold_steps_faults_at_once_and_the_reason_names_the_held_torque():
    config = SupervisorConfig(hold_steps=0, fault_effort='hold')
    feed = _running(config)
    assert feed.send([0.0, NAN, 0.0]) == Verdict.SAFE
    assert feed.sup.reason.startswith('FAULT, last valid torque held')


def test_auto_recovery_after_recovery_samples_consistent_samples():
    feed = _running()
    for _ in range(6):
        feed.send([0.0, NAN, 0.0])
    assert feed.sup.mode == FAULT
    assert feed.send([0.01, 0.0, 0.0]) == Verdict.SAFE
    assert 'recovery: 1/3' in feed.sup.reason
    assert feed.send([0.011, 0.0, 0.0]) == Verdict.SAFE
    assert 'recovery: 2/3' in feed.sup.reason
    assert feed.send([0.012, 0.0, 0.0]) == Verdict.ACTIVATE
    assert feed.sup.mode == RUNNING and feed.sup.reason == ''
    np.testing.assert_array_equal(feed.sup.q, [0.012, 0.0, 0.0])
    assert feed.sup.dt == L   # a fresh activation: one control period
    assert feed.send([0.012, 0.0, 0.0]) == Verdict.STEP


def test_recovery_restarts_on_an_inconsistent_or_invalid_sample():
    feed = _running()
    for _ in range(6):
        feed.send([0.0, NAN, 0.0])
    assert feed.send([0.0, 0.0, 0.0]) == Verdict.SAFE
    assert feed.send([0.0, 0.0, 0.0]) == Verdict.SAFE          # 2/3
    assert feed.send([0.5, 0.0, 0.0]) == Verdict.SAFE          # jump: starts anew, 1/3
    assert 'recovery: 1/3' in feed.sup.reason
    assert feed.send([0.5, 0.0, 0.0]) == Verdict.SAFE          # 2/3
    assert feed.send([0.5, NAN, 0.0]) == Verdict.SAFE          # invalid: 0/3
    assert 'recovery: 0/3' in feed.sup.reason
    assert [feed.send([0.5, 0.0, 0.0]) for _ in range(3)] == \
        [Verdict.SAFE, Verdict.SAFE, Verdict.ACTIVATE]


def test_without_auto_recover_only_a_rearm_ends_the_fault():
    config = SupervisorConfig(auto_recover=False)
    feed = _running(config)
    for _ in range(6):
        feed.send([0.0, NAN, 0.0])
    assert all(feed.send([0.0, 0.0, 0.0]) == Verdict.SAFE for _ in range(20))
    assert 'call ~/reset' in feed.sup.reason
    message = feed.sup.request_rearm()
    assert 'cleared' in message and 'next valid joint state' in message
    # An invalid sample does not re-activate; the request waits for a valid one.
    assert feed.send([0.0, NAN, 0.0]) == Verdict.SAFE
    # A jump does not matter: re-arming starts from wherever the arm is.
    assert feed.send([0.7, 0.0, 0.0]) == Verdict.ACTIVATE
    np.testing.assert_array_equal(feed.sup.q, [0.7, 0.0, 0.0])


def test_rearm_while_running_forces_a_reactivation():
    feed = _running()
    assert 'running' in feed.sup.request_rearm()
    assert feed.send([0.3, 0.0, 0.0]) == Verdict.ACTIVATE   # no jump check: fresh start
    assert feed.send([0.3, 0.0, 0.0]) == Verdict.STEP


def test_rearm_from_another_thread_is_picked_up_by_the_control_thread():
    feed = _running()
    thread = threading.Thread(target=feed.sup.request_rearm)
    thread.start()
    thread.join()
    assert feed.send([0.0, 0.0, 0.0]) == Verdict.ACTIVATE


def test_stamp_gap_beyond_state_timeout_is_an_outage_then_recovery():
    feed = _running()
    assert feed.send([0.0, 0.0, 0.0], t=0.5) == Verdict.SAFE
    assert feed.sup.mode == FAULT
    assert 'stamp jumped 0.500 s forward' in feed.sup.reason
    assert 'recovery: 1/3' in feed.sup.reason   # the returning sample is the first
    assert feed.send([0.0, 0.0, 0.0]) == Verdict.SAFE
    assert feed.send([0.0, 0.0, 0.0]) == Verdict.ACTIVATE


def test_recovery_samples_one_reactivates_on_the_returning_sample():
    feed = _running(SupervisorConfig(recovery_samples=1))
    assert feed.send([0.0, 0.0, 0.0], t=0.5) == Verdict.ACTIVATE


def test_faster_stream_is_decimated_in_fault_too():
    feed = _running()
    for _ in range(6):
        feed.send([0.0, NAN, 0.0])
    assert feed.send([0.0, 0.0, 0.0]) == Verdict.SAFE
    assert feed.send([0.0, 0.0, 0.0], t=feed.t + 0.001) == Verdict.SKIP
    assert 'recovery: 1/3' in feed.sup.reason


def test_watchdog_faults_after_state_timeout_and_repeats_only_while_silent():
    feed = _running()
    start = feed.now
    assert not feed.watchdog(start + 0.09)
    assert feed.sup.mode == RUNNING
    assert feed.watchdog(start + 0.11)               # enters FAULT: publish at once
    assert feed.sup.mode == FAULT
    assert 'no joint_states for 0.110 s' in feed.sup.reason
    assert feed.watchdog(start + 0.12)               # still silent: publish again
    assert 'no joint_states for 0.120 s' in feed.sup.reason
    # Data back: the control path answers it, the timer keeps quiet.
    assert feed.send([0.0, 0.0, 0.0], t=0.3, now=start + 0.125) == Verdict.SAFE
    assert not feed.watchdog(start + 0.125 + 0.5 * WATCHDOG_PERIOD)
    assert feed.send([0.0, 0.0, 0.0], now=start + 0.127) == Verdict.SAFE
    assert feed.send([0.0, 0.0, 0.0], now=start + 0.129) == Verdict.ACTIVATE
    assert not feed.watchdog(start + 0.13)


def test_watchdog_counts_only_valid_samples():
    feed = _running()
    start = feed.now
    for k in range(60):   # 120 ms of invalid samples: held 5, then FAULT
        feed.send([0.0, NAN, 0.0], now=start + (k + 1) * L)
    assert feed.sup.mode == FAULT
    # Invalid samples still arrive: the control path answers them, not the timer.
    assert not feed.watchdog(feed.now + 0.001)
    # They stop: the timer publishes, and says what is missing.
    assert feed.watchdog(feed.now + 0.2)
    assert 'no joint_states for' in feed.sup.reason


def test_watchdog_in_hold_enters_fault_when_the_timeout_passes():
    feed = _running(SupervisorConfig(hold_steps=1000))
    start = feed.now
    feed.send([0.0, NAN, 0.0], now=start + 0.05)
    assert feed.watchdog(start + 0.101)
    assert 'no valid joint_states for 0.101 s' in feed.sup.reason


def test_an_outage_during_recovery_restarts_it():
    feed = _running()
    assert feed.watchdog(feed.now + 0.2)
    feed.send([0.0, 0.0, 0.0], t=1.0, now=feed.now + 0.01)
    feed.send([0.0, 0.0, 0.0], now=feed.now + 0.01)   # 2/3
    assert feed.watchdog(feed.now + 0.2)             # silent again
    assert 'recovery: 0/3' in feed.sup.reason


def test_fail_enters_fault_and_recovers_like_any_fault():
    feed = _running()
    feed.sup.fail('non-finite torque computed', CFG)
    assert feed.sup.mode == FAULT
    assert 'non-finite torque computed' in feed.sup.reason
    assert [feed.send([0.0, 0.0, 0.0]) for _ in range(3)] == \
        [Verdict.SAFE, Verdict.SAFE, Verdict.ACTIVATE]


def test_settings_changes_apply_at_the_next_sample():
    feed = _running()
    assert feed.send([0.0, NAN, 0.0]) == Verdict.HOLD
    assert feed.send([0.0, NAN, 0.0], config=SupervisorConfig(hold_steps=1)) == Verdict.SAFE


def test_normal_path_allocates_no_numpy_arrays():
    feed = _running()
    q = feed.sup.q
    for k in range(10):
        assert feed.send([1e-4 * k, 0.0, 0.0]) == Verdict.STEP
    assert feed.sup.q is q   # written in place


# -- parameters ------------------------------------------------------------------------------

def _values(**changes):
    from tde_fuzzy_controller.fuzzy import FisConfig
    from tde_fuzzy_controller.ros.fis_parameters import fis_parameters
    values = {name: spec.default for name, spec in PARAMETERS.items()}
    values.update({name: v[0] for name, v in fis_parameters(FisConfig.paper()).items()})
    values.update(changes)
    return values


def test_defaults_build_the_documented_supervision():
    s = build_settings(_values()).supervision
    assert s == SupervisorConfig()
    assert s.max_joint_velocity == (6.0, 6.0, 6.0)
    assert (s.hold_steps, s.fault_effort, s.auto_recover, s.recovery_samples,
            s.state_timeout) == (5, 'zero', True, 3, 0.1)
    assert build_settings(_values()).setup.anti_windup is True
    assert build_settings(_values(anti_windup=False)).setup.anti_windup is False


@pytest.mark.parametrize('name, value, match', [
    ('max_joint_velocity', [6.0, 6.0], r'max_joint_velocity: expected 3'),
    ('max_joint_velocity', [6.0, 0.0, 6.0], r'max_joint_velocity\[1\] = 0.0: must be'),
    ('max_joint_velocity', [6.0, NAN, 6.0], r'max_joint_velocity\[1\]'),
    ('position_tolerance', -0.001, 'position_tolerance'),
    ('position_tolerance', math.inf, 'position_tolerance'),
    ('hold_steps', -1, 'hold_steps'),
    ('hold_steps', 2.5, 'hold_steps'),
    ('hold_steps', True, 'hold_steps'),
    ('fault_effort', 'brake', 'fault_effort'),
    ('auto_recover', 'yes', 'auto_recover'),
    ('recovery_samples', 0, 'recovery_samples'),
    ('state_timeout', 0.0, 'state_timeout'),
    ('state_timeout', NAN, 'state_timeout'),
    ('anti_windup', 1, 'anti_windup'),
], ids=lambda x: str(x))
def test_invalid_supervision_parameters_are_rejected_naming_the_parameter(name, value, match):
    with pytest.raises(ValueError, match=match):
        build_settings(_values(**{name: value}))


def test_every_new_parameter_is_described_with_constraints():
    for name in ('max_joint_velocity', 'position_tolerance', 'hold_steps', 'fault_effort',
                 'auto_recover', 'recovery_samples', 'state_timeout', 'anti_windup'):
        spec = PARAMETERS[name]
        assert spec.description and spec.constraints and not spec.read_only, name
