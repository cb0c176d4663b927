#!/usr/bin/env python3
"""What a node joining the graph does to a running stream, with no node of this package in it.

A talker process publishes at ``--rate`` Hz, this process listens, and a
third process that creates one bare node (no publisher, no subscription)
starts ``--joins`` times, one after the other. For each join it prints the
longest gap between two received messages and the longest delivery (from the
talker's publishing, the middleware's source timestamp, to reception).

It is the check behind the robustness benchmark's 300-350 ms stalls. With
``--transport shm`` (rmw_fastrtps's LOCALHOST pair) the sender opens the
joining participant's shared-memory port; the port's health check can sleep
333 ms there with the transport's locks held, and the stream stops. Measured
on the 2-core machine (fourteenth session, 20 joins each): shm 3 to 5 of 20
joins with a gap of 286-360 ms; udp (``config/fastdds_loopback_udp.xml``)
0 of 20, every gap 36-42 ms.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

from sepso_planner.demo import processes


def stream_figures(received: list[tuple[float, float]], launched: float) -> dict:
    """Longest gap between receptions, when it began (s after ``launched``), and longest delivery, from
    ``(received, published)`` pairs in seconds."""
    gaps = [(b[0] - a[0], a[0] - launched) for a, b in zip(received, received[1:])]
    gap, at = max(gaps, default=(0.0, 0.0))
    return {"gap_ms": 1e3 * gap, "gap_at_s": at,
            "delivery_ms": 1e3 * max((r - p for r, p in received), default=0.0)}


def talk(rate: float) -> None:
    import rclpy
    from std_msgs.msg import String

    rclpy.init()
    node = rclpy.create_node("join_stall_talker")
    pub = node.create_publisher(String, "join_stall", 1)
    node.create_timer(1.0 / rate, lambda: pub.publish(String(data="tick")))
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    rclpy.try_shutdown()


def spin_for(node, seconds: float) -> None:
    """Run ``node``'s callbacks for ``seconds``."""
    import rclpy

    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.01)


def join(seconds: float) -> None:
    import rclpy

    rclpy.init()
    node = rclpy.create_node("join_stall_joiner")
    spin_for(node, seconds)
    node.destroy_node()
    rclpy.try_shutdown()


def listen(args) -> None:
    import rclpy
    from std_msgs.msg import String

    received: list[tuple[float, float]] = []

    def on_message(msg, info) -> None:
        received.append((info["received_timestamp"] * 1e-9, info["source_timestamp"] * 1e-9))

    rclpy.init()
    node = rclpy.create_node("join_stall_listener")
    node.create_subscription(String, "join_stall", on_message, 10)
    talker = subprocess.Popen([sys.executable, __file__, "--role", "talk", "--rate", str(args.rate)])

    try:
        spin_for(node, 5.0)  # the talker's start-up and discovery
        print(f"{'join':>4} {'gap ms':>8} {'at s':>6} {'delivery ms':>12}", flush=True)
        for k in range(args.joins):
            received.clear()
            launched = time.time()
            joiner = subprocess.Popen([sys.executable, __file__, "--role", "join", "--seconds", str(args.seconds)])
            spin_for(node, args.seconds + 2.0)
            joiner.wait()
            f = stream_figures(received, launched)
            print(f"{k:4d} {f['gap_ms']:8.0f} {f['gap_at_s']:6.2f} {f['delivery_ms']:12.0f}", flush=True)
    finally:
        talker.terminate()
        talker.wait()
        node.destroy_node()
        rclpy.try_shutdown()


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--joins", type=int, default=20)
    p.add_argument("--rate", type=float, default=30.0, help="talker rate, Hz (default 30)")
    p.add_argument("--seconds", type=float, default=8.0, help="how long each joining node lives (default 8)")
    p.add_argument("--transport", choices=processes.TRANSPORTS, default="shm",
                   help="shm: rmw_fastrtps's LOCALHOST shared memory and UDP (default); udp: loopback UDP alone")
    p.add_argument("--role", choices=("listen", "talk", "join"), default="listen", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.role == "listen":
        print(f"transport: {args.transport}", flush=True)
        os.environ.update(processes.node_environment(processes.unique_domain_id(), args.transport))  # children inherit
        listen(args)
    elif args.role == "talk":
        talk(args.rate)
    else:
        join(args.seconds)


if __name__ == "__main__":
    main()
