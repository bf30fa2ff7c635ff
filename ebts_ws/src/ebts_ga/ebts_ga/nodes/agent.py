"""``ros2 run ebts_ga agent``: one robot or fingertip driven by an evolved behavior table.

It runs on the robot's own computer (no PyBullet, no simulator): it reads
the robot's standard sensor topics in its namespace, turns them into the
table's sensor bits (ebts_ga.ros.sensor_codec), looks up the row, commands
the actuators, and publishes each step as ``trace`` (ebts_msgs/AgentStep).

A lifecycle node: *configure* loads and checks the table (a file, or the
first table on a latched topic), *activate* starts acting, *deactivate*
commands a stop. With ``autostart`` (default) it configures and activates
itself; a table for another task or bit layout, or one evolved under other
readings of the task model than ``task_params`` gives (``direction_frame``,
``robot_contact``, ``photo_occlusion``), ends it with one line and status 2
before anything is published.

Steps: with ``sync:=stamp`` (simulation, lockstep) one step per stamp at
which every input has a reading; with ``sync:=latest`` (a real robot) one
step every 1/``rate`` s on the newest readings. With no complete input for
``sensor_timeout`` seconds it commands a stop and says so once. A table that
arrives on ``table_topic`` takes effect between two steps; with a run key
(``auth_key_file``) only a table signed with it does (tables from files are
the user's own and need no signature).
"""

from __future__ import annotations

import functools
import json
import sys
import threading
import time
from collections import Counter
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn

from ebts_msgs.msg import AgentStep
from ebts_msgs.msg import BehaviorTable as BehaviorTableMsg

from ..core import BehaviorTable, TableFileError, TableSpec, get_task, load_table
from ..core.tasks import Task, TaskParams
from ..ros import interfaces as ifc
from ..ros.convert import agent_step_msg, bits_from_msg
from ..ros.node_main import frame_executor, node_main
from ..ros.parameters import declare_and_read, usage_text
from ..ros.sensor_codec import Codec, Decoded, UnusableReadingError, codec_for
from ..ros.signing import Signer
from ..run.config import SettingsError, parse_task_params
from ..run.key import key_path, load_key

PARAMETERS: dict[str, tuple[object, str]] = {
    'table': ('', 'table JSON file to run'),
    'table_topic': ('', 'or: follow this latched BehaviorTable topic, e.g. /ebts/best_table'),
    'auth_key_file': ('', "run key: take tables from table_topic only when signed with it ('' = $EBTS_AUTH_KEY_FILE)"),
    'task': ('', "task of the table: collective or hand ('' = the table file's)"),
    'task_params': ('', "JSON object overriding the task's parameters (geometry, speeds, thresholds)"),
    'finger': (1, 'hand: which finger of the task layout this fingertip is (1-based)'),
    'joint_names': ('', "hand: the finger's two joints, comma-separated ('' = finger<i>_base,finger<i>_elbow)"),
    'ir_max_range': (-1.0, 'collective: an IR range [m] up to which the bit is 1 (negative = the task ir_range)'),
    'light_threshold': (0.0, 'collective: illuminance [lx] above which a photo bit is 1'),
    'sync': ('stamp', 'stamp: one step per stamp every input has; latest: step at rate on the newest readings'),
    'rate': (10.0, 'steps per second with sync:=latest'),
    'sensor_qos': ('reliable', 'QoS of the sensor subscriptions: reliable (simulation) or sensor_data (best effort)'),
    'sensor_timeout': (1.0, 'seconds without complete input after which the agent commands a stop'),
    'frame_id': ('', "frame of the commands and trace ('' = <namespace>/base_link)"),
    'autostart': (True, 'configure and activate at start (false: wait for lifecycle transitions)'),
}


MAX_PENDING_STAMPS = 64  # incomplete sets of readings kept while waiting for their other topics


class AgentError(ValueError):
    """The agent cannot run: bad parameters or a table that does not fit; the message says why."""


def _table_from_msg(msg: BehaviorTableMsg, spec: TableSpec, params: TaskParams) -> BehaviorTable:
    if (
        msg.task != spec.task
        or list(msg.sensors) != list(spec.sensors.names)
        or list(msg.actuators) != list(spec.actuators.names)
    ):
        raise AgentError(
            f'a table for task {msg.task!r} with sensors {list(msg.sensors)} does not fit '
            f'task {spec.task!r} with sensors {list(spec.sensors.names)}'
        )
    try:
        readings = json.loads(msg.readings_json) if msg.readings_json else None
    except json.JSONDecodeError:
        raise AgentError(f'a table whose readings_json is not JSON: {msg.readings_json[:80]!r}') from None
    if readings is not None and not isinstance(readings, dict):
        raise AgentError(f'a table whose readings_json is not a JSON object: {msg.readings_json[:80]!r}')
    _check_readings(params, readings, f'a table of run {msg.run_id!r}')
    return BehaviorTable(spec, bits_from_msg(msg.genome))


def _check_readings(params: TaskParams, readings: dict[str, Any] | None, what: str) -> None:
    """AgentError unless a table recorded with ``readings`` was evolved under this agent's model."""
    mismatch = params.reading_mismatch(readings)
    if mismatch:
        theirs = params.readings_from_record(readings)
        raise AgentError(
            f'{what} was evolved under other readings of the task model: {mismatch}; '
            f"run it with -p \"task_params:='{json.dumps(theirs)}'\" to apply it as evolved"
        )


class Agent(LifecycleNode):
    """Applies a behavior table to one agent's sensor topics."""

    def __init__(self) -> None:
        super().__init__('ebts_agent')
        self.values = declare_and_read(self, PARAMETERS)
        self.table: BehaviorTable | None = None
        self.codec: Codec | None = None
        self.task: Task | None = None
        self.params: TaskParams | None = None
        self.readings: dict[str, Any] = {}  # newest reading per input (sync:=latest)
        self.received_at: dict[str, float] = {}
        self.pending: dict[tuple[int, int], dict[str, Any]] = {}  # readings by stamp (sync:=stamp)
        self.last_stamp: tuple[int, int] | None = None
        self.last_complete = time.monotonic()
        self.stopped = True  # nothing commanded yet: the watchdog arms with the first step
        self.active = False
        self.steps = 0
        self.rejected: Counter[str] = Counter()
        self.failure = ''
        self.signer = Signer(None)
        ns = self.get_namespace()
        self.agent_name = ns
        self.frame_id = str(self.values['frame_id']) or f'{ns.strip("/") or "agent"}/base_link'

    # -- lifecycle -------------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Load and check the table and the conversion parameters; create the endpoints."""
        try:
            self._configure()
        except (AgentError, SettingsError, TableFileError, ValueError) as exc:
            self.failure = str(exc)
            return TransitionCallbackReturn.FAILURE
        return super().on_configure(state)

    def _configure(self) -> None:
        v = self.values
        table_file, table_topic = str(v['table']), str(v['table_topic'])
        if bool(table_file) == bool(table_topic):
            raise AgentError('give exactly one of table (a file) and table_topic')
        if str(v['sync']) not in ('stamp', 'latest'):
            raise AgentError(f"sync must be stamp or latest, got {v['sync']!r}")
        if str(v['sensor_qos']) not in ('reliable', 'sensor_data'):
            raise AgentError(f"sensor_qos must be reliable or sensor_data, got {v['sensor_qos']!r}")
        for name in ('rate', 'sensor_timeout'):
            if not float(v[name]) > 0:
                raise AgentError(f'{name} must be > 0, got {v[name]}')
        record = None
        if v['task']:
            self.task = get_task(str(v['task']))
            if table_file:  # one line naming the file and how it does not fit the task
                record = load_table(table_file, expect=self.task.spec)
        elif table_file:
            record = load_table(table_file)
            self.task = get_task(record.spec.task)
        else:
            raise AgentError('table_topic needs task (collective or hand)')
        params = self.task.params(parse_task_params(str(v['task_params'])))
        if record is not None:
            _check_readings(params, record.readings, f'table {table_file}')
            self.table = record.table
        self.params = params
        self.codec = codec_for(
            params,
            int(v['finger']) - 1,
            ir_max_range=float(v['ir_max_range']),
            light_threshold=float(v['light_threshold']),
            joint_names=[n.strip() for n in str(v['joint_names']).split(',') if n.strip()],
        )
        self.codec.prepare()  # before subscribing: the world starts once every agent reads its sensors
        self.pub_command = self.create_lifecycle_publisher(
            self.codec.COMMAND_TYPE, self.codec.COMMAND_TOPIC, ifc.COMMANDS
        )
        self.pub_trace = self.create_lifecycle_publisher(AgentStep, 'trace', ifc.COMMANDS)
        sensor_qos = ifc.SENSORS if str(v['sensor_qos']) == 'reliable' else ifc.SENSOR_DATA
        for topic, msg_type in self.codec.inputs.items():
            self.create_subscription(msg_type, topic, functools.partial(self._on_reading, topic), sensor_qos)
        if table_topic:
            self.signer = Signer(load_key(key_path(str(v['auth_key_file']))))
            self.create_subscription(BehaviorTableMsg, table_topic, self._on_table, ifc.LATCHED)
        if str(v['sync']) == 'latest':
            self.create_timer(1.0 / float(v['rate']), self._step_latest)
        self.create_timer(min(0.1, float(v['sensor_timeout']) / 2), self._watch_inputs)

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Start acting on readings."""
        result = super().on_activate(state)
        self.active = True
        self.last_complete = time.monotonic()
        return result

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Command a stop, then stop acting."""
        if self.codec is not None and self.active:
            self.pub_command.publish(self.codec.stop(self._now(), self.frame_id))
        self.active = False
        return super().on_deactivate(state)

    # -- inputs ----------------------------------------------------------------------------
    def _on_table(self, msg: BehaviorTableMsg) -> None:
        assert self.task is not None
        why = self.signer.refusal(msg)
        if why:
            self._reject('table', f'a table on {self.values["table_topic"]} is {why}; the table in use stays')
            return
        try:
            assert self.params is not None
            table = _table_from_msg(msg, self.task.spec, self.params)
        except ValueError as exc:
            self._reject('table', f'{exc}; the table in use stays')
            return
        changed = self.table is None or not np.array_equal(table.genome, self.table.genome)
        self.table = table  # callbacks run one at a time: the swap falls between two steps
        if changed:
            self.get_logger().info(
                f'table from {self.values["table_topic"]}: run {msg.run_id!r}, generation '
                f'{msg.generation}, fitness {msg.fitness:.3f}'
            )

    def _on_reading(self, topic: str, msg: Any) -> None:
        self.readings[topic] = msg
        self.received_at[topic] = time.monotonic()
        if str(self.values['sync']) == 'stamp':
            self._collect(topic, msg)

    def _collect(self, topic: str, msg: Any) -> None:
        """Group readings by stamp (topics arrive in any order); step each stamp once it is complete."""
        assert self.codec is not None
        stamp = (int(msg.header.stamp.sec), int(msg.header.stamp.nanosec))
        if self.last_stamp is not None and stamp <= self.last_stamp:
            return  # that step was taken (or passed over) already
        group = self.pending.setdefault(stamp, {})
        group[topic] = msg
        if len(group) < len(self.codec.inputs):
            while len(self.pending) > MAX_PENDING_STAMPS:  # readings of stamps that never completed
                del self.pending[min(self.pending)]
            return
        self.last_stamp = stamp
        self.pending = {s: g for s, g in self.pending.items() if s > stamp}
        self._step(group, Time(sec=stamp[0], nanosec=stamp[1]))

    def _step_latest(self) -> None:
        assert self.codec is not None
        now = time.monotonic()
        fresh = all(
            now - self.received_at.get(t, -1e9) <= float(self.values['sensor_timeout']) for t in self.codec.inputs
        )
        if fresh:
            self._step(dict(self.readings), self._now())

    def _step(self, readings: dict[str, Any], stamp: Time) -> None:
        if not self.active or self.table is None or self.codec is None:
            return
        try:
            decoded = self.codec.decode(readings)
        except UnusableReadingError as exc:
            self._reject('reading', str(exc))
            return
        row, actuators = self.table.lookup_one(decoded.bits)
        self.pub_command.publish(self.codec.command(actuators, decoded, stamp, self.frame_id))
        self._trace(stamp, decoded, row, actuators, stopped=False)
        self.steps += 1
        self.last_complete = time.monotonic()
        if self.stopped:
            self.stopped = False
            if self.steps > 1:
                self.get_logger().info('complete sensor input again: acting on the table')

    def _watch_inputs(self) -> None:
        timeout = float(self.values['sensor_timeout'])
        if self.active and not self.stopped and time.monotonic() - self.last_complete > timeout:
            assert self.codec is not None
            self.stopped = True
            stamp = self._now()
            self.pub_command.publish(self.codec.stop(stamp, self.frame_id))
            assert self.task is not None
            self._trace(stamp, None, 0, np.zeros(self.task.spec.m, dtype=np.uint8), stopped=True)
            self.get_logger().warning(f'no complete sensor input for {timeout:g} s: commanded a stop')

    # -- outputs ---------------------------------------------------------------------------
    def _trace(self, stamp: Time, decoded: Decoded | None, row: int, actuators: np.ndarray, stopped: bool) -> None:
        assert self.task is not None
        bits = None if decoded is None else decoded.bits
        msg = agent_step_msg(stamp, self.frame_id, self.agent_name, self.task.spec, bits, row, actuators, stopped)
        self.pub_trace.publish(msg)

    def _reject(self, kind: str, why: str) -> None:
        self.rejected[kind] += 1
        self.get_logger().warning(f'rejected {kind} ({self.rejected[kind]} so far): {why}', throttle_duration_sec=5.0)

    def _now(self) -> Time:
        return self.get_clock().now().to_msg()


def _run(stop: threading.Event) -> int:
    node = Agent()
    executor = frame_executor()
    executor.add_node(node)
    try:
        if bool(node.values['autostart']):
            node.trigger_configure()
            if node.failure:
                raise AgentError(node.failure)
            node.trigger_activate()
            node.get_logger().info(
                f'{node.agent_name}: running a {node.task.name if node.task else "?"} table; '
                f'inputs {", ".join(node.codec.inputs) if node.codec else ""}'
            )
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.1)
        if node.active:
            node.trigger_deactivate()
            executor.spin_once(timeout_sec=0.0)
        node.get_logger().info(f'{node.steps} steps; rejected: {dict(node.rejected) or "none"}')
        return 0
    finally:
        executor.remove_node(node)
        node.destroy_node()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run ebts_ga agent``."""
    usage = usage_text(
        'ebts_ga agent',
        'Drives one robot or fingertip with a behavior table, from its sensor '
        'topics (run it in the agent namespace: -r __ns:=/robot1).',
        PARAMETERS,
    )
    return node_main('agent', usage, args, _run, (AgentError, SettingsError, TableFileError, ValueError))


if __name__ == '__main__':
    sys.exit(main())
