"""
The rclpy test harness of the workspace's node tests (in-process, isolated, cleaned up).

Each harness has an rclpy Context of its own on a ROS_DOMAIN_ID reserved machine-wide for
its lifetime (domain_coordinator, as ROS's launch_testing does), with localhost-only
discovery, so that parallel test processes and other engineers' runs on the same machine
never see each other's topics. Use it as a context manager (a pytest fixture yields inside
the ``with``)::

    with RosTestHarness() as ros:
        node = ros.add(MyNode(context=ros.context))
        assert ros.spin_until(lambda: node.ready, timeout=5.0)
"""

from __future__ import annotations

import contextlib
import os
import time
from typing import Callable

import domain_coordinator
import rclpy
from rclpy.node import Node

from tde_ros_utils.spin import make_executor

__all__ = ['RosTestHarness']


class RosTestHarness:
    """
    An rclpy Context on a reserved domain, an executor, and the nodes added to it.

    Parameters
    ----------
    executor : str
        Executor kind (:data:`tde_ros_utils.spin.EXECUTORS`); the tests use
        ``'single_threaded'``, whose ``spin_once`` returns after one callback.
    spin_step : float
        Longest wait of one ``spin_once`` in :meth:`spin_until`, s.
    args : list of str, optional
        Command line given to ``rclpy.init`` (e.g. ``--ros-args`` remappings).

    Attributes (inside the ``with``): ``context``, ``domain_id``, ``executor``, ``polls``
    (functions called after every ``spin_once`` of :meth:`spin_until`, e.g. a fake peer's
    timers).

    """

    def __init__(self, executor: str = 'single_threaded', spin_step: float = 0.01,
                 args: list[str] | None = None):
        self._kind = executor
        self._args = args
        self.spin_step = spin_step
        self.polls: list[Callable[[], None]] = []
        self._nodes: list[Node] = []
        self._stack: contextlib.ExitStack | None = None
        self.context: rclpy.context.Context | None = None
        self.domain_id: int | None = None
        self.executor = None

    def __enter__(self) -> RosTestHarness:
        stack = contextlib.ExitStack()
        try:
            self.domain_id = stack.enter_context(domain_coordinator.domain_id())
            # Read by rcl at init: discovery stays on this host (restored on exit).
            previous = os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')
            os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
            stack.callback(_restore_env, 'ROS_AUTOMATIC_DISCOVERY_RANGE', previous)
            self.context = rclpy.Context()
            rclpy.init(args=self._args, context=self.context, domain_id=self.domain_id)
            stack.callback(self.context.try_shutdown)
            self.executor = make_executor(self._kind, self.context)
            stack.callback(self._destroy_nodes)
            stack.callback(self.executor.shutdown)
        except BaseException:
            stack.close()
            raise
        self._stack = stack
        return self

    def __exit__(self, *exc_info) -> None:
        # Unwound without the test's exception: domain_coordinator's generator catches an
        # OSError thrown into it and would try to reserve another domain instead of exiting.
        stack, self._stack = self._stack, None
        if stack is not None:
            stack.close()

    def add(self, node: Node) -> Node:
        """Spin ``node`` with the others; it is destroyed when the harness exits."""
        self._nodes.append(node)
        self.executor.add_node(node)
        return node

    def create_node(self, name: str, **kwargs) -> Node:
        """Create a plain node named ``name`` in this context and :meth:`add` it."""
        return self.add(rclpy.create_node(name, context=self.context, **kwargs))

    def spin_until(self, predicate: Callable[[], bool], timeout: float = 5.0) -> bool:
        """Spin until ``predicate()`` is true or ``timeout`` s have passed; its last value."""
        end = time.monotonic() + timeout
        while time.monotonic() < end and not predicate():
            self.executor.spin_once(timeout_sec=self.spin_step)
            for poll in self.polls:
                poll()
        return bool(predicate())

    def spin_for(self, seconds: float) -> None:
        """Spin for ``seconds`` s whatever happens."""
        self.spin_until(lambda: False, seconds)

    def _destroy_nodes(self) -> None:
        while self._nodes:
            self._nodes.pop().destroy_node()


def _restore_env(name: str, value: str | None) -> None:
    if value is None:
        os.environ.pop(name, None)
    else:
        os.environ[name] = value
