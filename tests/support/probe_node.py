"""The base of a test's own ROS node: own Context on the test's domain, spun on a thread, messages kept by kind."""

from __future__ import annotations

import threading
import time
from collections import defaultdict
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from support.processes import wait_for


class ProbeNode:
    """Create endpoints on ``self.node`` in a subclass's ``__init__``, then call ``start``."""

    def __init__(self, domain_id: int, name: str):
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.context)
        self.lock = threading.Lock()
        self.seen: dict[str, list[tuple[float, Any]]] = defaultdict(list)
        self.executor = SingleThreadedExecutor(context=self.context)
        self._running = False
        self.thread = threading.Thread(target=self._spin, daemon=True)

    def start(self) -> None:
        """Spin the node on its thread."""
        self.executor.add_node(self.node)
        self._running = True
        self.thread.start()

    def _spin(self) -> None:
        while self._running and self.context.ok():
            self.executor.spin_once(timeout_sec=0.02)

    def keeper(self, kind: str) -> Callable[[Any], None]:
        """A callback that keeps each message under ``kind``, with the time it came."""
        return lambda msg: self.keep(kind, msg)

    def keep(self, kind: str, msg: Any) -> None:
        with self.lock:
            self.seen[kind].append((time.monotonic(), msg))

    def messages(self, kind: str) -> list[Any]:
        """Messages kept so far of a kind."""
        with self.lock:
            return [m for _, m in self.seen[kind]]

    def arrivals(self, kind: str) -> list[float]:
        """When each message of a kind came (monotonic seconds)."""
        with self.lock:
            return [t for t, _ in self.seen[kind]]

    def call(
        self, client: Any, request: Any, timeout: float = 30.0, what: str = 'the service answer', resend: bool = True
    ) -> Any:
        """Call a service and return its answer; with ``resend`` (idempotent services) send it again every 3 s.

        A request sent just after discovery can lose its answer (the server has not yet matched the client's
        reply reader) and a loaded machine stretches that window, so one lost answer must not fail a test.
        """
        wait_for(client.service_is_ready, timeout, what=f'{what} (service ready)')
        deadline = time.monotonic() + timeout
        futures = []
        while time.monotonic() < deadline:
            futures.append(client.call_async(request))
            again = time.monotonic() + 3.0 if resend else deadline
            while time.monotonic() < min(again, deadline):
                answered = next((f for f in futures if f.done()), None)
                if answered is not None:
                    return answered.result()
                time.sleep(0.05)
        raise TimeoutError(f'timed out after {timeout:g} s waiting for {what} ({len(futures)} requests sent)')

    def close(self) -> None:
        self._running = False
        if self.thread.is_alive():
            self.thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)
