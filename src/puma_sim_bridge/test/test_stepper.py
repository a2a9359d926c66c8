"""Tests of the simulator's stepping state machine (no ROS): lockstep, pause, reset, pacing."""

import math

import numpy as np
import pytest

from puma_sim_bridge.model import PumaModel
from puma_sim_bridge.stepper import Do, Pacer, Refused, Stepper, TimingWindow

PERIOD = 2_000_000   # ns: 500 Hz
S = 1_000_000_000    # ns per s of wall time
T0 = 10 * S          # an arbitrary steady wall time


def started(**kwargs):
    """Return a lockstep stepper that has published state 0 at wall time T0."""
    s = Stepper(3, PERIOD, **kwargs)
    assert s.watch(T0, ready=True) == Do.PUBLISH
    return s


def step(s, now=T0):
    """Answer the state out with a command; return the boundary's verdict."""
    assert s.command(now) == Do.STEP
    return s.boundary()


# -- the step sequence -----------------------------------------------------------------------

def test_first_state_waits_until_ready_then_each_command_steps_once():
    s = Stepper(3, PERIOD)
    assert s.k == 0 and s.stamp_ns == 0 and s.held
    for now in (T0, T0 + 5 * S):
        assert s.watch(now, ready=False) == Do.NOTHING
    assert s.watch(T0 + 5 * S, ready=True) == Do.PUBLISH
    assert s.watch(T0 + 5 * S, ready=True) == Do.NOTHING   # out once; no command yet
    for k in range(1, 4):
        assert s.command(T0 + 5 * S + k) == Do.STEP
        assert not s.held                   # the first command releases the brake
        assert s.boundary() == Do.PUBLISH
        assert (s.k, s.stamp_ns) == (k, k * PERIOD)
    assert (s.resends, s.pauses, s.ignored, s.rejected) == (0, 0, 0, 0)


@pytest.mark.parametrize('period', [0, -2_000_000, 0.002, 2e6])
def test_the_period_is_a_positive_integer_of_ns(period):
    with pytest.raises(ValueError, match='period_ns'):
        Stepper(3, period)


@pytest.mark.parametrize('values, reason', [
    ([1.0, 2.0], 'expected 3 efforts, got 2'), ([0.0, 0.0, 0.0, 0.0], 'got 4'),
    ([0.0, math.nan, 0.0], 'non-finite'), ([math.inf, 0.0, 0.0], 'non-finite'),
    ([], 'got 0')])
def test_invalid_commands_are_rejected_counted_and_step_nothing(values, reason):
    s = started()
    assert s.accept(values) is None
    assert reason in s.reason and s.rejected == 1 and s.k == 0
    tau = s.accept([1, 2.5, -3])
    np.testing.assert_array_equal(tau, [1.0, 2.5, -3.0])
    assert tau.dtype == float and s.rejected == 1


def test_a_late_command_steps_and_the_answer_to_its_resend_is_ignored():
    # Every state message is answered once (a re-sent state with the last command): the
    # late answer steps, the answer to the re-sent copy is stale. Stepping on it too would
    # apply every later command one period late.
    s = started()
    assert s.watch(T0 + 2 * S, ready=True) == Do.RESEND
    assert step(s, T0 + 2 * S + 1) == Do.PUBLISH    # the late answer to state 0
    assert s.command(T0 + 2 * S + 2) == Do.IGNORE    # the answer to its re-sent copy
    assert s.k == 1 and s.resends == 1 and s.ignored == 1
    assert step(s, T0 + 2 * S + 3) == Do.PUBLISH    # the answer to state 1
    assert s.k == 2


def test_a_lost_command_does_not_hold_up_the_next_state():
    # The answer to state 0 is lost: the answer to its copy steps, and the next command,
    # which differs from it, is state 1's answer: it steps too.
    s = started()
    first, second = np.array([1.0, 2.0, 3.0]), np.array([1.0, 2.0, 3.5])
    assert s.watch(T0 + 2 * S, ready=True) == Do.RESEND
    assert s.command(T0 + 2 * S + 1, first) == Do.STEP and s.boundary() == Do.PUBLISH
    assert s.command(T0 + 2 * S + 2, second) == Do.STEP and s.boundary() == Do.PUBLISH
    assert s.k == 2 and s.ignored == 0
    # A late answer equal to the one that stepped is its copy's answer.
    s = started()
    assert s.watch(T0 + 2 * S, ready=True) == Do.RESEND
    assert s.command(T0 + 2 * S + 1, first) == Do.STEP and s.boundary() == Do.PUBLISH
    assert s.command(T0 + 2 * S + 2, first.copy()) == Do.IGNORE
    assert s.command(T0 + 2 * S + 3, first.copy()) == Do.STEP   # no copies left: new


def test_several_resends_of_one_state_make_as_many_copies_answers():
    s = started()
    for i in range(1, 4):
        assert s.watch(T0 + 2 * i * S, ready=True) == Do.RESEND
    assert step(s, T0 + 7 * S) == Do.PUBLISH
    for i in range(3):
        assert s.command(T0 + 7 * S + 1 + i) == Do.IGNORE
    assert step(s, T0 + 8 * S) == Do.PUBLISH
    assert s.k == 2 and s.ignored == 3


# -- re-send ---------------------------------------------------------------------------------

def test_the_state_is_resent_after_the_timeout_without_a_command():
    s = started(resend_timeout=1.0)
    assert s.watch(T0 + S, ready=True) == Do.NOTHING           # exactly the timeout: not yet
    assert s.watch(T0 + S + 1, ready=True) == Do.RESEND
    assert s.resends == 1 and s.k == 0
    # The re-send restarts the clock; so does a command.
    assert s.watch(T0 + 2 * S, ready=True) == Do.NOTHING
    assert s.watch(T0 + 2 * S + 2, ready=True) == Do.RESEND
    assert step(s, T0 + 3 * S) == Do.PUBLISH
    assert s.watch(T0 + 4 * S, ready=True) == Do.NOTHING
    assert s.resends == 2


def test_an_infinite_resend_timeout_never_resends():
    s = started(resend_timeout=math.inf)
    assert s.watch(T0 + 10 ** 6 * S, ready=True) == Do.NOTHING


def test_the_first_state_is_re_sent_sooner_then_the_long_timeout_applies():
    # A run without loss waits long before a re-send, but the first command can be lost at
    # start-up (the controller's writer not matched yet): state 0 goes out again after 1 s.
    s = started(resend_timeout=60.0, first_resend_timeout=1.0)
    assert s.watch(T0 + S, ready=True) == Do.NOTHING
    assert s.watch(T0 + S + 1, ready=True) == Do.RESEND and s.k == 0
    assert s.command(T0 + S + 2) == Do.STEP and s.boundary() == Do.PUBLISH
    assert s.command(T0 + S + 3) == Do.IGNORE   # the answer to the copy
    assert s.watch(T0 + 30 * S, ready=True) == Do.NOTHING    # state 1: the long timeout
    assert s.watch(T0 + 62 * S, ready=True) == Do.RESEND and s.k == 1
    # Never later than the regular timeout.
    assert started(resend_timeout=0.5, first_resend_timeout=1.0).watch(
        T0 + S // 2 + 1, ready=True) == Do.RESEND


# -- pause -----------------------------------------------------------------------------------

@pytest.mark.parametrize('pause_at, k', [(0.006, 3), (0.005, 3), (0.006000001, 4),
                                         (1e-9, 1), (3, 1500)])
def test_pause_at_holds_the_first_state_stamped_at_or_after_it(pause_at, k):
    s = started(pause_at=pause_at)
    for i in range(1, k):
        assert step(s) == Do.PUBLISH, i
    assert step(s) == Do.PAUSE
    assert s.paused and s.pauses == 1 and s.k == k
    assert s.resume(T0 + 1) == f'resumed at t = {k * PERIOD * 1e-9:.6f} s'
    assert not s.paused
    for _ in range(5):                       # one pause per setting of pause_at
        assert step(s) == Do.PUBLISH
    assert s.pauses == 1


def test_while_paused_commands_are_ignored_counted_and_nothing_is_resent():
    s = started(pause_at=0.004)
    assert step(s) == Do.PUBLISH and step(s) == Do.PAUSE
    for i in range(1, 4):
        assert s.command(T0 + i) == Do.IGNORE
        assert s.ignored == i and s.k == 2
    assert s.watch(T0 + 100 * S, ready=True) == Do.NOTHING     # simulated time stands
    assert s.resends == 0
    s.resume(T0 + 100 * S)
    # The resend clock starts at the resume.
    assert s.watch(T0 + 100 * S + S, ready=True) == Do.NOTHING
    assert s.watch(T0 + 101 * S + 1, ready=True) == Do.RESEND
    assert step(s) == Do.PUBLISH and s.k == 3


def test_pause_service_pauses_at_the_next_boundary_and_refusals():
    s = started()
    with pytest.raises(Refused, match='not paused'):
        s.resume(T0)
    assert 'next step boundary' in s.pause()
    with pytest.raises(Refused, match='already pausing at the next step'):
        s.pause()
    assert step(s) == Do.PAUSE and s.k == 1
    with pytest.raises(Refused, match='already paused'):
        s.pause()
    s.resume(T0)
    with pytest.raises(Refused, match='not paused'):
        s.resume(T0)
    assert step(s) == Do.PUBLISH       # the request was used up by the pause


def test_a_pause_requested_before_the_first_state_holds_state_zero():
    s = Stepper(3, PERIOD)
    s.pause()
    assert s.watch(T0, ready=True) == Do.PAUSE
    assert s.watch(T0 + 5 * S, ready=True) == Do.NOTHING
    assert s.resume(T0) == 'resumed at t = 0.000000 s'
    assert step(s) == Do.PUBLISH


@pytest.mark.parametrize('bad, why', [(-1.0, '>= 0'), (math.nan, '>= 0'), (math.inf, '>= 0'),
                                      ('soon', '>= 0'), (True, '>= 0'), (None, '>= 0')])
def test_pause_at_refuses_what_is_not_a_time(bad, why):
    s = started()
    with pytest.raises(ValueError, match=why):
        s.set_pause_at(bad)
    with pytest.raises(ValueError, match=why):
        Stepper(3, PERIOD, pause_at=bad)


def test_pause_at_must_lie_ahead_and_can_be_reset_or_cancelled():
    s = started(pause_at=0.004)
    assert step(s) == Do.PUBLISH and step(s) == Do.PAUSE       # held: 4 ms
    for past in (0.004, 0.002, 0.0040000000001):
        with pytest.raises(ValueError, match='not ahead of the simulated time 0.004000 s'):
            s.set_pause_at(past)
    s.set_pause_at(1)                    # int seconds
    s.set_pause_at(0.008)                # the newest setting counts
    s.resume(T0)
    assert step(s) == Do.PUBLISH and step(s) == Do.PAUSE and s.k == 4
    s.set_pause_at(0.012)
    s.set_pause_at(0.0)                  # 0: never
    s.resume(T0)
    for _ in range(10):
        assert step(s) == Do.PUBLISH


def test_real_time_cannot_pause():
    s = Stepper(3, PERIOD, lockstep=False)
    with pytest.raises(Refused, match='lockstep'):
        s.pause()
    with pytest.raises(ValueError, match='lockstep'):
        s.set_pause_at(5.0)
    with pytest.raises(ValueError, match='lockstep'):
        Stepper(3, PERIOD, lockstep=False, pause_at=5.0)
    s.set_pause_at(0.0)                  # "never" is fine in any mode


# -- reset -----------------------------------------------------------------------------------

def test_reset_while_a_state_is_out_replaces_the_next_step():
    s = started()
    assert step(s) == Do.PUBLISH
    assert s.request_reset('request') == Do.RESET_LATER
    assert s.k == 1 and not s.held
    # The command answering state 1 is consumed by the reset: time goes on one period.
    assert s.command(T0 + 1) == Do.RESET_STEP
    assert s.take_reset() == 'request' and s.take_reset() is None
    assert s.k == 2 and s.held                       # braked again
    assert s.boundary() == Do.PUBLISH
    assert step(s) == Do.PUBLISH and s.k == 3 and not s.held


def test_a_pending_reset_nobody_answers_takes_the_step_at_the_resend_timeout():
    s = started()
    assert s.request_reset(1) == Do.RESET_LATER
    assert s.watch(T0 + S + 1, ready=True) == Do.RESET_STEP
    assert s.take_reset() == 1 and s.k == 1 and s.resends == 0
    assert s.boundary() == Do.PUBLISH
    assert s.watch(T0 + S + 2, ready=True) == Do.NOTHING     # the clock restarted
    # A late answer to the replaced state is stale; the next answers the reset state.
    assert s.command(T0 + S + 3) == Do.IGNORE and s.k == 1
    assert s.command(T0 + S + 4) == Do.STEP and s.k == 2


def test_a_pending_reset_can_step_into_a_pause():
    s = started(pause_at=0.002)
    s.request_reset('r')
    assert s.command(T0) == Do.RESET_STEP and s.take_reset() == 'r'
    assert s.boundary() == Do.PAUSE and s.k == 1


def test_reset_while_paused_replaces_the_held_state_with_the_same_stamp():
    s = started(pause_at=0.004)
    assert step(s) == Do.PUBLISH and step(s) == Do.PAUSE and not s.held
    assert s.request_reset('r') == Do.RESET_NOW
    assert s.take_reset() is None                    # applied at once: nothing pending
    assert s.k == 2 and s.held and s.paused
    assert s.resume(T0) == 'resumed at t = 0.004000 s'
    assert step(s) == Do.PUBLISH and s.k == 3


def test_reset_before_the_first_state_is_applied_at_once():
    s = Stepper(3, PERIOD)
    assert s.request_reset('r') == Do.RESET_NOW and s.k == 0
    assert s.watch(T0, ready=True) == Do.PUBLISH


def test_without_hold_at_start_a_reset_leaves_the_brake_off():
    s = started(hold_at_start=False)
    assert not s.held
    s.request_reset('r')
    assert s.command(T0) == Do.RESET_STEP and not s.held


# -- real time -------------------------------------------------------------------------------

def test_real_time_applies_fresh_commands_and_zero_torque_after_the_timeout():
    s = Stepper(3, PERIOD, lockstep=False, command_timeout=0.01)
    assert s.realtime_step(T0) == Do.BRAKED                 # no command yet: braked
    assert s.timeouts == 0 and s.held and s.k == 1
    assert s.command(T0) == Do.TAKE
    assert s.realtime_step(T0 + S // 100) == Do.STEP        # exactly the timeout: fresh
    assert not s.held
    assert s.realtime_step(T0 + S // 100 + 1) == Do.TIMEOUT
    assert s.timeouts == 1 and s.k == 3
    # A reset brakes the arm again until a new command: braked, not timed out.
    assert s.request_reset('r') == Do.RESET_NOW and s.k == 3
    assert s.realtime_step(T0 + S) == Do.BRAKED and s.timeouts == 1
    s.command(T0 + S)
    assert s.realtime_step(T0 + S + 1) == Do.STEP


def test_real_time_without_hold_at_start_times_out_before_the_first_command():
    s = Stepper(3, PERIOD, lockstep=False, hold_at_start=False)
    assert s.realtime_step(T0) == Do.TIMEOUT and s.timeouts == 1


def test_pacer_spaces_periods_and_does_not_catch_up_after_an_overrun():
    p = Pacer(PERIOD, 0.5 * S, T0)
    assert not p.published(T0 + 100)
    assert p.delay(T0 + 500_000) == 1_500_000
    assert not p.published(T0 + PERIOD)
    assert p.delay(T0 + 5 * PERIOD) == 0 and p.overruns == 1   # late: the schedule restarts
    assert not p.published(T0 + 5 * PERIOD)
    assert p.delay(T0 + 5 * PERIOD + 1) == PERIOD - 1
    reports = [p.published(T0 + i * PERIOD) for i in range(6, 600)]
    assert sum(reports) == 2 and p.overruns == 1     # at 0.5 s and 1 s


def test_timing_window_latency_late_states_and_intervals():
    t = TimingWindow(T0)
    t.on_publish(T0)
    t.on_step()                      # nobody commands yet: not late
    assert (t.answered, t.late) == (0, 0)
    t.on_command(T0 + 300_000)
    t.on_step()
    t.on_publish(T0 + PERIOD)
    t.on_step()                      # unanswered: late
    t.on_command(T0 + PERIOD + 2_500_000)   # taken as the answer of the state out
    t.on_command(T0 + PERIOD + 2_600_000)   # answers nothing new
    assert (t.commands, t.answered, t.late) == (3, 1, 1)
    assert t.latency == pytest.approx([0.0003, 0.0025], abs=1e-15)
    assert t.intervals == pytest.approx([0.002], abs=1e-15)
    t.new_window(T0 + S)
    assert (t.window_start, t.latency, t.intervals) == (T0 + S, [], [])


# -- with the model, as the node drives it ---------------------------------------------------

class Sim:
    """The node's lockstep path around a PumaModel, recording what it would publish."""

    def __init__(self, **kwargs):
        self.model = PumaModel()
        self.stepper = Stepper(3, PERIOD, **kwargs)
        self.model.reset((0.0, 0.0, 0.0))
        self.out = []
        self._emit(self.stepper.watch(T0, ready=True))

    def _emit(self, do):
        if do == Do.PUBLISH:
            m = self.model
            effort = m.bias_torque() if self.stepper.held else m.applied_torque()
            self.out.append((self.stepper.stamp_ns, tuple(m.measured_position()),
                             tuple(effort)))

    def command(self, tau):
        do = self.stepper.command(T0)
        if do == Do.STEP:
            self.model.advance(tau, 4)
        elif do == Do.RESET_STEP:
            self.model.reset(*self.stepper.take_reset())
        else:
            return do
        self._emit(self.stepper.boundary())
        return do

    def resume(self):
        self.stepper.resume(T0)
        self._emit(Do.PUBLISH)

    def close(self):
        self.model.close()


def _drive(sim, n, at_pause=None):
    """Answer each state with the holding torque plus a push; act once at a pause."""
    tau = None
    for _ in range(n):
        if sim.stepper.paused:
            if at_pause:
                at_pause(sim)
            sim.resume()
        tau = np.asarray(sim.out[-1][2]) + np.array([10.0, 5.0, 2.0])
        assert sim.command(tau) in (Do.STEP, Do.RESET_STEP)
    return sim.out


def test_a_pause_leaves_the_run_bit_identical():
    plain, paused = Sim(), Sim(pause_at=0.01)
    try:
        assert _drive(paused, 20) == _drive(plain, 20)
        assert paused.stepper.pauses == 1
    finally:
        plain.close()
        paused.close()


def test_a_payload_change_while_paused_takes_effect_from_the_held_step():
    plain, changed = Sim(), Sim(pause_at=0.01)
    try:
        a = _drive(plain, 20)
        b = _drive(changed, 20, at_pause=lambda sim: sim.model.set_payload(0.0))
        k = 5   # the held state (10 ms) was computed with the old payload; the next is not
        assert b[:k + 1] == a[:k + 1]
        assert all(x[1] != y[1] for x, y in zip(a[k + 1:], b[k + 1:]))
    finally:
        plain.close()
        changed.close()


def test_a_reset_while_paused_is_the_held_state_at_the_same_stamp():
    sim = Sim(pause_at=0.01)
    holding = []

    def reset(s):
        assert s.stepper.request_reset(None) == Do.RESET_NOW
        s.model.reset((0.1, 0.2, -0.3))
        holding.append(s.model.bias_torque())
    try:
        out = _drive(sim, 8, at_pause=reset)
        assert [o[0] for o in out] == [k * PERIOD for k in range(9)]
        np.testing.assert_allclose(out[5][1], [0.1, 0.2, -0.3], atol=1e-5)
        np.testing.assert_array_equal(out[5][2], holding[0])    # braked at the new pose
    finally:
        sim.close()
