"""
Supervision of the controller's input, ROS-free: checks, hold, FAULT, recovery, watchdog.

The node hands every JointState to :meth:`Supervisor.check`, which says what to do with it
(a :class:`Verdict`); a timer of the node calls :meth:`Supervisor.watchdog`. Kept apart from
the node so that the whole state machine is unit-testable without ROS, and plain Python on
the normal path (on 3 joints a loop over floats is cheaper than numpy on array.array).

Checks of a joint state (the reason of a rejection names the check):

- names: duplicates reject; every configured joint must be present; other names are ignored;
  the order is free (the index per joint is cached for the last name list seen);
- lengths: ``position`` as long as ``name``; ``velocity`` and ``effort`` empty or as long;
- stamps, integer ns (:mod:`.stamps`: an interval dt is the difference of two integers,
  converted to float seconds once, so it does not depend on the epoch of the stamps): the
  stamp answered last again is a REPEAT (a lockstep simulator re-sends when our answer was
  lost: the same command is published again, the sample is not processed twice); closer
  than 0.9 control periods after the last valid sample it is decimated (SKIP); not after
  the last valid sample it is rejected; more than ``state_timeout`` after it, the data is
  back after an outage: FAULT, and the sample is the first of the recovery;
- positions: finite, and physically possible: ``|q - q_last_valid| <= max_joint_velocity *
  dt + 2 position_tolerance`` per joint, dt from the stamps (the tolerance covers noise and
  quantization of both samples).

Reaction: a rejected sample while running is answered by HOLDING the last valid torque, for
at most ``hold_steps`` invalid samples in a row; the next one enters FAULT. In FAULT the safe
torque is published (``fault_effort``: zero, or hold the last valid torque). With
``auto_recover`` the FAULT ends after ``recovery_samples`` valid samples in a row, each within
the position-jump bound of the previous one; without, only :meth:`Supervisor.request_rearm`
(the node's ``~/reset`` service) ends it. Either way the controller then RE-ACTIVATES, as at
the first sample: the law is reset and the reference restarts from the current position.
Before the first activation nothing is commanded and invalid samples are only counted.

Watchdog: no valid sample for more than ``state_timeout`` s of steady wall time while active
means FAULT ("no joint_states for X s"), and the safe torque is published at every tick in
which no joint state arrived.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Sequence

import numpy as np

from tde_fuzzy_controller.core.checks import check_number, check_vector, is_int
from tde_fuzzy_controller.core.stamps import NS, seconds

__all__ = ['FAULT', 'FAULT_EFFORTS', 'HOLDING', 'RUNNING', 'Supervisor', 'SupervisorConfig',
           'Verdict', 'WAITING', 'WATCHDOG_PERIOD']

#: Modes, numbered as tde_msgs/ControllerState's STATUS_* constants. HOLDING is only a
#: status: through a hold the mode stays RUNNING (the controller stays active).
WAITING, RUNNING, FAULT, HOLDING = 0, 1, 2, 3

#: Torque published in FAULT: zero, or the last valid torque held.
FAULT_EFFORTS = ('zero', 'hold')

#: Period of the node's watchdog timer, s: detection within state_timeout + this, and the
#: safe torque repeated at this rate (100 Hz) while no joint state arrives.
WATCHDOG_PERIOD = 0.01


class Verdict:
    """What the node does with a joint state (plain ints: compared on the control path)."""

    STEP = 0      # valid, running: step the law with Supervisor.q and Supervisor.dt
    ACTIVATE = 1  # valid: (re-)activate (reset law, restart reference), then step
    REPEAT = 2    # the stamp answered last: publish the last command again
    SKIP = 3      # faster than the control rate: decimated, no answer
    HOLD = 4      # rejected while running: publish the last valid torque again
    SAFE = 5      # FAULT: publish the safe torque
    IGNORE = 6    # rejected before the first activation: nothing is commanded


@dataclass(frozen=True)
class SupervisorConfig:
    """The supervision parameters (see the module docstring); validated by :meth:`validate`."""

    max_joint_velocity: tuple[float, ...] = (6.0, 6.0, 6.0)
    position_tolerance: float = 0.001
    hold_steps: int = 5
    fault_effort: str = 'zero'
    auto_recover: bool = True
    recovery_samples: int = 3
    state_timeout: float = 0.1
    #: 2 * position_tolerance, derived once (the control path reads it).
    tol2: float = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        try:
            tol2 = 2.0 * float(self.position_tolerance)
        except (TypeError, ValueError):
            tol2 = math.nan   # validate() names the parameter
        object.__setattr__(self, 'tol2', tol2)

    def validate(self, n: int) -> None:
        """Raise ValueError naming the first invalid parameter; ``n`` is the joint count."""
        check_vector('max_joint_velocity', self.max_joint_velocity, n, strict=True)
        check_number('position_tolerance', self.position_tolerance, unit='rad')
        if not (is_int(self.hold_steps) and self.hold_steps >= 0):
            raise ValueError(f'hold_steps = {self.hold_steps!r}: must be an integer >= 0')
        if self.fault_effort not in FAULT_EFFORTS:
            raise ValueError(f'fault_effort = {self.fault_effort!r}: choose one of '
                             f'{", ".join(FAULT_EFFORTS)}')
        if not isinstance(self.auto_recover, bool):
            raise ValueError(f'auto_recover = {self.auto_recover!r}: must be true or false')
        if not (is_int(self.recovery_samples) and self.recovery_samples >= 1):
            raise ValueError(f'recovery_samples = {self.recovery_samples!r}: must be an '
                             'integer >= 1')
        check_number('state_timeout', self.state_timeout, strict=True, unit='s')


class Supervisor:
    """
    The input state machine of the controller node: WAITING -> RUNNING <-> FAULT.

    Single-threaded: :meth:`check` and :meth:`watchdog` run in the control thread; only
    :meth:`request_rearm` may be called from another thread (it only counts a request).
    After :meth:`check` returned STEP or ACTIVATE, ``q`` (numpy, the controller's joint
    order) holds the sample's positions and ``dt`` its interval (float s, from the integer-ns
    stamps); ``reason`` says why a
    sample was rejected or why the supervisor is in FAULT ('' while running normally).
    """

    def __init__(self, joints: Sequence[str]):
        self.joints = tuple(joints)
        n = len(self.joints)
        self.q = np.zeros(n)
        self.dt = 0.0
        self.mode = WAITING
        self.reason = ''
        self.rejected = 0             # rejected samples, in total
        self.invalid = 0              # rejected samples in a row while running
        self.wall_valid = -math.inf   # steady wall time of the last valid sample, s
        self.wall_received = -math.inf
        self.t_received: int | None = None   # stamp of the last sample received, ns
        self._names: list[str] | None = None   # the name list the cache is for
        self._index: tuple[int, ...] = ()
        self._names_error: str | None = None
        self._qv = [0.0] * n          # positions of the last valid sample (floats)
        self._scratch = [0.0] * n     # positions of the sample being checked
        self._t_valid = 0                      # stamp of the last valid sample, ns
        self._t_prev: int | None = None        # stamp of the sample answered last, ns
        self._fault = ''              # why FAULT was entered / the latest problem
        self._candidates = 0          # consistent samples in a row, in FAULT
        self._q_cand = [0.0] * n
        self._t_cand = 0                       # stamp of the last candidate, ns
        self._force = False           # re-activate at the next valid sample
        self._rearm_requests = 0      # written by request_rearm (another thread)
        self._rearm_seen = 0

    # -- the control path -------------------------------------------------------------------

    def check(self, names: Sequence[str], position: Sequence[float],
              velocity: Sequence[float], effort: Sequence[float], t: int, now: float,
              config: SupervisorConfig, period: float) -> int:
        """
        Check one joint state and return the :class:`Verdict`.

        ``t`` is its stamp in integer nanoseconds (``sec * 10**9 + nanosec``: an epoch-sized
        stamp in float seconds would resolve only 2.4e-7 s); ``now`` the steady wall time,
        s; ``period`` the control period, s. Allocation-free on the normal path (valid sample
        while running).
        """
        self.wall_received = now
        self.t_received = t
        if t == self._t_prev:
            return Verdict.REPEAT
        if self._rearm_requests != self._rearm_seen:
            self._rearm_seen = self._rearm_requests
            self._force = True
        if names != self._names:
            self._map_names(names)
        reason = self._names_error
        if reason is None:
            n = len(names)
            if len(position) != n or (len(velocity) and len(velocity) != n) or \
                    (len(effort) and len(effort) != n):
                reason = _length_reason(n, position, velocity, effort)
        mode = self.mode
        if mode == RUNNING and not self._force:
            if reason is None:
                dt = (t - self._t_valid) / NS   # seconds(): inlined on the control path
                if dt < 0.9 * period:
                    if dt > 0.0:
                        return Verdict.SKIP
                    reason = f'stamp not after the last valid sample ({-dt:.6f} s before)'
                elif dt > config.state_timeout:
                    self._enter_fault(f'stamp jumped {dt:.3f} s forward (more than '
                                      f'state_timeout {config.state_timeout} s): data '
                                      'after an outage', config)
                    return self._in_fault(None, position, t, now, config, period)
                else:
                    # Normal path: copy, and check finite and within the jump bound at once
                    # (a NaN fails the comparison).
                    scratch = self._scratch
                    qv = self._qv
                    vmax = config.max_joint_velocity
                    tol2 = config.tol2
                    bad = -1
                    i = 0
                    for j in self._index:
                        x = position[j]
                        scratch[i] = x
                        if not abs(x - qv[i]) <= vmax[i] * dt + tol2 and bad < 0:
                            bad = i
                        i += 1
                    if bad < 0:
                        self._accept(t, now, dt)
                        return Verdict.STEP
                    reason = self._position_reason(bad, qv, dt, config)
            return self._reject_running(reason, t, config)
        if mode == FAULT:
            return self._in_fault(reason, position, t, now, config, period)
        # WAITING, or a re-activation forced by request_rearm while running.
        if reason is None:
            reason = self._read_finite(position)
            if reason is None:
                return self._activate(t, now, period)
        if mode == RUNNING:
            return self._reject_running(reason, t, config)
        self.rejected += 1
        self.reason = f'waiting for a valid joint state: {reason}'
        return Verdict.IGNORE

    def watchdog(self, now: float, config: SupervisorConfig) -> bool:
        """
        Check the age of the last valid sample; True: publish the safe torque now.

        Called by the node's timer every :data:`WATCHDOG_PERIOD` s. Enters FAULT when no
        valid sample came for more than ``state_timeout`` s (nothing before the first
        activation: nothing was commanded), then asks for the safe torque at every tick in
        which no joint state at all arrived (the control path answers those that do).
        """
        if self.mode == WAITING:
            return False
        age = now - self.wall_valid
        if age <= config.state_timeout:
            return False
        silent = now - self.wall_received
        if silent > config.state_timeout:
            what = f'no joint_states for {silent:.3f} s'
            self._candidates = 0   # an outage inside the recovery restarts it
        else:
            what = f'no valid joint_states for {age:.3f} s'
        if self.mode != FAULT:
            self._enter_fault(f'{what} (state_timeout {config.state_timeout} s)', config)
            return True
        if silent < WATCHDOG_PERIOD:
            return False
        if silent > config.state_timeout:
            self._fault = f'{what} (state_timeout {config.state_timeout} s)'
            self.reason = self._fault_text(config)
        return True

    def fail(self, reason: str, config: SupervisorConfig) -> None:
        """Enter FAULT for a reason found outside the input checks (a non-finite torque)."""
        self._enter_fault(reason, config)

    @property
    def since_valid(self) -> float:
        """Return the stamp of the last sample received minus that of the last valid, s."""
        return seconds((self.t_received or 0) - self._t_valid)

    @property
    def index(self) -> tuple[int, ...]:
        """Return the JointState index of every configured joint (the last name list)."""
        return self._index

    # -- another thread ----------------------------------------------------------------------

    def request_rearm(self) -> str:
        """
        Ask for a re-activation at the next valid sample (clears FAULT); return what happens.

        Safe from any one thread: only a counter is written here; the control thread picks
        the request up at its next sample.
        """
        self._rearm_requests += 1
        mode = self.mode
        if mode == WAITING:
            return 'not active yet: activates at the first valid joint state'
        if mode == FAULT:
            return (f'FAULT ({self._fault}) cleared: re-activation (law reset, reference '
                    'restarted) at the next valid joint state')
        return 'running: re-activation (law reset, reference restarted) at the next valid ' \
               'joint state'

    # -- helpers -----------------------------------------------------------------------------

    def _map_names(self, names: Sequence[str]) -> None:
        """Cache the position index of every configured joint for this name list."""
        self._names = list(names)
        self._index = ()
        if len(set(names)) != len(names):
            dup = sorted({x for x in names if names.count(x) > 1})
            self._names_error = f'joint_states has duplicate names {dup}'
            return
        missing = [j for j in self.joints if j not in names]
        if missing:
            self._names_error = f'joint_states lacks {missing}: got {list(names)}'
            return
        self._index = tuple(names.index(j) for j in self.joints)
        self._names_error = None

    def _read_finite(self, position: Sequence[float]) -> str | None:
        """Copy the sample into the scratch list; return a reason if one is not finite."""
        scratch = self._scratch
        for i, j in enumerate(self._index):
            scratch[i] = position[j]
        for i, x in enumerate(scratch):
            if not math.isfinite(x):
                return f'non-finite position of {self.joints[i]}: {x}'
        return None

    def _jump(self, ref: list[float], dt: float, config: SupervisorConfig) -> int:
        """Return the first joint of the scratch sample beyond the jump bound from ``ref``."""
        vmax = config.max_joint_velocity
        for i, (x, r) in enumerate(zip(self._scratch, ref)):
            if not abs(x - r) <= vmax[i] * dt + config.tol2:
                return i
        return -1

    def _position_reason(self, i: int, ref: list[float], dt: float,
                         config: SupervisorConfig) -> str:
        x = self._scratch[i]
        if not math.isfinite(x):
            return f'non-finite position of {self.joints[i]}: {x}'
        bound = config.max_joint_velocity[i] * dt + config.tol2
        return (f'{self.joints[i]} moved {abs(x - ref[i]):.4g} rad in {dt:.4g} s, more than '
                f'max_joint_velocity * dt + 2 position_tolerance = {bound:.4g} rad')

    def _accept(self, t: int, now: float, dt: float) -> None:
        """Take the scratch sample as the last valid one (q, its stamp, its interval)."""
        scratch = self._scratch
        self.q[:] = scratch
        self._scratch = self._qv
        self._qv = scratch
        self._t_valid = t
        self._t_prev = t
        self.wall_valid = now
        self.invalid = 0
        self.dt = dt

    def _activate(self, t: int, now: float, period: float) -> int:
        """Take the scratch sample as the first of a new activation."""
        self._accept(t, now, period)
        self._candidates = 0
        self._force = False
        self.mode = RUNNING
        self.reason = ''
        return Verdict.ACTIVATE

    def _reject_running(self, reason: str, t: int, config: SupervisorConfig) -> int:
        """Hold the last valid torque, or enter FAULT once hold_steps are used up."""
        self.rejected += 1
        self.invalid += 1
        self._t_prev = t
        if self.invalid <= config.hold_steps:
            self.reason = (f'holding the last valid torque ({self.invalid}/'
                           f'{config.hold_steps}): {reason}')
            return Verdict.HOLD
        self._enter_fault(f'{self.invalid} invalid joint states in a row, the last: {reason}',
                          config)
        return Verdict.SAFE

    def _enter_fault(self, reason: str, config: SupervisorConfig) -> None:
        self.mode = FAULT
        self._candidates = 0
        self._fault = reason
        self.reason = self._fault_text(config)

    def _fault_text(self, config: SupervisorConfig) -> str:
        torque = 'zero torque' if config.fault_effort == 'zero' else 'last valid torque held'
        if config.auto_recover:
            way = (f'recovery: {self._candidates}/{config.recovery_samples} consistent '
                   'samples')
        else:
            way = 'auto_recover off: call ~/reset to re-arm'
        return f'FAULT, {torque}: {self._fault}; {way}'

    def _in_fault(self, reason: str | None, position: Sequence[float], t: int, now: float,
                  config: SupervisorConfig, period: float) -> int:
        """Answer a sample in FAULT: count the recovery, or re-activate."""
        if reason is None:
            dt = seconds(t - self._t_cand)
            if self._candidates and dt < 0.9 * period:
                if dt > 0.0:
                    return Verdict.SKIP
                reason = f'stamp not after the previous sample ({-dt:.6f} s before)'
        if reason is None:
            reason = self._read_finite(position)
        self._t_prev = t
        if reason is None:
            if self._force:
                return self._activate(t, now, period)
            if self._candidates and self._jump(self._q_cand, dt, config) >= 0:
                self._candidates = 1   # not consistent with the previous one: starts anew
            else:
                self._candidates += 1
            if config.auto_recover and self._candidates >= config.recovery_samples:
                return self._activate(t, now, period)
            self._q_cand, self._scratch = self._scratch, self._q_cand
            self._t_cand = t
        else:
            self.rejected += 1
            self._candidates = 0
            self._fault = f'invalid joint state: {reason}'
        self.reason = self._fault_text(config)
        return Verdict.SAFE


def _length_reason(n: int, position: Sequence[float], velocity: Sequence[float],
                   effort: Sequence[float]) -> str:
    if len(position) != n:
        return f'joint_states has {n} names but {len(position)} positions'
    if len(velocity) and len(velocity) != n:
        return f'joint_states has {n} names but {len(velocity)} velocities'
    return f'joint_states has {n} names but {len(effort)} efforts'
