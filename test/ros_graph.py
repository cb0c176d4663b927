"""Helpers for tests that run a ROS graph: an isolated domain per test and waits that poll."""

from __future__ import annotations

import itertools
import gc
import os
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor

_counter = itertools.count()


def unique_domain_id() -> int:
    """A domain id no other test of this run (or a parallel run) uses: from the pid and a counter."""
    return 1 + (os.getpid() * 7 + next(_counter)) % 200


class Graph:
    """An rclpy context on its own domain with one executor; nodes added to it spin together."""

    def __init__(self, domain_id: int | None = None, args: list[str] | None = None):
        self.domain_id = unique_domain_id() if domain_id is None else domain_id
        self.context = rclpy.Context()
        rclpy.init(args=args or [], context=self.context, domain_id=self.domain_id)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes = []

    def add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, predicate, timeout: float = 10.0, step: float = 0.05) -> bool:
        """Spin until ``predicate()`` is true; False if ``timeout`` seconds pass first."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                return False
            self.executor.spin_once(timeout_sec=step)
        return True

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)

    def close(self) -> None:
        for node in self.nodes:
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.context)
        # An in-process planner freezes the heap once its engines are built (gc.freeze), itself and its
        # context included, so after destroy_node their reference cycles would never be collected and
        # each closed graph would keep a DDS participant open (12 descriptors); later graph tests in the
        # same process then stopped hearing their subprocess nodes.  Thaw and collect them here.
        gc.unfreeze()
        gc.collect()
