"""
Fault injection between a lockstep simulator and a controller, as plain deterministic code.

:class:`FaultInjector` is the ROS-free core of the ``fault_relay`` node
(:mod:`.fault_relay`). It is told of every joint state the simulator publishes and of every
command the controller publishes, and decides what reaches the controller and what is answered
to the simulator. The faults (all off by default, :class:`FaultConfig`):

drop (``drop_fraction``, ``seed``)
    Each new state is dropped with this probability: the controller never sees it, and the
    relay answers the simulator itself with the last command it forwarded, as a robot
    driver's zero-order hold does. No state is dropped before the first command has passed
    (there is nothing to hold yet).
delay spike (``delay_spike_period``, ``delay_spike_duration``)
    States stamped in ``[n P, n P + D)``, n = 1, 2, ..., are held back: each is answered to
    the simulator at once with the last forwarded command, and the held states are delivered
    to the controller, in order, just before the next state that is delivered (the first one
    after the spike, unless that one is dropped), followed by it. Only the controller's
    answer to that newest state goes to the simulator; the answers to the stale states are
    consumed and counted. The burst is flow-controlled: the next held state goes out when
    the answer to the previous one has come, so no queue of any depth can overflow and lose
    a state, whatever the spike's length.
encoder noise (``encoder_noise_std``)
    Seeded Gaussian noise, rad, added to the positions delivered to the controller (only
    there: the simulator's state is untouched).
disturbance (``disturbance_start``, ``disturbance_duration``, ``disturbance_torque``)
    Added, N m per joint, to every command sent to the simulator that answers a state stamped
    in ``[start, start + duration)``, the relay's own hold answers included. It acts at the
    actuator input: the simulator clips command plus disturbance to its torque limits.

Lockstep handshake: the simulator publishes state k and waits for exactly one command. Every
new state is therefore answered exactly once, either at once by the relay (dropped or held
state) or by forwarding the controller's answer to it; the simulator publishes nothing new
while that answer is pending, so at most one state is ever waiting for the controller.
Commands carry no stamp, so the controller's answers are paired with the states delivered to
it by order (one state in flight at a time).

A state with the stamp of the previous one is a re-send: the simulator got no command within
its time-out (a lost message, a restarted controller). A state the relay answered is answered
again with the same command; otherwise the state in flight (or, if its answer was already
forwarded, the state itself) is delivered to the controller again, which answers a repeated
stamp with its last command.

Determinism: every decision depends on the states' stamps, their order and the seed only,
never on wall time. The drop and the noise decisions come from two random streams seeded from
``seed``, drawn once per new state (dropped or not, before the first command too), so state k
is dropped, and gets the same noise, whatever the other faults do.
"""

from __future__ import annotations

import collections
import dataclasses
import random
from typing import Any, Mapping, Sequence

from tde_ros_utils.parameter_schema import load_schema

__all__ = ['COUNTERS', 'Decision', 'Delivery', 'FaultConfig', 'FaultInjector', 'SCHEMA']

_NS = 1_000_000_000

#: The relay node's parameters (relay_parameters.yaml): FaultConfig's fields and executor.
SCHEMA = load_schema('tde_experiments.faults', 'relay_parameters.yaml')

# The counters of FaultInjector, for logs and tests.
COUNTERS = ('states', 'resends', 'delivered', 'forwarded', 'held_answers', 'dropped', 'delayed',
            'stale', 'disturbed', 'unsolicited', 'mismatched')


def _ns(seconds: float) -> int:
    return round(seconds * _NS)


@dataclasses.dataclass(frozen=True)
class FaultConfig:
    """The faults to inject; the defaults inject none (a transparent relay)."""

    drop_fraction: float = 0.0
    seed: int = 0
    delay_spike_period: float = 0.0
    delay_spike_duration: float = 0.0
    encoder_noise_std: float = 0.0
    disturbance_start: float = 0.0
    disturbance_duration: float = 0.0
    disturbance_torque: tuple[float, ...] = (0.0, 0.0, 0.0)

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> FaultConfig:
        """
        Build a validated config from parameter values (missing names keep their defaults).

        Integers are accepted where seconds or fractions are meant (``period:=1``); anything
        else of the wrong type raises ValueError naming the parameter.
        """
        fields = {f.name for f in dataclasses.fields(cls)}
        for name in values:
            if name not in fields:
                raise ValueError(f'unknown fault parameter {name!r}')
        SCHEMA.validate(values)
        kwargs = {name: tuple(float(v) for v in value) if name == 'disturbance_torque' else
                  value if name == 'seed' else float(value) for name, value in values.items()}
        config = cls(**kwargs)
        config.validate()
        return config

    def validate(self) -> None:
        """Raise ValueError, naming the parameter, unless the config makes sense."""
        SCHEMA.validate(dataclasses.asdict(self))   # each field by itself
        if self.delay_spike_duration > 0.0 and \
                not self.delay_spike_duration < self.delay_spike_period:
            # Spikes back to back would hold every state: the controller would never run.
            raise ValueError(f'delay_spike_duration = {self.delay_spike_duration} s needs a '
                             f'delay_spike_period longer than it (got '
                             f'{self.delay_spike_period} s)')

    @property
    def spikes(self) -> bool:
        """Return whether delay spikes are injected."""
        return self.delay_spike_duration > 0.0

    @property
    def disturbance(self) -> bool:
        """Return whether a torque disturbance is injected."""
        return self.disturbance_duration > 0.0 and any(self.disturbance_torque)

    def describe(self) -> str:
        """Return a one-line summary of the faults, for the node's start-up log."""
        parts = []
        if self.drop_fraction > 0.0:
            parts.append(f'drop {self.drop_fraction:g} of the states')
        if self.spikes:
            parts.append(f'delay spikes of {self.delay_spike_duration:g} s every '
                         f'{self.delay_spike_period:g} s')
        if self.encoder_noise_std > 0.0:
            parts.append(f'encoder noise std {self.encoder_noise_std:g} rad')
        if self.disturbance:
            parts.append(f'disturbance {list(self.disturbance_torque)} N m from '
                         f'{self.disturbance_start:g} s for {self.disturbance_duration:g} s')
        if not parts:
            return 'no faults (transparent relay)'
        return ', '.join(parts) + f' (seed {self.seed})'


@dataclasses.dataclass(frozen=True)
class Delivery:
    """A state to deliver to the controller; ``payload`` is the caller's own (the message)."""

    stamp_ns: int
    positions: Sequence[float]          # what the controller gets (noise added)
    payload: Any
    answers_simulator: bool             # False: a held (stale) state, its answer is consumed


@dataclasses.dataclass(frozen=True)
class Decision:
    """What to publish now: a command to the simulator and/or a state to the controller."""

    answer: Sequence[float] | None = None
    deliver: Delivery | None = None


_NOTHING = Decision()


class FaultInjector:
    """
    Decide, per incoming state and command, what goes to the controller and to the simulator.

    The caller publishes ``Decision.deliver`` (to the controller) and ``Decision.answer``
    (to the simulator) as returned. The counters (:data:`COUNTERS`) are plain attributes:
    ``states`` new states seen, ``resends`` repeated ones, ``delivered`` deliveries to the
    controller (re-deliveries included), ``forwarded`` controller answers passed on,
    ``held_answers`` states the relay answered itself, ``dropped``, ``delayed`` (held in a
    spike), ``stale`` answers to held states consumed, ``disturbed`` answers with the
    disturbance added, ``unsolicited`` commands that answered nothing (dropped),
    ``mismatched`` answers left undisturbed because their length differs from
    ``disturbance_torque``.
    """

    def __init__(self, config: FaultConfig | None = None):
        self.config = config or FaultConfig()
        self.config.validate()
        c = self.config
        # Two streams, so that e.g. enabling noise leaves the drop pattern alone. A str seed
        # is hashed with SHA-512 by random (never by hash()), the same in every process.
        self._drop_rng = random.Random(f'tde_fuzzy_controller.faults:drop:{c.seed}')
        self._noise_rng = random.Random(f'tde_fuzzy_controller.faults:noise:{c.seed}')
        self._period_ns = _ns(c.delay_spike_period)
        self._spike_ns = _ns(c.delay_spike_duration) if c.spikes else 0
        self._dist_start_ns = _ns(c.disturbance_start)
        self._dist_end_ns = self._dist_start_ns + _ns(c.disturbance_duration) \
            if c.disturbance else self._dist_start_ns
        self._last_stamp: int | None = None
        self._last_command: tuple[float, ...] | None = None  # raw, as the controller sent it
        self._last_answer: Sequence[float] | None = None     # what the relay itself sent
        self._relay_answered = False     # the newest state was answered by the relay
        self._current: Delivery | None = None    # the newest state given to the controller
        self._in_flight: Delivery | None = None  # delivered, its answer not yet come
        self._backlog: collections.deque[Delivery] = collections.deque()
        for name in COUNTERS:
            setattr(self, name, 0)

    # -- queries -----------------------------------------------------------------------------

    @property
    def noisy(self) -> bool:
        """Return whether delivered positions differ from the simulator's."""
        return self.config.encoder_noise_std > 0.0

    @property
    def waiting(self) -> bool:
        """Return whether a state delivered to the controller still awaits its answer."""
        return self._in_flight is not None

    @property
    def held(self) -> int:
        """Return the number of held states not yet delivered."""
        return sum(not d.answers_simulator for d in self._backlog)

    def counters(self) -> dict[str, int]:
        """Return the counters by name."""
        return {name: getattr(self, name) for name in COUNTERS}

    def summary(self) -> str:
        """Return the counters as one line, for the node's shutdown log."""
        return (f'{self.states} states ({self.resends} re-sent), {self.forwarded} answers '
                f'forwarded, {self.dropped} dropped, {self.delayed} delayed, {self.stale} '
                f'stale answers consumed, {self.disturbed} disturbed steps, '
                f'{self.unsolicited} unsolicited commands ignored')

    def in_spike(self, stamp_ns: int) -> bool:
        """Return whether a state of this stamp falls in a delay spike."""
        return self._spike_ns > 0 and stamp_ns >= self._period_ns and \
            stamp_ns % self._period_ns < self._spike_ns

    def in_disturbance(self, stamp_ns: int) -> bool:
        """Return whether the answer to a state of this stamp gets the disturbance."""
        return self._dist_start_ns <= stamp_ns < self._dist_end_ns

    # -- events ------------------------------------------------------------------------------

    def on_state(self, stamp_ns: int, positions: Sequence[float], payload: Any = None
                 ) -> Decision:
        """Take a state from the simulator (stamp in ns of simulated time)."""
        if stamp_ns == self._last_stamp:
            return self._on_resend()
        self._last_stamp = stamp_ns
        self.states += 1
        # Draw for every new state, so that state k's fate depends on k and the seed only.
        positions = self._add_noise(positions)
        drop = self.config.drop_fraction > 0.0 and \
            self._drop_rng.random() < self.config.drop_fraction
        if self._last_command is not None:  # before the first command: nothing to hold
            if drop:
                self.dropped += 1
                return self._hold(stamp_ns)
            if self.in_spike(stamp_ns):
                self.delayed += 1
                self._backlog.append(Delivery(stamp_ns, positions, payload, False))
                return self._hold(stamp_ns)
        self._relay_answered = False
        self._current = Delivery(stamp_ns, positions, payload, True)
        if self._backlog:  # the spike is over: the held states first, then this one
            self._backlog.append(self._current)
            return self._deliver(self._backlog.popleft())
        return self._deliver(self._current)

    def on_command(self, command: Sequence[float]) -> Decision:
        """Take a command from the controller: the answer to the state in flight."""
        d = self._in_flight
        if d is None:
            # Nothing awaits an answer (a late answer after a re-send): forwarding it would
            # step the simulator twice.
            self.unsolicited += 1
            return _NOTHING
        self._in_flight = None
        if not d.answers_simulator:
            self.stale += 1
            # The backlog ends with the state that answers the simulator: never empty here.
            return self._deliver(self._backlog.popleft())
        self.forwarded += 1
        self._last_command = tuple(command)
        return Decision(answer=self._disturb(command, d.stamp_ns))

    # -- internals ---------------------------------------------------------------------------

    def _on_resend(self) -> Decision:
        """Answer a state the simulator re-sent because it got no command for it."""
        self.resends += 1
        if self._relay_answered:
            return Decision(answer=self._last_answer)
        if self._in_flight is None:  # its answer was forwarded and lost: ask again
            self._in_flight = self._current
        self.delivered += 1
        return Decision(deliver=self._in_flight)

    def _deliver(self, d: Delivery) -> Decision:
        self._in_flight = d
        self.delivered += 1
        return Decision(deliver=d)

    def _hold(self, stamp_ns: int) -> Decision:
        """Answer the simulator with the last forwarded command (zero-order hold)."""
        self.held_answers += 1
        self._relay_answered = True
        self._last_answer = self._disturb(self._last_command, stamp_ns)
        return Decision(answer=self._last_answer)

    def _disturb(self, command: Sequence[float], stamp_ns: int) -> Sequence[float]:
        if not self.in_disturbance(stamp_ns):
            return command
        torque = self.config.disturbance_torque
        if len(command) != len(torque):
            self.mismatched += 1  # the simulator rejects it anyway if it is malformed
            return command
        self.disturbed += 1
        return tuple(c + t for c, t in zip(command, torque))

    def _add_noise(self, positions: Sequence[float]) -> Sequence[float]:
        std = self.config.encoder_noise_std
        if std <= 0.0:
            return positions
        gauss = self._noise_rng.gauss
        return tuple(p + gauss(0.0, std) for p in positions)
