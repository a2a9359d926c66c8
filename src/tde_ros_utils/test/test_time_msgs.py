"""Unit tests of tde_ros_utils.time_msgs."""

from types import SimpleNamespace

from tde_ros_utils.time_msgs import nanoseconds, sec_nanosec


def test_epoch_sized_stamps_are_exact_integers():
    stamp = SimpleNamespace(sec=1_800_000_000, nanosec=123_456_789)
    assert nanoseconds(stamp) == 1_800_000_000_123_456_789
    assert nanoseconds(SimpleNamespace(sec=0, nanosec=0)) == 0


def test_seconds_round_to_the_nearest_nanosecond():
    assert sec_nanosec(3.0) == (3, 0)
    assert sec_nanosec(0.1) == (0, 100_000_000)
    assert sec_nanosec(1.9999999996) == (2, 0)
    assert sec_nanosec(2.5e-9) == (0, 2)
