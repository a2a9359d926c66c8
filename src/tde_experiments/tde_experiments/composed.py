"""
``composed``: the simulator and the controller as ROS nodes in one process.

The same nodes as ``ros2 run puma_sim_bridge sim`` and ``ros2 run tde_fuzzy_controller
controller`` (``puma_sim``, ``tde_fuzzy_controller`` and its companion
``tde_fuzzy_controller_control``), with their topics, parameters and services unchanged, in
one process: a lockstep step then needs no DDS round trip between two processes (Fast DDS
hands a sample to a reader of the same process without a transport) and no process wakes
the other. The parameters come as for the two executables: ``--ros-args --params-file``
with the two YAML files (each keyed by its node), and ``-p NODE:NAME:=VALUE`` or a params
file for one node alone (a plain ``-p NAME:=VALUE`` goes to every node of the process, as
in any ROS process with several nodes).

Threads: the simulator and the controller's control path share one executor in the main
thread (``--executor``, default ``events``: the fastest measured, README Performance), so
a state published by the simulator is answered by the controller's callback in the same
thread, without a hand-off; the controller's parameter node (its parameter services, the
FIS builds, ``~/reset``) spins in a thread of its own on an EventsExecutor, as in its
own process. In real time the simulator's pacing thread runs as in its own process.
``multi_threaded``: one MultiThreadedExecutor spins all three nodes (measured, not the
default).

Lives in tde_experiments, the only package that may import both nodes (README Layout).
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from tde_ros_utils.spin import (freeze_start_up_objects, make_executor,
                                prefer_short_switch_interval, prefer_synchronous_publication)

__all__ = ['COMPOSED_EXECUTORS', 'main']

#: The executors of the composed process; the first is the default (measured fastest).
COMPOSED_EXECUTORS = ('events', 'single_threaded', 'multi_threaded')


def _split(argv: list[str]) -> tuple[list[str], list[str]]:
    """Return (our options, ROS arguments from ``--ros-args`` on) of a command line."""
    if '--ros-args' in argv:
        i = argv.index('--ros-args')
        return argv[:i], argv[i:]
    return argv, []


def main(argv: list[str] | None = None) -> int:
    """Run both nodes in this process until SIGINT/SIGTERM; return the exit code."""
    from puma_sim_bridge.node import PumaSimNode
    from tde_fuzzy_controller.ros.controller_node import TdeFuzzyControllerNode

    argv = list(sys.argv[1:] if argv is None else argv)
    ours, ros_args = _split(argv)
    parser = argparse.ArgumentParser(prog='composed', description=__doc__.splitlines()[1])
    parser.add_argument('--executor', choices=COMPOSED_EXECUTORS, default='events',
                        help='executor of the simulator and the control path (default: '
                             'events, measured fastest)')
    args = parser.parse_args(ours)
    prefer_synchronous_publication()
    prefer_short_switch_interval()   # a parameter change holds the loop up ~0.2 ms at a time
    # rclpy's signal handler would shut the context down before the nodes log their
    # summaries (as in tde_ros_utils.spin.run_node); a flag ends the loop instead.
    rclpy.init(args=['composed'] + ros_args, signal_handler_options=SignalHandlerOptions.NO)
    sim = controller = None
    executors = []
    threads = []
    stop = threading.Event()
    previous = {sig: signal.signal(sig, lambda signum, frame: stop.set())
                for sig in (signal.SIGINT, signal.SIGTERM)}
    code = 0
    try:
        sim = PumaSimNode()
        controller = TdeFuzzyControllerNode(spin_control=False)
        context = sim.context
        if args.executor == 'multi_threaded':
            hot = MultiThreadedExecutor(context=context)
            hot.add_node(controller)
        else:
            hot = make_executor(args.executor, context)
            # The parameter node apart, as in the controller's own process (and, as there,
            # on the EventsExecutor: fewer late commands while parameters change).
            parameters = make_executor('events', context)
            parameters.add_node(controller)
            executors.append(parameters)

            def spin_parameters() -> None:
                try:
                    while not stop.is_set() and context.ok():
                        parameters.spin_once(timeout_sec=0.1)
                except ExternalShutdownException:
                    pass
            threads.append(threading.Thread(target=spin_parameters, name='parameters',
                                            daemon=True))
        executors.insert(0, hot)
        hot.add_node(sim)
        hot.add_node(controller.control_node)
        freeze_start_up_objects()   # a full collection would hold the loop (spin.py)
        for thread in threads:
            thread.start()
        # spin_once in a loop: rclpy 7.1's EventsExecutor.spin() dispatched nothing here
        # (tde_ros_utils.spin); the bounded wait lets a signal end the loop.
        while not stop.is_set() and context.ok():
            hot.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as err:
        rclpy.logging.get_logger('composed').fatal(f'cannot start: {err}')
        code = 1
    finally:
        stop.set()
        for thread in threads:
            thread.join(timeout=2.0)
        for executor in executors:
            executor.shutdown()
        for node in (controller, sim):
            if node is not None:
                node.destroy_node()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
