"""
builtin_interfaces Time and Duration as integer nanoseconds, and back (no ROS import).

The control path takes time as integer ns (tde_fuzzy_controller.core.stamps says why): every
node, the harness and the bag reader convert message times here, with one rule. Duck-typed:
anything with ``sec`` and ``nanosec`` (rclpy messages, rosbags' deserialized ones).
"""

from __future__ import annotations

__all__ = ['NS', 'nanoseconds', 'sec_nanosec']

NS = 1_000_000_000


def nanoseconds(time_msg) -> int:
    """Return a Time or Duration message as integer nanoseconds."""
    return int(time_msg.sec) * NS + int(time_msg.nanosec)


def sec_nanosec(seconds: float) -> tuple[int, int]:
    """Return ``seconds`` as the (sec, nanosec) of a Time or Duration, to the nearest ns."""
    return divmod(round(seconds * 1e9), NS)
