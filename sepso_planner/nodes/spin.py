"""The Jazzy ``main()`` pattern shared by every node: init, spin, clean exit on SIGINT and SIGTERM."""

from __future__ import annotations

import os
import signal
import sys
import threading
import traceback
from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node


def run_node(make_node: Callable[[], Node], args: list[str] | None = None, exit_at_once: bool = False) -> int:
    """Build a node with ``make_node`` and spin it until interrupted; returns the exit code.

    With ``exit_at_once`` the process ends right after the node is destroyed and
    rclpy is shut down, without the interpreter's own teardown: a process that
    held an rclpy 7.1.6 ``LifecycleNode`` with live peers aborted in that teardown
    about half the time ("terminate called without an active exception",
    SIGABRT), after everything of its own had closed cleanly.

    SIGINT raises ``KeyboardInterrupt`` and SIGTERM (rclpy's signal handler)
    ``ExternalShutdownException``: both are a normal stop, exit code 0.  A
    ``ValueError`` raised while building the node (a bad parameter or scenario
    file) is printed as one line and gives exit code 2.  An error raised by a
    callback cut short by the shutdown is part of the stop, not a failure.
    SIGUSR1 prints every thread's stack to stderr and the node goes on: to
    see what a node gone quiet is doing (see :func:`_print_stacks`).

    SIGINT is noted before its ``KeyboardInterrupt``: one that lands while rclpy
    converts a taken message comes back as pybind11's "Unable to convert call
    argument" ``RuntimeError`` (seen once in CI: both nodes of a demo exited 1),
    and that too is a normal stop once SIGINT has come.
    """
    if hasattr(signal, "SIGUSR1"):
        signal.signal(signal.SIGUSR1, _print_stacks)
    signal.signal(signal.SIGINT, _interrupted)  # before rclpy.init, whose own handler then calls this one
    code = _spin(make_node, args)
    if exit_at_once:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


_SIGINT = threading.Event()  # set once SIGINT has come: what fails after it is part of the stop


def _print_stacks(signum, frame) -> None:
    """The SIGUSR1 handler: every thread's stack, most recent call last, to stderr.

    It runs in the main thread at its next Python step, under the GIL, so it
    never reads a frame that another thread is changing. ``faulthandler``'s
    dump, which reads them without the GIL the moment the signal comes, killed
    the planner twice in five storms (a segfault in libpython while a worker
    thread loaded an engine).
    """
    names = {t.ident: t.name for t in threading.enumerate()}
    lines = []
    for ident, stack in sys._current_frames().items():
        lines.append(f"Thread {ident:#x} ({names.get(ident, '?')}), most recent call last:\n")
        lines.extend(traceback.format_stack(stack))
    sys.stderr.write("".join(lines) + "\n")
    sys.stderr.flush()


def _interrupted(signum, frame) -> None:
    """The SIGINT handler: note the interrupt, then raise ``KeyboardInterrupt`` as Python's default does."""
    _SIGINT.set()
    raise KeyboardInterrupt


def _spin(make_node: Callable[[], Node], args: list[str] | None) -> int:
    """``run_node`` up to the exit code: init, spin, destroy, shut down."""
    rclpy.init(args=sys.argv if args is None else args)
    node = None
    try:
        node = make_node()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:
        if node is not None and not rclpy.ok():
            return 0  # shut down mid-callback; see below
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except Exception:
        # SIGTERM shuts the context down from the signal handler, so a callback
        # still running fails to publish (RCLError): part of a normal stop.
        if rclpy.ok() and not _SIGINT.is_set():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
