"""
How the simulator's process spins, chosen by measurement (README, Performance).

In lockstep every control step is one DDS round trip between two processes, so the cost of
the executor and of handing a sample from the DDS thread to Python is paid 500 times per
simulated second. Measured on the 2-core machine (20 s lockstep protocol, no diagnostics
subscribed): rclpy's EventsExecutor takes ~35 % less CPU per step than the
SingleThreadedExecutor, and Fast DDS's synchronous publication saves a thread hand-off per
message.

A node process has more than one thread (the controller's control path and its parameter
node, the simulator's real-time pacing and its executor), and in Python only one of them
runs at a time: a thread that needs the interpreter waits until the holder lets go, at most
the interpreter's switch interval (5 ms by default). A parameter change (validation,
rclpy's handling and, for a new FIS, its table from the build process: ~1.2 ms of Python
here, more under load) would hold the control path up for all of it; with
:data:`SWITCH_INTERVAL` (0.2 ms) the control path waits about that long per slice and the
change is done in slices meanwhile (``bench --sections tuning`` measures both). 0.1 ms
shortened the wait of a lone control step in process (p99 0.31-0.45 against 0.36-0.73 ms
during changes, three runs each), but over ROS in real time, where a step takes the
interpreter several times, it gave more late commands while parameters changed (three
runs each, separate processes and composed), so the nodes keep 0.2 ms.

The garbage collector holds the interpreter too, for a whole collection: a full one over
everything a node process imports (rclpy, numpy, PyBullet) took 20.6 ms, and one came
during a parameter change (measured, ``bench --sections tuning``). Once the nodes are
built, :func:`freeze_start_up_objects` leaves the objects of the start-up out of every
later collection, so that a full one scans only what was made since.
"""

from __future__ import annotations

import gc
import os
import signal
import threading

from typing import Callable

import rclpy
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

__all__ = ['EXECUTORS', 'SWITCH_INTERVAL', 'check_executor', 'freeze_start_up_objects',
           'make_executor', 'prefer_short_switch_interval', 'prefer_synchronous_publication',
           'run_node', 'spin']

EXECUTORS = ('events', 'single_threaded')

#: s, the interpreter's switch interval in a node process (Python's default: 0.005);
#: the environment variable TDE_SWITCH_INTERVAL (s) overrides it.
SWITCH_INTERVAL = 0.0002


def prefer_short_switch_interval() -> float:
    """Set the interpreter's switch interval (:data:`SWITCH_INTERVAL`); return it, s."""
    import sys
    value = float(os.environ.get('TDE_SWITCH_INTERVAL', SWITCH_INTERVAL))
    sys.setswitchinterval(value)
    return sys.getswitchinterval()


def freeze_start_up_objects() -> int:
    """
    Leave every object that exists now out of later garbage collections; return how many.

    Call once the nodes are built. Objects of the start-up that become garbage later are
    still freed by their reference counts; only those in a reference cycle stay (a
    bounded, one-time cost: they were made before the loop started).
    """
    gc.collect()   # what is garbage already is freed, not frozen
    gc.freeze()
    return gc.get_freeze_count()


def prefer_synchronous_publication() -> None:
    """Publish from the calling thread in Fast DDS unless the user chose otherwise."""
    # Must run before rclpy.init(); an exported RMW_FASTRTPS_PUBLICATION_MODE wins.
    os.environ.setdefault('RMW_FASTRTPS_PUBLICATION_MODE', 'SYNCHRONOUS')


def check_executor(kind: str) -> str:
    """Return ``kind`` if it is one of :data:`EXECUTORS`; else ValueError naming them."""
    if kind not in EXECUTORS:
        raise ValueError(f'executor = {kind!r}: choose one of {", ".join(EXECUTORS)}')
    return kind


def make_executor(kind: str, context: rclpy.context.Context) -> Executor:
    """Return an executor of ``kind`` (one of :data:`EXECUTORS`) for ``context``."""
    if check_executor(kind) == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def spin(node: Node, kind: str) -> None:
    """Spin ``node`` until SIGINT or SIGTERM, or until its context shuts down."""
    executor = make_executor(kind, node.context)
    executor.add_node(node)
    # A KeyboardInterrupt raised inside a callback would be reported by the executor as a
    # failed callback; a flag checked between bounded waits ends the loop cleanly instead.
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda signum, frame: stop.set())
                for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        # spin_once in a loop rather than spin(): rclpy 7.1's EventsExecutor.spin()
        # dispatched nothing here (measured).
        while not stop.is_set() and node.context.ok():
            executor.spin_once(timeout_sec=0.1)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def run_node(make_node: Callable[[], Node], name: str, executor: str | Callable[[Node], str],
             args: list[str] | None = None) -> int:
    """
    Run a node process: init, build the node, spin until a signal, clean up; exit code.

    ``executor`` is an executor kind, or a function of the node that returns it (a
    parameter). A ValueError while building the node (a bad parameter) becomes one fatal
    log line under ``name`` and exit code 1 instead of a traceback. rclpy's own signal
    handler is off: it would shut the context down before ``destroy_node()`` can log the
    run's summary and leave rosout errors; :func:`spin` ends on the signal instead.
    """
    prefer_synchronous_publication()
    prefer_short_switch_interval()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    code = 0
    try:
        node = make_node()
        freeze_start_up_objects()
        spin(node, executor if isinstance(executor, str) else executor(node))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as err:
        rclpy.logging.get_logger(name).fatal(f'cannot start: {err}')
        code = 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
