"""Node-tier tests of tde_ros_utils.spin (it imports rclpy)."""

import gc
import weakref

import pytest

pytestmark = pytest.mark.node


class _Cycle:
    def __init__(self):
        self.me = self


@pytest.fixture
def unfrozen():
    yield
    gc.unfreeze()


def test_the_start_up_objects_are_frozen_after_the_garbage_is_freed(unfrozen):
    from tde_ros_utils.spin import freeze_start_up_objects
    kept = _Cycle()
    garbage = weakref.ref(_Cycle())   # unreachable already: freed, not frozen
    count = freeze_start_up_objects()
    assert garbage() is None
    assert count == gc.get_freeze_count() > 0
    # kept is frozen: a full collection no longer scans it, and it stays.
    assert not any(obj is kept for obj in gc.get_objects())
    later = weakref.ref(_Cycle())     # made after the freeze: still collected
    gc.collect()
    assert later() is None
