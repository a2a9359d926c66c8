"""
Live tuning against the loop: what a ``fis.input.Zero`` change every 50 ms costs the control.

A parameter change is validated and its FIS tables built in the controller's parameter
thread, in Python, which runs only while it holds the interpreter; the control thread waits
meanwhile. Two measurements, each with and without the changes side by side, for the
interpreter's default switch interval (5 ms, the code before) and the nodes' own
(``tde_ros_utils.spin.SWITCH_INTERVAL``):

- :func:`control_waits`: in this process, a 500 Hz thread that runs the controller node's
  control step (as its control thread does) while the node's ``set_parameters`` takes a
  change every 50 ms in another thread: per step, how long it was blocked, neither
  running nor waiting for a CPU (its own CPU clock and the kernel's run-queue
  accounting), in the steps during a change and in the others: the wait for the
  interpreter, plus the timer's slack and the stops of the whole VM, which the steps
  without a change show;
- :func:`realtime_tuning`: the simulator in real time and the controller (separate
  processes or composed), changes every 50 ms for ``duration`` s over the parameter
  service, as ``ros2 param set`` would make them; the gaps between the commands this
  process receives, and the simulator's late commands, against the same run's
  ``duration`` s without changes.
"""

from __future__ import annotations

import gc
import os
import sys
import threading
import time

import numpy as np

__all__ = ['control_waits', 'realtime_tuning']

#: The values alternated by the changes (a valid FIS every time: Zero inside its range).
ZEROS = ([-0.05, 0.0, 0.05], [-0.04, 0.0, 0.04])
CHANGE_PERIOD = 0.05


def zero_set(i: int, fresh: bool) -> list[float]:
    """
    Return the ``fis.input.Zero`` of change ``i``.

    ``fresh`` False: :data:`ZEROS` alternated, so that after two changes every FIS is one
    built before (the build is cached by value); True: a new set each time (0.05 shrinking
    by 1e-5 per change, valid for 1000 changes), so that every change builds its FIS, as
    a user tuning by hand does.
    """
    if not fresh:
        return ZEROS[i % 2]
    z = 0.05 - 1e-5 * (i % 1000)
    return [-z, 0.0, z]


def _gap_figures(gaps_s: np.ndarray, changes: int, over_ms: tuple = (0.5, 1.0, 5.0)) -> dict:
    g = np.asarray(gaps_s, dtype=float) * 1e3
    out = {'changes': changes, 'n': int(g.size),
           'p99_ms': float(np.percentile(g, 99)) if g.size else float('nan'),
           'max_ms': float(g.max()) if g.size else float('nan')}
    for x in over_ms:
        out[f'over_{x:g}ms'] = int((g > x).sum())
    return out


class _RunDelay:
    """A thread's time spent runnable but waiting for a CPU so far, s (Linux schedstat)."""

    def __init__(self, tid: int | None = None):
        # The kernel's per-task sched_info: CPU time, time waiting on a run queue, slices.
        # The queue wait is added when the task gets a CPU again (so it is exact at the
        # end of the wait), unlike another thread's CPU clock, which lags on this VM.
        path = '/proc/thread-self/schedstat' if tid is None else \
            f'/proc/self/task/{tid}/schedstat'
        self._fd = os.open(path, os.O_RDONLY)

    def read(self) -> float:
        """Return the run-queue wait so far, s."""
        return int(os.pread(self._fd, 64, 0).split()[1]) * 1e-9

    def close(self) -> None:
        """Close the file."""
        os.close(self._fd)


def _ms_figures(seconds_list, over: tuple = (0.2, 0.5, 1.0)) -> dict:
    ms = np.array(seconds_list, dtype=float) * 1e3
    out = {'median': float(np.median(ms)) if ms.size else 0.0,
           'p99': float(np.percentile(ms, 99)) if ms.size else 0.0,
           'max': float(ms.max()) if ms.size else 0.0}
    for x in over:
        out[f'over_{x:g}ms'] = int((ms > x).sum())
    return out


def control_waits(interval: float, changes: bool, duration: float = 6.0,
                  fresh: bool = False, law: str = 'tde_fuzzy',
                  windows_ms: tuple = (1.3, 10.0)) -> dict:
    """
    Return how long a 500 Hz control thread waited for the interpreter, per step.

    The controller node is real (:func:`~.steps.bench_controller`, its own threads
    running); this thread is its control path: it sleeps to the next 2 ms deadline, as
    the control thread waits for its joint state without the interpreter, then runs the
    node's joint-state callback. A tuning thread changes ``fis.input.Zero`` every 50 ms
    through ``set_parameters`` (``changes`` False: none, the baseline). Per step, from
    the start of the sleep to the torque, this thread either ran (its CPU clock), waited
    for a CPU (its schedstat run-queue wait: the machine's doing), slept the planned
    pause, or was blocked otherwise: waiting for the interpreter (and the timer's slack,
    the same without changes). That blocked time is what a change costs the control.
    The tuning thread's own run-queue wait over the same step says whether it was
    preempted while it may have held the interpreter.

    ``interval`` is the interpreter's switch interval for the run, s (restored after);
    ``fresh``: see :func:`zero_set`. Without changes, the same cost is taken of windows
    as long as a change (``windows_ms``: one with a FIS built before, one building it)
    every 50 ms: what the machine alone costs a change's steps.
    """
    from rclpy.parameter import Parameter

    from tde_experiments.bench.steps import bench_controller
    from tde_ros_utils.spin import freeze_start_up_objects
    period = 0.002
    previous = sys.getswitchinterval()
    blocked, late, holder, windows = [], [], [], []
    spans: list[tuple[float, float]] = []   # of the changes: start and end, perf_counter
    with bench_controller(law) as (node, _msg, feed):
        stop = threading.Event()
        done = []

        def tune() -> None:
            i = 0
            while not stop.wait(CHANGE_PERIOD):
                i += 1
                value = [Parameter('fis.input.Zero', value=zero_set(i, fresh))]
                t0 = time.perf_counter()
                result = node.set_parameters(value)[0]
                spans.append((t0, time.perf_counter()))
                if not result.successful:
                    raise RuntimeError(f'change refused: {result.reason}')
                done.append(i)
        tuner = threading.Thread(target=tune, name='tuner', daemon=True)
        own = _RunDelay()
        other = None   # the tuning thread's, once it runs
        freeze_start_up_objects()   # as a node process does once its nodes are built
        try:
            sys.setswitchinterval(interval)
            feed(0)   # activation
            if changes:
                tuner.start()
            other = _RunDelay(tuner.native_id) if changes else None
            steps = int(duration / period)
            deadline = time.perf_counter()
            for k in range(1, steps + 1):
                deadline += period
                start = time.perf_counter()
                cpu0, queue0 = time.thread_time(), own.read()
                held0 = other.read() if other else 0.0
                pause = deadline - start
                if pause > 0.0:
                    time.sleep(pause)
                else:   # behind: the next deadline counts from now
                    deadline = start
                    pause = 0.0
                feed(k)
                end = time.perf_counter()
                cpu1, queue1 = time.thread_time(), own.read()
                blocked.append(end - start - pause - (cpu1 - cpu0) - (queue1 - queue0))
                late.append(end - deadline)
                holder.append((other.read() if other else 0.0) - held0)
                windows.append((start, end))
        finally:
            stop.set()
            if changes:
                tuner.join(timeout=5.0)
            sys.setswitchinterval(previous)
            gc.unfreeze()
            own.close()
            if other is not None:
                other.close()
    blocked_a = np.array(blocked)
    holder_a = np.array(holder)
    steps_at = np.array(windows).reshape(-1, 2)
    spans_at = np.array(spans).reshape(-1, 2)
    during = _overlaps(steps_at, spans_at)
    build_s = [b - a for a, b in spans]
    base = float(np.median(blocked_a[~during])) if (~during).any() else 0.0
    return {'changes': len(done), 'steps': len(blocked), 'switch_interval_ms': interval * 1e3,
            'duration_s': duration, 'fresh': fresh, 'law': law,
            'blocked_ms': _ms_figures(blocked_a),
            # The steps during which a change ran, and the others of the same run.
            'blocked_during_change_ms': dict(_ms_figures(blocked_a[during]),
                                             steps=int(during.sum())),
            'blocked_otherwise_ms': dict(_ms_figures(blocked_a[~during]),
                                         steps=int((~during).sum())),
            # Per change: its steps' blocked time beyond the other steps' median (the
            # timer's slack), summed: what the change as a whole cost the control thread.
            'cost_per_change_ms': _ms_figures(_per_span(steps_at, spans_at, blocked_a - base)),
            'cost_per_window_ms': {f'{w:g}': _ms_figures(_per_span(
                steps_at, _windows(steps_at, w * 1e-3), blocked_a - base))
                for w in (() if changes else windows_ms)},
            'step_end_late_ms': _ms_figures(late),
            # Steps blocked > 0.5 ms while the tuning thread waited >= 0.1 ms for a CPU:
            # the interpreter may have been held by a thread the machine had preempted.
            'over_0.5ms_tuner_preempted': int(((blocked_a > 5e-4) & (holder_a >= 1e-4)).sum()),
            'change_wall_ms': ({'median': float(np.median(build_s) * 1e3),
                                'max': float(np.max(build_s) * 1e3)} if build_s else {})}


def _windows(steps_at: np.ndarray, length: float) -> np.ndarray:
    """Return spans of ``length`` s every CHANGE_PERIOD from the first step, as changes."""
    starts = np.arange(steps_at[0, 0] + CHANGE_PERIOD, steps_at[-1, 1] - length, CHANGE_PERIOD)
    return np.stack((starts, starts + length), axis=1)


def _per_span(windows: np.ndarray, spans: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Return for each span the sum of ``values`` over the sorted windows that meet it."""
    first = np.searchsorted(windows[:, 1], spans[:, 0], side='right')  # ends after its start
    last = np.searchsorted(windows[:, 0], spans[:, 1], side='left')    # start before its end
    sums = np.concatenate(([0.0], np.cumsum(values)))
    return sums[np.maximum(last, first)] - sums[first]


def _overlaps(windows: np.ndarray, spans: np.ndarray) -> np.ndarray:
    """Return for each (start, end) window whether one of the sorted, disjoint spans meets it."""
    if not len(spans) or not len(windows):
        return np.zeros(len(windows), dtype=bool)
    i = np.searchsorted(spans[:, 0], windows[:, 1]) - 1   # the last span begun before the end
    return (i >= 0) & (spans[np.maximum(i, 0), 1] > windows[:, 0])


def realtime_tuning(processes: str, switch_interval: float | None = None,
                    duration: float = 6.0, law: str = 'tde_fuzzy', fresh: bool = False,
                    controller_params: dict | None = None) -> dict:
    """
    Run real time for ``duration`` s quiet, then ``duration`` s with changes; return gaps.

    ``switch_interval`` (s) is given to the node processes (TDE_SWITCH_INTERVAL); None:
    theirs; ``fresh``: see :func:`zero_set`; ``controller_params``: the controller's
    parameters besides the law (e.g. ``fis_build_process``). Gaps are between the commands
    received by this process (its own stalls included, the same in both halves).
    """
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray
    from tde_msgs.msg import ControllerState, RealtimeTiming

    from tde_experiments.harness import ClosedLoop
    env = None if switch_interval is None else {'TDE_SWITCH_INTERVAL': repr(switch_interval)}
    # The simulator's counts every 0.25 s: late commands per half to within a window.
    loop = ClosedLoop(law, sim_params={'mode': 'realtime', 'timing_period': 0.25}, env=env,
                      processes=processes, node_name='bench_tuning',
                      controller_params=controller_params)
    arrivals: list[float] = []
    running = []
    counts: list[tuple[float, int, int]] = []   # arrival, late, overruns (cumulative)
    with loop:
        timing = loop.node.create_subscription(
            RealtimeTiming, '/puma_sim/timing',
            lambda msg: counts.append((time.perf_counter(), msg.late, msg.overruns)), 10)
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        cmd = loop.node.create_subscription(
            Float64MultiArray, '/effort_controller/commands',
            lambda msg: arrivals.append(time.perf_counter()), qos)
        state = loop.node.create_subscription(
            ControllerState, '/tde_fuzzy_controller/state',
            lambda msg: running.append(1) if msg.status == ControllerState.STATUS_RUNNING
            else None, 10)
        client = loop.node.create_client(SetParameters, '/tde_fuzzy_controller/set_parameters')
        loop.run(lambda: len(running) > 250, lambda: cmd.get_publisher_count() > 0 and
                 state.get_publisher_count() > 0, 120.0, 'the controller running')
        loop.node.destroy_subscription(state)
        loop.spin_until(client.service_is_ready, 10.0, 'the parameter service')
        marks = [time.perf_counter()]
        end = marks[0] + duration
        while time.perf_counter() < end:
            loop.spin_once(0.01)
        marks.append(time.perf_counter())
        next_change = marks[1]
        futures = []
        i = 0
        end = marks[1] + duration
        while time.perf_counter() < end:
            now = time.perf_counter()
            if now >= next_change:
                i += 1
                next_change += CHANGE_PERIOD
                value = Parameter('fis.input.Zero', value=zero_set(i, fresh)).to_parameter_msg()
                futures.append(client.call_async(SetParameters.Request(parameters=[value])))
            loop.spin_once(max(0.0, min(0.01, next_change - time.perf_counter())))
        marks.append(time.perf_counter())
        # The answers may lag on a loaded machine; the changes counted are those answered.
        end = time.monotonic() + 30.0
        while not all(f.done() for f in futures) and time.monotonic() < end:
            loop.spin_once(0.05)
        loop.spin_until(lambda: counts and counts[-1][0] > marks[2], 5.0, 'the last timing')
        loop.node.destroy_subscription(timing)
    accepted = sum(1 for f in futures if f.done() and f.result() and
                   f.result().results[0].successful)
    t = np.array(arrivals)
    out = {'processes': processes, 'switch_interval_s': switch_interval,
           'duration_s': duration, 'fresh': fresh}
    for key, (a, b), n in (('quiet', marks[:2], 0), ('changes', marks[1:], accepted)):
        inside = t[(t >= a) & (t < b)]
        out[key] = _gap_figures(np.diff(inside), n)
        out[key]['command_rate_hz'] = float(inside.size / (b - a))
        # The simulator's late commands and overruns between the first counts after a and b.
        first = next(c for c in counts if c[0] >= a)
        last = next(c for c in counts if c[0] >= b)
        out[key]['sim_late'] = int(last[1] - first[1])
        out[key]['sim_overruns'] = int(last[2] - first[2])
    out['changes_sent'] = len(futures)
    return out
