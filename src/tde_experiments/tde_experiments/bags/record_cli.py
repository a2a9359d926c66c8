"""
``record``: record topics into a rosbag2 bag, for machines without ``ros2 bag``.

    record -o OUTDIR [--duration S] [--all | TOPIC ...] [--storage {mcap,sqlite3}]
           [--time-source {header,receive}] [--use-sim-time] [--depth N]
           [--config-from NODE | --no-config] [--wait S] [--keep-history] [--ros-args ...]

Records the given topics (their types are discovered from the graph; a topic that has no
publisher yet is subscribed as soon as one appears) or, with ``--all``, every topic that
appears, into the bag directory OUTDIR (mcap storage, the Jazzy default; it must not exist),
until ``--duration`` wall-clock seconds have passed or Ctrl-C (SIGINT) or SIGTERM. Then the bag
is closed cleanly (index, metadata.yaml) and the message count of every topic is printed. The
bag opens in ``ros2 bag info`` / ``ros2 bag play`` and in ``report``.

``--duration`` counts from the moment the recording has begun: every requested topic
subscribed and matched to a publisher (each topic is written from its own match on, the
earlier ones a little longer), or, if some never appear, ``--wait`` seconds after start-up
(they are still subscribed when they appear); with ``--all``, from the first look at the
graph. The summary says when that was, and each topic's span of bag time: with header stamps
in sim time that span is simulated time, which in a real-time simulation that stalls runs
slower than the wall clock. Transient-local history of stamped topics from before the
recording is not recorded (``--keep-history`` records it; :mod:`tde_experiments.bags.recorder`).

Bag timestamps are the messages' header stamps (sim time in sim-time runs), see
:mod:`tde_experiments.bags.recorder`; ``--time-source receive`` gives rosbag2's receive time.
The parameters of the controller node (``--config-from``, default ``/tde_fuzzy_controller``)
are read when recording starts and again when it stops, and stored in the bag's
``custom_data`` as the run configuration (``report`` uses m_bar, kp and kd from it).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
import time
from typing import Optional, Sequence

__all__ = ['main']


class _ParameterProbe:
    """Read all parameters of a remote node without blocking the recording loop."""

    def __init__(self, node, target: str):
        from rclpy.parameter_client import AsyncParameterClient
        self.target = target
        self.values: Optional[dict] = None
        self._client = AsyncParameterClient(node, target)
        self._future = None
        self._names: list[str] = []
        self._stage = 'idle'

    def poll(self) -> None:
        """Advance the look-up by one stage if its answer has arrived."""
        from rclpy.parameter import parameter_value_to_python
        if self._stage == 'idle':
            if self._client.services_are_ready():
                self._future = self._client.list_parameters()
                self._stage = 'list'
            return
        if self._future is None or not self._future.done():
            return
        result = self._future.result()
        if result is None:
            self._stage = 'failed'
        elif self._stage == 'list':
            self._names = sorted(result.result.names)
            self._future = self._client.get_parameters(self._names)
            self._stage = 'get'
        elif self._stage == 'get':
            values = {}
            for name, value in zip(self._names, result.values):
                try:
                    values[name] = parameter_value_to_python(value)
                except RuntimeError:
                    continue
            self.values = values
            self._stage = 'done'

    def refresh(self, spin_once, timeout: float) -> None:
        """Read the parameters again, spinning with ``spin_once`` for at most ``timeout`` s."""
        if not self._client.services_are_ready():
            return
        self._stage = 'idle'
        end = time.monotonic() + timeout
        while self._stage not in ('done', 'failed') and time.monotonic() < end:
            self.poll()
            spin_once(0.02)

    def destroy(self) -> None:
        """Destroy the service clients."""
        try:
            self._client.destroy()
        except Exception:  # noqa: B902 -- best effort at shutdown
            pass


def _all_matched(recorder) -> bool:
    """Return True once no requested topic is pending and each has a matched publisher."""
    return not recorder.pending and all(recorder.matched().values())


def _print_counts(recorder, began: float, elapsed: float) -> None:
    counts = recorder.counts
    types = recorder.topics
    timing = recorder.timing
    width = max([len('topic')] + [len(t) for t in counts])
    print(f'\n{"topic":<{width}}  {"messages":>9}  {"first [s]":>9}  {"bag span [s]":>12}  type')
    for name in sorted(counts):
        t = timing[name]
        # First message in wall time from the start of the recording; span in bag time.
        first = f'{t.first_message - began:+9.3f}' if t.first_message is not None else \
            f'{"-":>9}'
        span = f'{(t.last_stamp_ns - t.first_stamp_ns) * 1e-9:12.3f}' \
            if t.first_stamp_ns is not None else f'{"-":>12}'
        print(f'{name:<{width}}  {counts[name]:>9}  {first}  {span}  {types[name]}')
    total = sum(counts.values())
    rate = total / elapsed if elapsed > 0 else 0.0
    print(f'\n{total} messages on {len(counts)} topics in {elapsed:.2f} s of wall time from '
          f'the start of the recording ({rate:.0f} msg/s) -> {recorder.path}')
    for name in recorder.pending:
        print(f'record: warning: {name} never appeared in the graph; not recorded',
              file=sys.stderr)
    for name, reason in recorder.skipped.items():
        print(f'record: warning: {name} not recorded: {reason}', file=sys.stderr)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the command line; return the exit status."""
    from tde_ros_utils.spin import EXECUTORS, make_executor
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    from rclpy.utilities import remove_ros_args

    from tde_experiments.bags.recorder import BagRecorder

    full = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(
        prog='record', description='Record topics into a rosbag2 bag (mcap), like '
        '`ros2 bag record`, without rosbag2. Ctrl-C stops and closes the bag.')
    parser.add_argument('topics', nargs='*', metavar='TOPIC', help='topics to record')
    parser.add_argument('-a', '--all', action='store_true', help='record every topic')
    parser.add_argument('-o', '--output', required=True, metavar='OUTDIR',
                        help='bag directory to create (must not exist)')
    parser.add_argument('-d', '--duration', type=float, default=None, metavar='S',
                        help='stop after S seconds of wall time (default: until Ctrl-C)')
    parser.add_argument('-s', '--storage', choices=('mcap', 'sqlite3'), default='mcap',
                        help='storage plugin (default mcap)')
    parser.add_argument('--time-source', choices=('header', 'receive'), default='header',
                        help='bag timestamps: message header stamps (default) or receive '
                             'time (as rosbag2)')
    parser.add_argument('--use-sim-time', action='store_true',
                        help='the recorder node uses /clock (affects receive times)')
    parser.add_argument('--depth', type=int, default=5000,
                        help='subscription queue depth (default 5000)')
    parser.add_argument('--config-from', default='/tde_fuzzy_controller', metavar='NODE',
                        help='node whose parameters are stored as the run configuration '
                             '(default /tde_fuzzy_controller)')
    parser.add_argument('--no-config', action='store_true',
                        help='store no run configuration')
    parser.add_argument('--include-hidden', action='store_true',
                        help='with --all, also record hidden topics')
    parser.add_argument('--wait', type=float, default=10.0, metavar='S',
                        help='begin the recording (and the --duration) at the latest S s '
                             'after start-up even if some topics have no publisher yet '
                             '(default 10)')
    parser.add_argument('--keep-history', action='store_true',
                        help='also record the transient-local history of stamped topics '
                             'from before the recording (at its header stamps)')
    parser.add_argument('--executor', choices=EXECUTORS, default='events',
                        help='rclpy executor, as the nodes\' executor parameter (default: '
                             'the events executor, ~3x faster)')
    args = parser.parse_args(remove_ros_args(['record'] + full)[1:])
    if not args.all and not args.topics:
        parser.error('give topics to record or --all')
    if args.duration is not None and not args.duration > 0:
        parser.error('--duration must be > 0')
    if not args.wait >= 0:
        parser.error('--wait must be >= 0')
    if os.path.exists(args.output):
        print(f'record: error: {args.output} exists already; choose a new directory',
              file=sys.stderr)
        return 1

    context = rclpy.Context()
    rclpy.init(args=['record'] + full, context=context,
               signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    previous = {}

    def on_signal(signum, frame):
        if stop.is_set():  # a second Ctrl-C: give up waiting (the bag is still closed)
            raise KeyboardInterrupt
        stop.set()

    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            previous[sig] = signal.signal(sig, on_signal)
    node = None
    executor = None
    probe = None
    recorder = None
    try:
        overrides = []
        if args.use_sim_time:
            from rclpy.parameter import Parameter
            overrides.append(Parameter('use_sim_time', Parameter.Type.BOOL, True))
        node = rclpy.create_node('bag_recorder', context=context,
                                 parameter_overrides=overrides)
        # A short discovery period: a topic found in the graph is subscribed within 0.1 s.
        recorder = BagRecorder(node, args.output, args.topics, all_topics=args.all,
                               storage=args.storage, time_source=args.time_source,
                               depth=args.depth, include_hidden=args.include_hidden,
                               discovery_period=0.1, keep_history=args.keep_history)
        executor = make_executor(args.executor, context)
        executor.add_node(node)
        if not args.no_config:
            probe = _ParameterProbe(node, args.config_from)

        def spin_once(timeout: float) -> None:
            executor.spin_once(timeout_sec=timeout)

        recorder.start()
        launched = time.monotonic()
        what = 'all topics' if args.all else ', '.join(args.topics)
        limit = f' for {args.duration:g} s' if args.duration else ' (Ctrl-C to stop)'
        print(f'record: recording {what} to {args.output}{limit}', flush=True)
        # The recording (and --duration) begins once every topic is matched: before the
        # graph is known, a duration counted from start-up would be spent on discovery.
        began = None if not args.all else launched
        while not stop.is_set():
            now = time.monotonic()
            if began is None and (_all_matched(recorder) or now - launched >= args.wait):
                began = now
                missing = [n for n in args.topics if recorder.resolve(n) in recorder.pending
                           or not recorder.matched().get(recorder.resolve(n))]
                note = f'; no publisher yet: {", ".join(missing)}' if missing else ''
                print(f'record: recording began {began - launched:.2f} s after start-up'
                      f'{note}', flush=True)
            remaining = None if args.duration is None or began is None else \
                began + args.duration - now
            if remaining is not None and remaining <= 0:
                break
            spin_once(0.1 if remaining is None else min(0.1, remaining))
            if probe is not None and probe.values is None:
                probe.poll()
        started = launched if began is None else began
        elapsed = time.monotonic() - started
        if probe is not None:
            probe.refresh(spin_once, timeout=1.0)
            if probe.values is not None:
                recorder.set_run_config({'node': args.config_from,
                                         'parameters': probe.values})
        recorder.close()
        _print_counts(recorder, started, elapsed)
        return 0
    except (OSError, ValueError, RuntimeError) as err:
        print(f'record: error: {err}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    finally:
        if recorder is not None:
            recorder.close()
        if probe is not None:
            probe.destroy()
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
        for sig, handler in previous.items():
            signal.signal(sig, handler)


if __name__ == '__main__':
    sys.exit(main())
