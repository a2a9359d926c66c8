"""
Time on the control path: stamps in integer nanoseconds, intervals in float seconds.

A real robot stamps its joint states with wall-clock time, about 1.8e9 s since 1970. A float
of that size resolves only 2.4e-7 s, so a sample interval taken from float-second stamps
would depend on the epoch, and eq. (18), which divides by dt^2, with it. The core therefore
takes every stamp as an integer count of nanoseconds (a ROS Time is ``sec * NS +
nanosec``), subtracts stamps as integers, and converts only the difference to float
seconds, once (:func:`seconds`). A run stamped from 1.8e9 s then computes exactly the
torques of the same run stamped from 0.
"""

from __future__ import annotations

__all__ = ['NS', 'seconds']

#: Nanoseconds per second.
NS = 1_000_000_000


def seconds(interval_ns: int) -> float:
    """Return an interval of integer nanoseconds as a float in s, rounded once, correctly."""
    return interval_ns / NS
