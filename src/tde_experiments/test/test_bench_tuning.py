"""The live-tuning bench (bench.tuning): its step accounting, on a short real run."""

import numpy as np
import pytest

from tde_experiments.bench.tuning import _overlaps, _per_span, _windows, control_waits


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
    assert x['cost_per_change_ms']['max'] >= x['cost_per_change_ms']['median']
    assert x['cost_per_window_ms'] == {}   # only without changes


@pytest.mark.node
def test_without_changes_windows_as_long_as_changes_are_costed():
    x = control_waits(0.0002, False, duration=0.3, windows_ms=(1.3, 10.0))
    assert x['changes'] == 0 and x['blocked_during_change_ms']['steps'] == 0
    assert set(x['cost_per_window_ms']) == {'1.3', '10'}


def test_a_changes_cost_sums_the_steps_that_meet_it():
    windows = np.array([[0.0, 1.0], [1.0, 2.0], [2.0, 3.0], [3.0, 4.0]])
    values = np.array([0.1, 0.2, 0.4, 0.8])
    spans = np.array([[0.5, 1.5], [2.2, 2.4], [4.5, 5.0], [1.0, 1.0]])
    np.testing.assert_allclose(_per_span(windows, spans, values), [0.3, 0.4, 0.0, 0.0])


def test_the_reference_windows_come_every_change_period_inside_the_run():
    steps_at = np.array([[0.0, 0.002], [0.2, 0.202]])
    w = _windows(steps_at, 0.01)
    np.testing.assert_allclose(w[:, 0], [0.05, 0.10, 0.15])
    np.testing.assert_allclose(w[:, 1] - w[:, 0], 0.01)
