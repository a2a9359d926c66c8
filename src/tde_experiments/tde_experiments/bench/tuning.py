"""
Live tuning against the loop: what a ``fis.input.Zero`` change every 50 ms costs the control.

A parameter change is validated and its FIS tables built in the controller's parameter
thread, in Python, which runs only while it holds the interpreter; the control thread waits
meanwhile. Two measurements, each with and without the changes side by side, for the
interpreter's default switch interval (5 ms, the code before) and the nodes' own
(``tde_ros_utils.spin.SWITCH_INTERVAL``):

- :func:`interpreter_stalls`: in this process, a thread that only reads the clock (what
  the control thread needs: the interpreter when its sample comes) while the controller
  node's parameter callback takes a change every 50 ms: every gap > 0.1 ms it sees, and
  how much of each gap the tuning thread ran (its own CPU clock): that part is the wait
  for the interpreter, the rest is the machine taking the CPU away (other processes, the
  hypervisor), which no code of ours changes;
- :func:`realtime_tuning`: the simulator in real time and the controller (separate
  processes or composed), changes every 50 ms for ``duration`` s over the parameter
  service, as ``ros2 param set`` would make them; the gaps between the commands this
  process receives, and the simulator's late commands, against the same run's
  ``duration`` s without changes.
"""

from __future__ import annotations

import sys
import threading
import time

import numpy as np

__all__ = ['interpreter_stalls', 'realtime_tuning']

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


def interpreter_stalls(interval: float, changes: bool, duration: float = 6.0,
                       fresh: bool = False) -> dict:
    """
    Return the gaps a clock-reading thread sees while the controller node takes changes.

    ``interval`` is the interpreter's switch interval for the run, s (restored after);
    ``changes`` False: the same loop without changes (the machine's own stalls); ``fresh``:
    see :func:`zero_set`.
    """
    import domain_coordinator
    import rclpy
    from rclpy.parameter import Parameter

    from tde_fuzzy_controller.ros.controller_node import TdeFuzzyControllerNode
    previous = sys.getswitchinterval()
    context = rclpy.Context()
    with domain_coordinator.domain_id() as domain:
        rclpy.init(context=context, domain_id=domain)
        node = TdeFuzzyControllerNode(context=context, parameter_overrides=[
            Parameter('law', value='tde_fuzzy')])
        stop = threading.Event()
        done = []
        build_s: list[float] = []

        def tune() -> None:
            i = 0
            while not stop.wait(CHANGE_PERIOD):
                i += 1
                t0 = time.perf_counter()
                result = node.set_parameters([Parameter('fis.input.Zero',
                                                        value=zero_set(i, fresh))])[0]
                build_s.append(time.perf_counter() - t0)
                if not result.successful:
                    raise RuntimeError(f'change refused: {result.reason}')
                done.append(i)
        tuner = threading.Thread(target=tune, name='tuner', daemon=True)
        try:
            sys.setswitchinterval(interval)
            if changes:
                tuner.start()
            gaps = []
            held = []    # of each gap: the tuning thread's CPU time, s
            clock = time.pthread_getcpuclockid(tuner.ident) if changes else None
            cpu = time.clock_gettime
            last = time.perf_counter()
            last_cpu = cpu(clock) if changes else 0.0
            end = last + duration
            while last < end:
                now = time.perf_counter()
                now_cpu = cpu(clock) if changes else 0.0
                if now - last > 1e-4:
                    gaps.append(now - last)
                    held.append(now_cpu - last_cpu)
                last = now
                last_cpu = now_cpu
        finally:
            stop.set()
            if changes:
                tuner.join(timeout=5.0)
            sys.setswitchinterval(previous)
            node.destroy_node()
            rclpy.shutdown(context=context)
    out = _gap_figures(np.array(gaps), len(done))
    waits = np.array(held) * 1e3
    out['interpreter_wait_ms'] = {
        'p99': float(np.percentile(waits, 99)) if waits.size else 0.0,
        'max': float(waits.max()) if waits.size else 0.0,
        'over_0.5ms': int((waits > 0.5).sum()), 'total': float(waits.sum())}
    out.update({'switch_interval_ms': interval * 1e3, 'duration_s': duration, 'fresh': fresh,
                'stalled_ms_total': float(np.sum(gaps) * 1e3),
                'change_wall_ms': ({'median': float(np.median(build_s) * 1e3),
                                    'max': float(np.max(build_s) * 1e3)} if build_s else {})})
    return out


def realtime_tuning(processes: str, switch_interval: float | None = None,
                    duration: float = 6.0, law: str = 'tde_fuzzy', fresh: bool = False) -> dict:
    """
    Run real time for ``duration`` s quiet, then ``duration`` s with changes; return gaps.

    ``switch_interval`` (s) is given to the node processes (TDE_SWITCH_INTERVAL); None:
    theirs; ``fresh``: see :func:`zero_set`. Gaps are between the commands received by
    this process (its own stalls included, the same in both halves).
    """
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray
    from tde_msgs.msg import ControllerState

    from tde_experiments.harness import ClosedLoop
    env = None if switch_interval is None else {'TDE_SWITCH_INTERVAL': repr(switch_interval)}
    loop = ClosedLoop(law, sim_params={'mode': 'realtime'}, env=env, processes=processes,
                      node_name='bench_tuning')
    arrivals: list[float] = []
    running = []
    with loop:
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
    accepted = sum(1 for f in futures if f.done() and f.result() and
                   f.result().results[0].successful)
    t = np.array(arrivals)
    out = {'processes': processes, 'switch_interval_s': switch_interval,
           'duration_s': duration, 'fresh': fresh}
    for key, (a, b), n in (('quiet', marks[:2], 0), ('changes', marks[1:], accepted)):
        inside = t[(t >= a) & (t < b)]
        out[key] = _gap_figures(np.diff(inside), n)
        out[key]['command_rate_hz'] = float(inside.size / (b - a))
    out['changes_sent'] = len(futures)
    return out
