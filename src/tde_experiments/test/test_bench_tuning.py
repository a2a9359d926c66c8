"""The live-tuning bench (bench.tuning): its step accounting, on a short real run."""

import numpy as np
import pytest

from tde_experiments.bench.tuning import _overlaps, control_waits


def test_a_step_is_during_a_change_when_their_times_meet():
    spans = np.array([[1.0, 2.0], [5.0, 5.5]])
    windows = np.array([[0.0, 0.9], [0.5, 1.0], [1.5, 1.6], [1.9, 3.0], [2.1, 4.9],
                        [4.0, 6.0], [5.2, 5.3], [5.5, 7.0], [8.0, 9.0]])
    np.testing.assert_array_equal(_overlaps(windows, spans),
                                  [False, False, True, True, False, True, True, False, False])
    assert not _overlaps(windows, np.zeros((0, 2))).any()


@pytest.mark.node
def test_the_control_steps_are_counted_during_the_changes_and_apart():
    x = control_waits(0.0002, True, duration=0.6)
    assert x['steps'] == 300 and x['changes'] >= 5
    during, other = x['blocked_during_change_ms'], x['blocked_otherwise_ms']
    assert during['steps'] > 0 and during['steps'] + other['steps'] == 300
    # The blocked time is a part of the time from the deadline to the torque.
    assert 0.0 < x['blocked_ms']['max'] <= x['step_end_late_ms']['max'] + 1e-9
    assert x['change_wall_ms']['median'] > 0.0
