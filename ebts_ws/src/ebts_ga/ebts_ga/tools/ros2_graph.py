"""The fallback ``ros2``'s view of a running system: topics, nodes, parameters, services, lifecycle states.

A subset of ros2cli's verbs, with its output (``ros2 topic list -t``,
``topic echo TOPIC [--once] [--field F]``, ``topic hz``, ``topic info``,
``node list``, ``param list|get|set``, ``service list``, ``service call``,
``lifecycle get|set``). Each command makes one hidden node (``_ros2cli_<pid>``,
without parameter services, so that it shows in no listing), spins it for
``--spin-time`` seconds so that discovery fills the graph, and answers from
it, as ros2cli does without its daemon. Commands that run until stopped
(``echo``, ``hz``) end quietly, with status 0, on Ctrl-C or SIGTERM.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from ..cli import positive_int

# rclpy, yaml and the message conversions are imported by the verbs that use them: this module is
# imported by every `ros2 run`, which needs none of them.

SPIN_TIME = 0.5  # ros2cli's default discovery time without a daemon [s]
Verb = Callable[[argparse.Namespace], int | str]


@contextmanager
def graph_node(spin_time: float) -> Iterator[Any]:
    """A hidden node that has spun ``spin_time`` seconds (discovery), shut down on exit."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(f'_ros2cli_{os.getpid()}', start_parameter_services=False)
    try:
        end = time.monotonic() + spin_time
        while (left := end - time.monotonic()) > 0:
            rclpy.spin_once(node, timeout_sec=left)
        yield node
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def _hidden(name: str) -> bool:
    return any(part.startswith('_') for part in name.split('/'))


def _node_names(node: Any, include_hidden: bool) -> list[str]:
    names = []
    for name, namespace in node.get_node_names_and_namespaces():
        full = f'{namespace.rstrip("/")}/{name}'
        if include_hidden or not _hidden(full):
            names.append(full)
    return sorted(names)


def _absolute(name: str) -> str:
    return name if name.startswith('/') else f'/{name}'


def _wait(node: Any, ready: Callable[[], bool], timeout: float) -> bool:
    import rclpy

    end = time.monotonic() + timeout
    while not ready():
        left = end - time.monotonic()
        if left <= 0:
            return False
        rclpy.spin_once(node, timeout_sec=min(left, 0.1))
    return True


def _call(node: Any, service_type: Any, name: str, request: Any, timeout: float) -> Any:
    """The response of one call, or a str saying why there is none."""
    import rclpy

    client = node.create_client(service_type, name)
    try:
        if not client.wait_for_service(timeout_sec=timeout):
            return f'Wait for service timed out waiting for {name}'
        future = client.call_async(request)
        rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
        if future.result() is None:
            return f"Exception while calling service '{name}': {future.exception() or 'no response'}"
        return future.result()
    finally:
        node.destroy_client(client)


@contextmanager
def _until_stopped() -> Iterator[threading.Event]:
    """Ctrl-C and SIGTERM set the event it yields: the commands that run until stopped end quietly.

    A flag their loops look at, not an exception raised wherever the signal
    lands: one raised inside rclpy's executor or a callback may never reach
    the loop.
    """
    import signal

    stopped = threading.Event()

    def stop(signum: int, frame: Any) -> None:
        stopped.set()

    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield stopped
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


# -- topic ------------------------------------------------------------------------------------------


def _topic_types(node: Any, topic: str) -> list[str] | None:
    for name, types in node.get_topic_names_and_types():
        if name == topic:
            return list(types)
    return None


def topic_list(args: argparse.Namespace) -> int | str:
    """``ros2 topic list [-t] [-c]``: every topic, sorted (with its types)."""
    with graph_node(args.spin_time) as node:
        topics = [(n, t) for n, t in node.get_topic_names_and_types() if args.include_hidden_topics or not _hidden(n)]
    if args.count_topics:
        print(len(topics))
        return 0
    for name, types in sorted(topics):
        print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    return 0


def topic_info(args: argparse.Namespace) -> int | str:
    """``ros2 topic info TOPIC``: its type and how many publishers and subscriptions it has."""
    with graph_node(args.spin_time) as node:
        types = _topic_types(node, args.topic_name)
        if types is None:
            return f"Unknown topic '{args.topic_name}'"
        print(f'Type: {types[0] if len(types) == 1 else types}')
        print(f'Publisher count: {node.count_publishers(args.topic_name)}')
        print(f'Subscription count: {node.count_subscribers(args.topic_name)}')
    return 0


def _subscription_qos(node: Any, topic: str) -> Any:
    """Reliable if every publisher is, transient local if every publisher is (ros2 topic echo's choice)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    publishers = node.get_publishers_info_by_topic(topic)
    reliable = bool(publishers) and all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers)
    latched = bool(publishers) and all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers)
    return QoSProfile(
        depth=10,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _message_class(node: Any, args: argparse.Namespace) -> Any:
    from .ros2_messages import InterfaceError, interface_type

    if getattr(args, 'message_type', None):
        return interface_type(args.message_type, 'msg')
    found = _wait(node, lambda: _topic_types(node, args.topic_name) is not None, args.spin_time)
    types = _topic_types(node, args.topic_name) if found else None
    if not types:
        raise InterfaceError('Could not determine the type for the passed topic')
    return interface_type(types[0], 'msg')


def topic_echo(args: argparse.Namespace) -> int | str:
    """``ros2 topic echo TOPIC [TYPE] [--once] [--field F]``: each message as YAML, then ``---``."""
    import rclpy

    from .ros2_messages import InterfaceError, is_message, to_yaml

    fields = [f for f in (args.field or '').split('.') if f]
    if args.field is not None and not fields:
        return f"Invalid field value '{args.field}'"
    truncate = None if args.full_length else args.truncate_length
    done: list[bool] = []

    def show(message: Any) -> None:
        value = message
        for f in fields:
            if not hasattr(value, f):
                done.append(False)
                print(f"Invalid field '{args.field}': no field '{f}' in {type(value).__name__}", file=sys.stderr)
                return
            value = getattr(value, f)
        text = to_yaml(value, truncate) if is_message(value) else f'{value}\n'
        sys.stdout.write(text + '---\n')
        sys.stdout.flush()
        if args.once:
            done.append(True)

    with _until_stopped() as stopped, graph_node(args.spin_time) as node:
        try:
            message_class = _message_class(node, args)
        except InterfaceError as exc:
            return str(exc)
        node.create_subscription(message_class, args.topic_name, show, _subscription_qos(node, args.topic_name))
        while not done and rclpy.ok() and not stopped.is_set():
            rclpy.spin_once(node, timeout_sec=0.1)
    return 0 if not done or done[0] else 1


def topic_hz(args: argparse.Namespace) -> int | str:
    """``ros2 topic hz TOPIC``: the rate at which its messages arrive, printed about once a second."""
    import rclpy
    from rclpy.qos import qos_profile_sensor_data

    from .ros2_messages import interface_type

    arrivals: deque[int] = deque(maxlen=args.window_size + 1)  # receipt times [ns]; window intervals

    with _until_stopped() as stopped, graph_node(args.spin_time) as node:
        message_class = None
        while message_class is None and rclpy.ok() and not stopped.is_set():
            types = _topic_types(node, args.topic_name)
            if types:
                message_class = interface_type(types[0], 'msg')
            else:
                rclpy.spin_once(node, timeout_sec=0.1)
        if message_class is None:
            return 0  # stopped before the topic showed
        clock = node.get_clock()
        node.create_subscription(
            message_class,
            args.topic_name,
            lambda _m: arrivals.append(clock.now().nanoseconds),
            qos_profile_sensor_data,
        )
        printed = 0
        while rclpy.ok() and not stopped.is_set():
            rclpy.spin_once(node, timeout_sec=0.1)
            if len(arrivals) < 2 or arrivals[-1] < printed + 1_000_000_000:
                continue
            if printed == 0:  # as ros2cli: the first second only starts the window
                printed = arrivals[-1]
                continue
            printed = arrivals[-1]
            deltas = [(b - a) * 1e-9 for a, b in zip(list(arrivals), list(arrivals)[1:], strict=False)]
            mean = sum(deltas) / len(deltas)
            std = math.sqrt(sum((d - mean) ** 2 for d in deltas) / len(deltas))
            print(
                f'average rate: {1.0 / mean if mean > 0 else 0.0:.3f}\n'
                f'\tmin: {min(deltas):.3f}s max: {max(deltas):.3f}s std dev: {std:.5f}s window: {len(deltas)}',
                flush=True,
            )
    return 0


# -- node, service ----------------------------------------------------------------------------------


def node_list(args: argparse.Namespace) -> int | str:
    """``ros2 node list [-a] [-c]``: every node's full name, sorted."""
    with graph_node(args.spin_time) as node:
        names = _node_names(node, args.all)
    if args.count_nodes:
        print(len(names))
    elif names:
        print(*names, sep='\n')
    return 0


def service_list(args: argparse.Namespace) -> int | str:
    """``ros2 service list [-t] [-c]``: every service, sorted (with its types)."""
    with graph_node(args.spin_time) as node:
        services = [
            (n, t) for n, t in node.get_service_names_and_types() if args.include_hidden_services or not _hidden(n)
        ]
    if args.count_services:
        print(len(services))
        return 0
    for name, types in sorted(services):
        print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    return 0


def service_call(args: argparse.Namespace) -> int | str:
    """``ros2 service call SERVICE TYPE [VALUES]``: one request (its fields from YAML) and its response."""
    import rclpy
    import yaml

    from .ros2_messages import InterfaceError, fill, interface_type

    try:
        service_type = interface_type(args.service_type, 'srv')
    except InterfaceError as exc:
        return str(exc)
    try:
        request = fill(service_type.Request(), yaml.safe_load(args.values))
    except yaml.YAMLError as exc:
        return f'Failed to populate field: the values are not YAML ({str(exc).splitlines()[0]})'
    except InterfaceError as exc:
        return f'Failed to populate field: {exc}'
    with _until_stopped() as stopped, graph_node(args.spin_time) as node:
        client = node.create_client(service_type, args.service_name)
        if not client.service_is_ready():
            print('waiting for service to become available...', flush=True)
            while not client.wait_for_service(timeout_sec=0.5):
                if stopped.is_set():
                    return 0
        print(f'requester: making request: {request!r}\n', flush=True)
        future = client.call_async(request)
        while not future.done():
            if stopped.is_set():
                return 0
            rclpy.spin_once(node, timeout_sec=0.1)
        if future.result() is None:
            return f'Exception while calling service: {future.exception()!r}'
        print(f'response:\n{future.result()!r}\n', flush=True)
    return 0


# -- param ------------------------------------------------------------------------------------------


def parameter_value(text: str) -> Any:
    """A ParameterValue from a command-line string, typed as YAML reads it (ros2 param set's rule)."""
    import yaml
    from rcl_interfaces.msg import ParameterType, ParameterValue

    value = ParameterValue()
    try:
        read = yaml.safe_load(text)
    except yaml.YAMLError:
        read = text
    kinds = [
        (bool, ParameterType.PARAMETER_BOOL, 'bool_value', ParameterType.PARAMETER_BOOL_ARRAY, 'bool_array_value'),
        (
            int,
            ParameterType.PARAMETER_INTEGER,
            'integer_value',
            ParameterType.PARAMETER_INTEGER_ARRAY,
            'integer_array_value',
        ),
        (
            float,
            ParameterType.PARAMETER_DOUBLE,
            'double_value',
            ParameterType.PARAMETER_DOUBLE_ARRAY,
            'double_array_value',
        ),
        (
            str,
            ParameterType.PARAMETER_STRING,
            'string_value',
            ParameterType.PARAMETER_STRING_ARRAY,
            'string_array_value',
        ),
    ]
    for kind, scalar, scalar_field, many, many_field in kinds:
        if type(read) is kind:
            value.type = scalar
            setattr(value, scalar_field, read)
            return value
        if isinstance(read, list) and read and all(type(v) is kind for v in read):
            value.type = many
            setattr(value, many_field, read)
            return value
    value.type = ParameterType.PARAMETER_STRING
    value.string_value = text
    return value


def _parameter_text(value: Any) -> tuple[str, Any]:
    """ros2 param get's label and value of a ParameterValue."""
    from rcl_interfaces.msg import ParameterType as T

    table = {
        T.PARAMETER_BOOL: ('Boolean value is:', lambda v: v.bool_value),
        T.PARAMETER_INTEGER: ('Integer value is:', lambda v: v.integer_value),
        T.PARAMETER_DOUBLE: ('Double value is:', lambda v: v.double_value),
        T.PARAMETER_STRING: ('String value is:', lambda v: v.string_value),
        T.PARAMETER_BYTE_ARRAY: ('Byte values are:', lambda v: v.byte_array_value),
        T.PARAMETER_BOOL_ARRAY: ('Boolean values are:', lambda v: v.bool_array_value),
        T.PARAMETER_INTEGER_ARRAY: ('Integer values are:', lambda v: v.integer_array_value.tolist()),
        T.PARAMETER_DOUBLE_ARRAY: ('Double values are:', lambda v: v.double_array_value.tolist()),
        T.PARAMETER_STRING_ARRAY: ('String values are:', lambda v: v.string_array_value),
    }
    if value.type not in table:
        return 'Parameter not set.', None
    label, read = table[value.type]
    return label, read(value)


def _find_node(node: Any, name: str, timeout: float) -> bool:
    return _wait(node, lambda: name in _node_names(node, True), timeout)


@contextmanager
def found_node(args: argparse.Namespace) -> Iterator[tuple[Any, str] | str]:
    """A graph node and NODE's absolute name once NODE is in the graph, or 'Node not found' after ``--timeout``.

    No fixed discovery spin first: waiting for the one node asked for is the discovery this needs.
    """
    name = _absolute(args.node_name)
    with graph_node(0.0) as node:
        yield (node, name) if _find_node(node, name, args.timeout) else 'Node not found'


def param_list(args: argparse.Namespace) -> int | str:
    """``ros2 param list [NODE]``: the names of a node's parameters (of every node's, under its name)."""
    from rcl_interfaces.srv import ListParameters

    with graph_node(args.spin_time) as node:
        everyone = _node_names(node, args.include_hidden_nodes)
        wanted = [_absolute(args.node_name)] if args.node_name else everyone
        if args.node_name and not _find_node(node, wanted[0], args.timeout):
            return 'Node not found'
        for name in wanted:
            response = _call(node, ListParameters, f'{name}/list_parameters', ListParameters.Request(), args.timeout)
            if isinstance(response, str):
                print(response, file=sys.stderr)
                continue
            names = sorted(response.result.names)
            if not args.node_name and names:
                print(f'{name}:')
            for parameter in names:
                print(f'  {parameter}')
    return 0


def param_get(args: argparse.Namespace) -> int | str:
    """``ros2 param get NODE NAME``: a parameter's type and value."""
    from rcl_interfaces.srv import GetParameters

    request = GetParameters.Request(names=[args.parameter_name])
    with found_node(args) as found:
        if isinstance(found, str):
            return found
        node, name = found
        response = _call(node, GetParameters, f'{name}/get_parameters', request, args.timeout)
    if isinstance(response, str):
        return response
    if not response.values:
        return 'Parameter not set'
    label, value = _parameter_text(response.values[0])
    if args.hide_type:
        print(value)
    else:
        print(label) if value is None else print(label, value)
    return 0


def param_set(args: argparse.Namespace) -> int | str:
    """``ros2 param set NODE NAME VALUE``: set a parameter (VALUE typed as YAML reads it)."""
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters

    request = SetParameters.Request(parameters=[Parameter(name=args.parameter_name, value=parameter_value(args.value))])
    with found_node(args) as found:
        if isinstance(found, str):
            return found
        node, name = found
        response = _call(node, SetParameters, f'{name}/set_parameters', request, args.timeout)
    if isinstance(response, str):
        return response
    result = response.results[0]
    reason = f': {result.reason}' if result.reason else ''
    if result.successful:
        print(f'Set parameter successful{reason}')
        return 0
    print(f'Setting parameter failed{reason}', file=sys.stderr)
    return 1


# -- lifecycle --------------------------------------------------------------------------------------


def lifecycle_get(args: argparse.Namespace) -> int | str:
    """``ros2 lifecycle get [NODE]``: the state of a lifecycle node (of every one, by name)."""
    from lifecycle_msgs.srv import GetState

    with graph_node(args.spin_time) as node:
        if args.node_name:
            wanted = [_absolute(args.node_name)]
            if not _find_node(node, wanted[0], args.timeout):
                return 'Node not found'
        else:  # every node that answers get_state
            names = _node_names(node, args.include_hidden_nodes)
            services = {n for n, _ in node.get_service_names_and_types()}
            wanted = [n for n in names if f'{n}/get_state' in services]
        for name in wanted:
            response = _call(node, GetState, f'{name}/get_state', GetState.Request(), args.timeout)
            if isinstance(response, str):
                if args.node_name:
                    return response
                print(response, file=sys.stderr)
                continue
            prefix = '' if args.node_name else f'{name}: '
            print(f'{prefix}{response.current_state.label} [{response.current_state.id}]')
    return 0


def lifecycle_set(args: argparse.Namespace) -> int | str:
    """``ros2 lifecycle set NODE TRANSITION``: trigger a transition, by its label or id."""
    from lifecycle_msgs.srv import ChangeState, GetAvailableTransitions

    with found_node(args) as found:
        if isinstance(found, str):
            return found
        node, name = found
        available = _call(
            node,
            GetAvailableTransitions,
            f'{name}/get_available_transitions',
            GetAvailableTransitions.Request(),
            args.timeout,
        )
        if isinstance(available, str):
            return available
        transitions = [t.transition for t in available.available_transitions]
        chosen = next((t for t in transitions if args.transition in (t.label, str(t.id))), None)
        if chosen is None:
            return 'Unknown transition requested, available ones are:' + ''.join(
                f'\n- {t.label} [{t.id}]' for t in transitions
            )
        result = _call(node, ChangeState, f'{name}/change_state', ChangeState.Request(transition=chosen), args.timeout)
    if isinstance(result, str):
        return result
    if result.success:
        print('Transitioning successful')
        return 0
    print('Transitioning failed', file=sys.stderr)
    return 1


# -- the verbs' arguments ---------------------------------------------------------------------------


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        '--spin-time',
        type=float,
        default=SPIN_TIME,
        help='seconds to wait for discovery before answering (there is no daemon; a verb on one node waits for it)',
    )
    parser.add_argument(
        '--no-daemon', action='store_true', help='accepted for ros2cli compatibility: there is no daemon'
    )


def _timeout(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--timeout', type=float, default=5.0, help='seconds to wait for the node and its services')


def add_verbs(verbs: Any, formatter: type[argparse.HelpFormatter]) -> None:
    """Add the topic, node, param, service and lifecycle commands to the fallback ``ros2``'s subparsers."""

    def command(group: Any, name: str, text: str, func: Verb) -> argparse.ArgumentParser:
        parser: argparse.ArgumentParser = group.add_parser(name, help=text, description=text, formatter_class=formatter)
        _common(parser)
        parser.set_defaults(func=func)
        return parser

    def group(name: str, text: str) -> Any:
        parser = verbs.add_parser(name, help=text, description=text, formatter_class=formatter)
        return parser.add_subparsers(dest=f'{name}_verb', metavar=f'{name.upper()}_VERB', required=True)

    topic = group('topic', 'Various topic related sub-commands')
    p = command(topic, 'list', 'Output a list of available topics', topic_list)
    p.add_argument('-t', '--show-types', action='store_true', help='additionally show the topic type')
    p.add_argument('-c', '--count-topics', action='store_true', help='only display the number of topics discovered')
    p.add_argument('--include-hidden-topics', action='store_true', help='consider hidden topics as well')
    p = command(topic, 'info', 'Print information about a topic', topic_info)
    p.add_argument('topic_name', help="name of the ROS topic (e.g. '/chatter')")
    p = command(topic, 'echo', 'Output messages from a topic', topic_echo)
    p.add_argument('topic_name', help="name of the ROS topic to listen to (e.g. '/chatter')")
    p.add_argument('message_type', nargs='?', help="type of the ROS message (e.g. 'std_msgs/msg/String')")
    p.add_argument('--once', action='store_true', help='print the first message received and then exit')
    p.add_argument(
        '--field', help='echo a selected field of a message, e.g. "best" or "header.stamp" (default: the whole message)'
    )
    p.add_argument('--truncate-length', '-l', type=int, default=128, help='length to truncate arrays and strings to')
    p.add_argument('--full-length', '-f', action='store_true', help='output all elements of arrays and strings')
    p = command(topic, 'hz', 'Print the average publishing rate to screen', topic_hz)
    p.add_argument('topic_name', help="name of the ROS topic to listen to (e.g. '/chatter')")
    p.add_argument(
        '--window', '-w', dest='window_size', type=positive_int, default=10000, help='window size, in messages'
    )

    node = group('node', 'Various node related sub-commands')
    p = command(node, 'list', 'Output a list of available nodes', node_list)
    p.add_argument('-a', '--all', action='store_true', help='display all nodes, even hidden ones')
    p.add_argument('-c', '--count-nodes', action='store_true', help='only display the number of nodes discovered')

    param = group('param', 'Various param related sub-commands')
    p = command(param, 'list', 'Output a list of available parameters', param_list)
    p.add_argument('node_name', nargs='?', help='name of the ROS node (default: every node)')
    p.add_argument('--include-hidden-nodes', action='store_true', help='consider hidden nodes as well')
    _timeout(p)
    p = command(param, 'get', 'Get parameter', param_get)
    p.add_argument('node_name', help='name of the ROS node')
    p.add_argument('parameter_name', help='name of the parameter')
    p.add_argument('--hide-type', action='store_true', help='hide the type information')
    _timeout(p)
    p = command(param, 'set', 'Set parameter', param_set)
    p.add_argument('node_name', help='name of the ROS node')
    p.add_argument('parameter_name', help='name of the parameter')
    p.add_argument('value', help='value of the parameter (read as YAML)')
    _timeout(p)

    service = group('service', 'Various service related sub-commands')
    p = command(service, 'list', 'Output a list of available services', service_list)
    p.add_argument('-t', '--show-types', action='store_true', help='additionally show the service type')
    p.add_argument('-c', '--count-services', action='store_true', help='only display the number of services')
    p.add_argument('--include-hidden-services', action='store_true', help='consider hidden services as well')
    p = command(service, 'call', 'Call a service', service_call)
    p.add_argument('service_name', help="name of the ROS service to call (e.g. '/world/pause')")
    p.add_argument('service_type', help="type of the ROS service (e.g. 'std_srvs/srv/Trigger')")
    p.add_argument('values', nargs='?', default='{}', help="the request's values in YAML (e.g. '{frames: 3}')")

    lifecycle = group('lifecycle', 'Various lifecycle related sub-commands')
    p = command(lifecycle, 'get', 'Get lifecycle state for one or more nodes', lifecycle_get)
    p.add_argument('node_name', nargs='?', help='name of the ROS node (default: every lifecycle node)')
    p.add_argument('--include-hidden-nodes', action='store_true', help='consider hidden nodes as well')
    _timeout(p)
    p = command(lifecycle, 'set', 'Trigger lifecycle state transition', lifecycle_set)
    p.add_argument('node_name', help='name of the ROS node')
    p.add_argument('transition', help='the lifecycle transition (its label or id)')
    p.add_argument('--include-hidden-nodes', action='store_true', help='consider hidden nodes as well')
    _timeout(p)
