"""
How the simulator's process spins, chosen by measurement (README, Performance).

In lockstep every control step is one DDS round trip between two processes, so the cost of
the executor and of handing a sample from the DDS thread to Python is paid 500 times per
simulated second. Measured on the 2-core machine (20 s lockstep protocol, no diagnostics
subscribed): rclpy's EventsExecutor takes ~35 % less CPU per step than the
SingleThreadedExecutor, and Fast DDS's synchronous publication saves a thread hand-off per
message.
"""

from __future__ import annotations

import os

import rclpy
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.node import Node

__all__ = ['EXECUTORS', 'make_executor', 'prefer_synchronous_publication', 'spin']

EXECUTORS = ('events', 'single_threaded')


def prefer_synchronous_publication() -> None:
    """Publish from the calling thread in Fast DDS unless the user chose otherwise."""
    # Must run before rclpy.init(); an exported RMW_FASTRTPS_PUBLICATION_MODE wins.
    os.environ.setdefault('RMW_FASTRTPS_PUBLICATION_MODE', 'SYNCHRONOUS')


def make_executor(kind: str, context: rclpy.context.Context) -> Executor:
    """Return an executor of ``kind`` (one of :data:`EXECUTORS`) for ``context``."""
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    if kind == 'single_threaded':
        return SingleThreadedExecutor(context=context)
    raise ValueError(f'executor = {kind!r}: choose one of {", ".join(EXECUTORS)}')


def spin(node: Node, kind: str) -> None:
    """Spin ``node`` until its context shuts down (KeyboardInterrupt passes through)."""
    executor = make_executor(kind, node.context)
    executor.add_node(node)
    # spin_once in a loop rather than spin(): rclpy 7.1's EventsExecutor.spin() dispatched
    # nothing here (measured), and the bounded wait lets Ctrl-C through.
    while node.context.ok():
        executor.spin_once(timeout_sec=0.1)
