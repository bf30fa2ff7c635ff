"""A two-process round trip of an ebts_msgs message, for the workspace tests.

``echo`` republishes every Genome it receives on /ebts_test/ping to
/ebts_test/pong. ``ping`` publishes a Genome until the echo comes back equal,
prints ROUNDTRIP_OK and exits 0 (or exits 1 after a timeout). Both print READY
once their endpoints exist, then keep running until the round trip is done
(``ping``) or they are interrupted (``echo``).
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSProfile, ReliabilityPolicy

from ebts_msgs.msg import Genome

QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def expected() -> Genome:
    msg = Genome()
    msg.run_id = 'roundtrip'
    msg.generation = 7
    msg.index = 3
    msg.bits = [1, 0, 1, 1, 0, 0, 1, 0] * 16
    return msg


def main() -> int:
    mode, hold = sys.argv[1], float(sys.argv[2]) if len(sys.argv) > 2 else 0.0
    rclpy.init()
    node = rclpy.create_node(f'ebts_roundtrip_{mode}')
    try:
        if mode == 'echo':
            pub = node.create_publisher(Genome, '/ebts_test/pong', QOS)
            node.create_subscription(Genome, '/ebts_test/ping', pub.publish, QOS)
            print('READY', flush=True)
            rclpy.spin(node)
            return 0
        got: list[Genome] = []
        pub = node.create_publisher(Genome, '/ebts_test/ping', QOS)
        node.create_subscription(Genome, '/ebts_test/pong', got.append, QOS)
        print('READY', flush=True)
        want = expected()
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline:
            pub.publish(want)
            rclpy.spin_once(node, timeout_sec=0.2)
            if any(
                m.run_id == want.run_id
                and m.generation == want.generation
                and m.index == want.index
                and list(m.bits) == list(want.bits)
                for m in got
            ):
                print('ROUNDTRIP_OK', flush=True)
                # stay alive a moment so the test can inspect this process's sockets
                end = time.monotonic() + hold
                while time.monotonic() < end:
                    rclpy.spin_once(node, timeout_sec=0.1)
                return 0
        print('ROUNDTRIP_TIMEOUT', flush=True)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
