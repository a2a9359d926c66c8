"""
When the simulator steps and publishes, ROS-free: lockstep, pause, reset, re-send, pacing.

:class:`Stepper` is the state machine of the ``puma_sim`` node: the node hands it every
event (a command, a tick of its watch timer, a service call, a ``pause_at`` setting) with
the steady wall time in integer ns, and the stepper says what to do (a :class:`Do`); the
node does it to the model and turns it into publishes and service responses. Kept apart
from the node so that every rule below is unit-testable without ROS, the way the
controller's supervisor is. Not thread-safe: the node calls it under its lock.

Time: the state of step ``k`` is stamped ``k * period_ns`` of simulated time. Every step and
every reset that takes the place of a step adds one; a reset applied while nothing waits
for an answer (before the first state, while paused, in real time) does not.

Lockstep (the rules of the node's docstring, here in one place):

- the first state goes out once the node is started and matched both ways; each valid
  command then steps once and the next state goes out (:meth:`Stepper.command`, then
  :meth:`Stepper.boundary`);
- no command for ``resend_timeout`` s after a state went out: the state goes out again,
  unchanged (RESEND), or, with a reset pending, the reset takes the step (nobody answers);
- every state message sent is answered once: the controller answers a re-sent state with
  its last command. So after a re-send the first command steps, and a command equal to it
  that follows is the answer to a re-sent copy: ignored (counted), as many as there were
  copies; a different command is the next state's answer (the first answer was lost).
  Otherwise a slow controller's late answer and the answer to the re-send would step twice,
  and every later command would be applied one state late (an extra period of delay): a
  re-send is a wall-time event, so a lockstep run on a loaded machine would not be
  deterministic. The answers to a state a reset replaced are ignored whatever they hold;
- a reset while a state is out waits for the command answering it and replaces that step
  (every command still answers the state it was computed from); otherwise it is applied
  at once, and a held (paused) state is replaced with the same stamp;
- a pause comes at a step boundary: the state is computed but held back until
  :meth:`Stepper.resume`. ``pause_at`` holds the first state stamped at or after it, once
  per setting; :meth:`Stepper.pause` the next one. While paused commands are ignored
  (counted: they answer no state of ours) and nothing is re-sent.

Real time: each period the newest command is applied if it is at most ``command_timeout``
s old, else zero torque (counted), unless the brake still holds the arm from the start or a
reset (:meth:`Stepper.realtime_step`); :class:`Pacer` spaces the periods on the wall clock
and :class:`TimingWindow` keeps the latency bookkeeping of ``~/timing``.

The brake (``hold_at_start``): until the first command after the start or a reset the arm
is held at rest, and the effort reported is the holding torque (``held``).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

__all__ = ['Do', 'Pacer', 'Refused', 'Stepper', 'TimingWindow']


class Do:
    """What the node does after an event (plain ints, compared on the control path)."""

    NOTHING = 0      # no output
    STEP = 1         # advance one period (the command; braked in real time: BRAKED)
    RESET_STEP = 2   # apply take_reset() in place of a step (time goes on one period)
    PUBLISH = 3      # publish the current state
    PAUSE = 4        # hold the current state back, announce the pause
    RESEND = 5       # publish the current state again, unchanged
    IGNORE = 6       # a command while paused: counted in ``ignored``, not applied
    TAKE = 7         # real time: keep the command as the newest, for the next period
    RESET_NOW = 8    # apply the reset at once, same step (no time passes)
    RESET_LATER = 9  # the reset is pending: it takes the next step (RESET_STEP)
    BRAKED = 10      # real time: one period passes with the arm still braked
    TIMEOUT = 11     # real time: no fresh command, one period of zero torque (counted)


class Refused(ValueError):
    """A request that cannot be done now; the message says why (the service's answer)."""


def _seconds_to_ns(value: float) -> float:
    # float ns: an infinite timeout (never) stays comparable with int differences.
    return float(value) * 1e9


class Stepper:
    """
    Step index, pause, pending reset and brake of the simulator; see the module docstring.

    ``period_ns`` is the control period, ns of simulated time; ``resend_timeout`` and
    ``command_timeout`` are wall times, s; ``first_resend_timeout`` (s, None: the same) is
    the re-send timeout of state 0 before any command has stepped, the shorter of the two
    applying (at start-up a command can be lost while discovery is not complete both ways);
    ``pause_at`` is the initial ``pause_at``, s (0:
    never; ValueError as for :meth:`set_pause_at`). Wall times passed in (``now``) are
    steady ns, e.g. ``time.monotonic_ns()``.

    Counters: ``k`` (the current step: also the steps taken), ``rejected`` (invalid
    commands), ``resends``, ``timeouts`` (real-time periods of zero torque), ``pauses``,
    ``ignored`` (commands while paused, answers to re-sent copies or to a replaced state).
    """

    def __init__(self, n_joints: int, period_ns: int, *, lockstep: bool = True,
                 resend_timeout: float = 1.0, command_timeout: float = 0.01,
                 hold_at_start: bool = True, pause_at: Any = 0.0,
                 first_resend_timeout: float | None = None):
        if not (isinstance(period_ns, int) and period_ns > 0):
            raise ValueError(f'period_ns = {period_ns!r}: must be an integer > 0')
        self.n_joints = int(n_joints)
        self.period_ns = period_ns
        self.lockstep = bool(lockstep)
        self.hold_at_start = bool(hold_at_start)
        self._resend_ns = _seconds_to_ns(resend_timeout)
        # State 0 before any command: a start-up loss (discovery), not a stall; the shorter
        # of the two timeouts applies.
        self._first_resend_ns = self._resend_ns if first_resend_timeout is None else \
            min(self._resend_ns, _seconds_to_ns(first_resend_timeout))
        self._command_ns = _seconds_to_ns(command_timeout)
        self.k = 0
        self.held = self.hold_at_start  # the brake holds the arm (until the first command)
        self.paused = False
        self.reason = ''                # why the last command was rejected
        self.rejected = self.resends = self.timeouts = self.pauses = self.ignored = 0
        self._published = False         # lockstep: the first state has gone out
        self._pause_requested = False   # pause(): at the next boundary
        self._pause_ns = self.pause_target(pause_at, -1)   # None: no pause set
        self._pending_reset: Any = None
        self._last_command: int | None = None   # wall ns of the last valid command
        self._out = 0      # messages of the current state sent, none answered yet
        self._copies = 0   # answers to come to re-sent copies of the last stepped state
        self._stepped: np.ndarray | None = None   # the command that stepped it
        self._orphans = 0  # answers still to come to a state a reset replaced

    @property
    def stamp_ns(self) -> int:
        """Return the stamp of the current step, ns of simulated time."""
        return self.k * self.period_ns

    # -- commands ---------------------------------------------------------------------------

    def accept(self, values: Sequence[float]) -> np.ndarray | None:
        """Return a command's efforts as an array, or None if invalid (counted, ``reason``)."""
        data = np.asarray(values, dtype=float)
        if data.shape != (self.n_joints,):
            self.reason = f'expected {self.n_joints} efforts, got {data.size}'
        elif not np.isfinite(data).all():
            self.reason = 'non-finite effort'
        else:
            return data
        self.rejected += 1
        return None

    def command(self, now: int, tau: np.ndarray | None = None) -> int:
        """
        Take a valid command ``tau`` that came at wall time ``now``; return what to do.

        STEP, RESET_STEP, IGNORE or TAKE; ``tau`` None is taken as equal to the last stepped
        command. After STEP (advance with the command) or RESET_STEP the node calls
        :meth:`boundary`.
        """
        self._last_command = now
        if not self.lockstep:
            return Do.TAKE
        if self._orphans:
            self._orphans -= 1      # it answers the state a reset replaced
            self.ignored += 1
            return Do.IGNORE
        if self._copies:
            if tau is None or self._stepped is None or np.array_equal(tau, self._stepped):
                self._copies -= 1   # the answer to a re-sent copy of the last stepped state
                self.ignored += 1
                return Do.IGNORE
            self._copies = 0        # the first answer was lost: this one is new
        if self.paused:
            # The held state has not gone out: this command answers none of ours.
            self.ignored += 1
            return Do.IGNORE
        # The first answer steps; the answers to the state's re-sent copies will repeat it.
        self._copies = max(self._out - 1, 0)
        self._stepped = None if tau is None else np.array(tau, dtype=float)
        self._out = 0
        self.k += 1
        if self._pending_reset is not None:
            # It answers the state before the reset: the reset replaces the step, and the
            # next command answers the reset state.
            self.held = self.hold_at_start
            return Do.RESET_STEP
        self.held = False
        return Do.STEP

    def boundary(self) -> int:
        """Decide at a lockstep step boundary: PUBLISH, or PAUSE if a pause is due here."""
        if not (self._pause_requested or
                (self._pause_ns is not None and self.stamp_ns >= self._pause_ns)):
            self._published = True
            self._out = 1
            return Do.PUBLISH
        self._pause_requested = False
        self._pause_ns = None  # one pause per setting of pause_at
        self.paused = True
        self.pauses += 1
        return Do.PAUSE

    def watch(self, now: int, ready: bool) -> int:
        """
        Tick the lockstep watch at wall time ``now``; return what is due.

        NOTHING, RESEND, RESET_STEP (then :meth:`boundary`), or, for the first state once
        ``ready`` (started, and matched both ways), the boundary's PUBLISH or PAUSE.
        """
        if self.paused:
            return Do.NOTHING  # nothing is out, nothing to re-send
        if not self._published:
            if not ready:
                return Do.NOTHING
            self._last_command = now
            return self.boundary()
        timeout = self._first_resend_ns if self.k == 0 else self._resend_ns
        if self._last_command is not None and now - self._last_command <= timeout:
            return Do.NOTHING
        self._last_command = now
        if self._pending_reset is not None:
            # Nobody answers: the reset takes the step now; a late answer is an orphan.
            self._orphans += self._out
            self._out = 0
            self.k += 1
            self.held = self.hold_at_start
            return Do.RESET_STEP
        self.resends += 1
        self._out += 1
        return Do.RESEND

    # -- reset --------------------------------------------------------------------------------

    def request_reset(self, request: Any) -> int:
        """
        Take a reset request (``request``: whatever the node needs to apply it).

        Return RESET_LATER (pending: :meth:`command` or :meth:`watch` will say RESET_STEP,
        and :meth:`take_reset` hands ``request`` back) while a state is out waiting for its
        command, else RESET_NOW: the node applies it at once, at the same stamp (the held
        state if paused), and the brake holds until a new command.
        """
        if self.lockstep and self._published and not self.paused:
            self._pending_reset = request
            return Do.RESET_LATER
        self.held = self.hold_at_start
        self._last_command = None   # the brake holds until a new command (real time)
        return Do.RESET_NOW

    def take_reset(self) -> Any:
        """Return the pending reset request (after RESET_STEP) and clear it."""
        request, self._pending_reset = self._pending_reset, None
        return request

    # -- pause ------------------------------------------------------------------------------

    def pause_target(self, value: Any, now_ns: int) -> int | None:
        """Return ``pause_at`` ``value`` (s) in ns, None for 0 (never); ValueError if unusable."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                not math.isfinite(value) or value < 0.0:
            raise ValueError(f'pause_at = {value!r}: expected a time >= 0 s (0: never)')
        if value == 0.0:
            return None
        if not self.lockstep:
            raise ValueError('pause_at: lockstep mode only (real time follows the wall clock)')
        ns = round(value * 1e9)
        if ns <= now_ns:
            raise ValueError(f'pause_at = {value} s is not ahead of the simulated time '
                             f'{now_ns * 1e-9:.6f} s')
        return ns

    def set_pause_at(self, value: Any) -> None:
        """Pause before the first state stamped at or after ``value`` s (0: no pause)."""
        self._pause_ns = self.pause_target(value, self.stamp_ns)

    def pause(self) -> str:
        """Pause at the next step boundary; return the answer, or raise Refused."""
        if not self.lockstep:
            raise Refused('pause: lockstep mode only (real time follows the wall clock)')
        if self.paused:
            raise Refused('already paused')
        if self._pause_requested:
            raise Refused('already pausing at the next step')
        self._pause_requested = True
        return 'pausing at the next step boundary'

    def resume(self, now: int) -> str:
        """
        Resume at wall time ``now``: the node publishes the held state; return the answer.

        Raises Refused when not paused.
        """
        if not self.paused:
            raise Refused('not paused')
        self.paused = False
        self._published = True
        self._out = 1
        self._last_command = now
        return f'resumed at t = {self.stamp_ns * 1e-9:.6f} s'

    # -- real time --------------------------------------------------------------------------

    def realtime_step(self, now: int) -> int:
        """
        Start a real-time period at wall time ``now``; return what it applies.

        STEP (the newest command, at most ``command_timeout`` old), BRAKED (no command yet
        since the start or a reset) or TIMEOUT (zero torque, counted).
        """
        self.k += 1
        fresh = self._last_command is not None and \
            now - self._last_command <= self._command_ns
        if fresh:
            self.held = False
            return Do.STEP
        if self.held:
            return Do.BRAKED  # still braked, waiting for the first command
        self.timeouts += 1
        return Do.TIMEOUT


class Pacer:
    """
    Real-time pacing: one period per ``period_ns`` of wall time, a report per ``report_ns``.

    An overrun (the period's end already past) is counted and the schedule restarts from
    then: a late period is not caught up in a burst.
    """

    def __init__(self, period_ns: int, report_ns: float, start: int):
        self.period_ns = period_ns
        self.report_ns = report_ns
        self.overruns = 0
        self._next = start
        self._next_report = start + report_ns

    def published(self, now: int) -> bool:
        """Count the period's state out; return whether a timing report is due at ``now``."""
        self._next += self.period_ns
        if now < self._next_report:
            return False
        self._next_report += self.report_ns
        return True

    def delay(self, now: int) -> int:
        """Return the wall ns to wait before the next period (0: overrun, counted)."""
        delay = self._next - now
        if delay > 0:
            return delay
        self.overruns += 1
        self._next = now
        return 0


class TimingWindow:
    """
    Real-time bookkeeping: when each state went out and when its command came back.

    A command answers the newest state published before it (the controller answers each
    state once, in order); a state still unanswered when the next period starts is late.
    A late command that arrives after the next state went out is taken as that state's.
    Wall times are steady ns; ``latency`` and ``intervals`` are s (the message's unit).
    """

    def __init__(self, now: int):
        self.commands = self.answered = self.late = 0
        self._t_pub: int | None = None   # wall time the newest state went out
        self._awaiting = False           # its command has not come yet
        self.window_start = now
        self.latency: list[float] = []
        self.intervals: list[float] = []

    def on_publish(self, now: int) -> None:
        """Note a state that went out at ``now``."""
        if self._t_pub is not None:
            self.intervals.append((now - self._t_pub) * 1e-9)
        self._t_pub = now
        self._awaiting = True

    def on_command(self, now: int) -> None:
        """Note a command that came at ``now``."""
        self.commands += 1
        if self._awaiting:
            self.latency.append((now - self._t_pub) * 1e-9)
            self._awaiting = False

    def on_step(self) -> None:
        """End a period: the newest state was answered in time, or is late."""
        if self._t_pub is None or self.commands == 0:
            return  # nobody commands yet (braked at start): nothing can be late
        if self._awaiting:
            self.late += 1
        else:
            self.answered += 1

    def new_window(self, now: int) -> None:
        """Start the next report's window at ``now``."""
        self.window_start = now
        self.latency = []
        self.intervals = []
