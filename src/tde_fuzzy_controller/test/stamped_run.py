"""
A run for the epoch tests: irregular sample stamps and an arm that closes the loop.

Shared by the core test (test_epoch_stamps.py) and the node test (test_node_stamps.py): the
same samples stamped from 0 and from an epoch-sized wall-clock time must give the same
torques, bit for bit.
"""

import math

import numpy as np

from tde_fuzzy_controller.core.stamps import NS, seconds

#: A wall-clock stamp of January 2027, with non-round nanoseconds.
EPOCH = 1_800_000_000 * NS + 123_456_789
#: The holding torque the arm reports at the start (and its gravity there), N m.
SEED = (0.0, 20.0, 5.0)
#: Indices in :func:`stamps` of the repeated and of the decimated sample.
REPEAT, FAST = 41, 71


def stamps(n: int = 100) -> list[int]:
    """
    Return ``n`` + 1 sample stamps from 0, ns: 2 ms with jitter, late, lost, fast, repeated.

    The jitter (+-0.5 us) gives every stamp non-round nanoseconds; sample 30 is 0.7 ms late,
    sample 50 follows a lost one, sample 70 (index :data:`FAST`) comes 1 ms after the last
    (decimated), and :data:`REPEAT` repeats the stamp before it (a lockstep re-send).
    """
    out = [0]
    for k in range(1, n):
        interval = 2_000_000 + (k * 7919) % 1001 - 500
        if k == 30:
            interval = 2_700_013
        elif k == 50:
            interval = 4_000_321
        elif k == 70:
            interval = 1_000_007
        out.append(out[-1] + interval)
    out.insert(REPEAT, out[REPEAT - 1])
    return out


class Arm:
    """
    A plant unknown to the controllers: M ddq + D dq + g = tau, the torque held between samples.

    It moves by the true time between two samples, whatever a controller computes from their
    stamps, and reports its position in encoder counts of the AT2.
    """

    M = np.array([1.1, 0.9, 0.45])     # kg m^2, not the controller's Mbar
    D = np.array([3.0, 3.0, 1.5])      # N m s/rad
    G = np.array(SEED)                 # N m, gravity near the start position
    COUNT = 2 * math.pi / (8192 * 120)  # rad

    def __init__(self):
        self.q, self.dq, self.tau = np.zeros(3), np.zeros(3), self.G.copy()

    def advance(self, interval_ns: int) -> None:
        """Move on by ``interval_ns`` under the applied torque (4 constant-acceleration steps)."""
        h = seconds(interval_ns) / 4
        for _ in range(4):
            a = (self.tau - self.D * self.dq - self.G) / self.M
            self.q = self.q + self.dq * h + 0.5 * a * h * h
            self.dq = self.dq + a * h

    def measured(self) -> list[float]:
        """Return the positions as the encoders measure them, rad."""
        return [round(x / self.COUNT) * self.COUNT for x in self.q]
