"""``bag info``: what ``ros2 bag info`` shows, and what the bag says about an EBTS run or deployment.

:func:`summarize` returns plain data (the ``--json`` output); :func:`render`
the text. Files without a summary section (cut by kill -9) are scanned
record by record like any other, so the figures are what is readable.
"""

from __future__ import annotations

import json
import math
from collections import Counter, defaultdict
from typing import Any

from ..recording.bag_files import Bag, BagMessage
from ..recording.cdr import constants
from ..ros import topic_names
from .times import show_duration, show_time


def _size(n: int) -> str:
    """As rosbag2 shows a size: bytes without decimals, then KiB, MiB, GiB or TiB with one."""
    size, unit = float(n), 'B'
    for unit in ('B', 'KiB', 'MiB', 'GiB', 'TiB'):
        if size < 1024 or unit == 'TiB':
            break
        size /= 1024
    return f'{size:.0f} B' if unit == 'B' else f'{size:.1f} {unit}'


def _event_names(message: BagMessage | None) -> dict[int, str]:
    if message is None:
        return {}
    try:
        found = constants(message.type_name, message.schema.schema_data.decode('utf-8'))
    except UnicodeDecodeError:
        return {}
    return {int(v): k for k, v in found.items() if v.isdigit()}


def bag_state(bag: Bag) -> dict[str, Any]:
    """Whether every file is complete, and if not, where the first one is cut or damaged."""
    for path, scan in zip(bag.files, bag.scans, strict=True):
        if not scan.lossless:
            first = next((d for d in scan.defects if d.lost), None)
            return {
                'complete': False,
                'file': path.name,
                'offset': first.offset if first else scan.readable_to,
                'problem': first.what if first else 'incomplete',
            }
    return {'complete': True}


def _run_view(bag: Bag) -> dict[str, Any]:
    infos = bag.decoded(topic_names.RUN_INFO)
    info = infos[0] if infos else {}
    stats = bag.decoded(topic_names.GENERATION_STATS)
    try:
        ga = json.loads(info.get('ga_params_json') or '{}')
        task_params = json.loads(info.get('task_params_json') or '{}')
    except ValueError:
        ga, task_params = {}, {}
    generations = sorted({int(s['generation']) for s in stats})
    usable = [s for s in stats if isinstance(s['best'], float) and math.isfinite(s['best'])]
    best = max(usable, key=lambda s: (s['best'], -s['generation'])) if usable else None
    events = list(bag.topic_messages(topic_names.WORKER_EVENTS))
    names = _event_names(events[0] if events else None)
    workers: dict[str, Counter[str]] = defaultdict(Counter)
    physics = None
    for event in bag.decoded(topic_names.WORKER_EVENTS):
        name = names.get(event['event'], str(event['event']))
        workers[event['worker_id']][name] += 1
        if name == 'PHYSICS' and physics is None:
            physics = event['detail']
    last = stats[-1] if stats else {}
    return {
        'run_id': info.get('run_id') or bag.custom_data.get('ebts_run_id', ''),
        'task': info.get('task', ''),
        'agents': info.get('agents'),
        'ebts_version': info.get('ebts_version', ''),
        'ga': ga,
        'task_params': task_params,
        'generations_recorded': len(generations),
        'generations_planned': ga.get('generations'),
        'first_generation': generations[0] if generations else None,
        'last_generation': generations[-1] if generations else None,
        'best_fitness': best['best'] if best else None,
        'best_generation': best['generation'] if best else None,
        'evaluations': last.get('evaluations'),
        'simulations': last.get('simulations', last.get('evaluations')),  # older records simulated every one
        'simulated_episodes': last.get('simulated_episodes'),  # None in records older than episode skipping
        'workers': {w: dict(sorted(c.items())) for w, c in sorted(workers.items())},
        'physics': physics,  # the run's physics fingerprint (None in a bag that records none)
        'signed': len(info.get('signature') or ()) > 0,
    }


def _deployment_view(bag: Bag) -> dict[str, Any]:
    episodes = bag.decoded(topic_names.WORLD_EPISODE)
    first = episodes[0] if episodes else {}
    return {
        'task': first.get('task', bag.custom_data.get('ebts_deployment', '')),
        'agents': first.get('agents'),
        'episodes': [
            {
                'episode': e['result']['episode'],
                'e1': e['result']['e1'],
                'e2': e['result']['e2'],
                'fitness': e['result']['e1'] + e['result']['e2'],
                'delivery_frame': e['result']['delivery_frame'],
                'frames': e['frames'],
                'stale_frames': e['stale_frames'],
                'inexact_commands': e['inexact_commands'],
            }
            for e in episodes
        ],
    }


def summarize(bag: Bag) -> dict[str, Any]:
    """Files, size, times, topics, and the EBTS view (run or deployment), as plain data."""
    counts: Counter[str] = Counter()
    start = end = None
    for m in bag.messages():
        counts[m.topic] += 1
        start = m.log_time if start is None else min(start, m.log_time)
        end = m.log_time if end is None else max(end, m.log_time)
    duration = (end - start) if start is not None and end is not None else 0
    topics = []
    for name, schema in bag.topics.items():
        n = counts.get(name, 0)
        topics.append(
            {
                'name': name,
                'type': schema.type_name,
                'count': n,
                'rate_hz': (n - 1) / (duration / 1e9) if n > 1 and duration > 0 else None,
                'serialization_format': schema.message_encoding,
            }
        )
    files = [
        {
            'path': path.name,
            'size': scan.size,
            'messages': len(scan.messages),
            'complete': scan.lossless,
            'has_summary': scan.has_summary,
            'defects': [str(d) for d in scan.defects],
        }
        for path, scan in zip(bag.files, bag.scans, strict=True)
    ]
    summary: dict[str, Any] = {
        'path': str(bag.path),
        'kind': bag.kind,
        'files': files,
        'missing_files': bag.missing_files,
        'metadata': 'metadata.yaml' if bag.metadata is not None else bag.metadata_problem,
        'size': sum(f['size'] for f in files),
        'storage_identifier': 'mcap',
        'ros_distro': (bag.metadata or {}).get('ros_distro', ''),
        'message_count': sum(counts.values()),
        'start_ns': start,
        'end_ns': end,
        'duration_ns': duration,
        'topics': topics,
        'state': bag_state(bag),
    }
    if bag.kind == 'run':
        summary['run'] = _run_view(bag)
    elif bag.kind == 'deployment':
        summary['deployment'] = _deployment_view(bag)
    return summary


def _fmt(value: Any) -> str:
    return 'unknown' if value is None else str(value)


def render(summary: dict[str, Any]) -> str:
    """The text ``bag info`` prints: Jazzy's ``ros2 bag info`` line for line, then the EBTS view.

    Jazzy's layout (rosbag2_py's format_bag_metadata): a blank line first,
    then each field with its value in column 20, every topic without a rate,
    and the service lines (a bag of EBTS records no service events).
    """
    lines = ['']

    def row(label: str, value: Any) -> None:
        lines.append(f'{label + ":":<19}{value}')

    row('Files', summary['files'][0]['path'])
    for f in summary['files'][1:]:
        lines.append(' ' * 19 + f['path'])
    row('Bag size', _size(summary['size']))
    row('Storage id', summary['storage_identifier'])
    row('ROS Distro', summary['ros_distro'] or 'unknown')
    row('Duration', show_duration(summary['duration_ns']))
    row('Start', show_time(summary['start_ns'] or 0))
    row('End', show_time(summary['end_ns'] or 0))
    row('Messages', summary['message_count'])
    topics = [
        f"Topic: {t['name']} | Type: {t['type'] or '(no schema)'} | Count: {t['count']} | "
        f"Serialization Format: {t['serialization_format']}"
        for t in summary['topics']
    ]
    row('Topic information', topics[0] if topics else '')
    lines += [' ' * 19 + text for text in topics[1:]]
    row('Service', 0)
    lines.append('Service information: ')
    lines.append('')
    state = summary['state']
    if state['complete']:
        row('State', 'complete (every file has its summary and footer)')
    else:
        row('State', f"cut or damaged: {state['file']} at byte {state['offset']}: {state['problem']}")
    if summary['missing_files']:
        row('Missing files', ', '.join(summary['missing_files']))
    if summary['metadata'] != 'metadata.yaml':
        row('Metadata', summary['metadata'])
    if 'run' in summary:
        run = summary['run']
        lines.append('')
        row('EBTS run', f"{run['run_id']} ({run['task']}, {_fmt(run['agents'])} agents, EBTS {run['ebts_version']})")
        if run['generations_recorded']:
            span = f"{run['first_generation']}..{run['last_generation']}"
            row(
                'Generations',
                f"{span} recorded ({run['generations_recorded']} of {_fmt(run['generations_planned'])} planned)",
            )
        else:
            row('Generations', f"none recorded (of {_fmt(run['generations_planned'])} planned)")
        if run['best_fitness'] is not None:
            row('Best fitness', f"{run['best_fitness']!r} (found in generation {run['best_generation']})")
        evaluations, simulations = run['evaluations'], run['simulations']
        reused = f' ({simulations} simulated, {evaluations - simulations} reused' if evaluations is not None else ''
        if reused:
            episodes = run['simulated_episodes']
            reused += ')' if episodes is None else f'; {episodes} episodes simulated)'
        row('Evaluations', _fmt(evaluations) + reused)
        row('GA', ', '.join(f'{k} {v}' for k, v in run['ga'].items()))
        row('Task parameters', json.dumps(run['task_params'], sort_keys=True))
        row('Physics', run['physics'] or 'no fingerprint recorded')
        row('Traffic', 'signed with a run key' if run['signed'] else 'unsigned')
        for i, (worker, events) in enumerate(run['workers'].items()):
            text = f"{worker}: " + ', '.join(f'{k.lower()} {v}x' for k, v in events.items())
            if i == 0:
                row('Workers', text)
            else:
                lines.append(' ' * 19 + text)
    if 'deployment' in summary:
        dep = summary['deployment']
        lines.append('')
        row('EBTS deployment', f"{dep['task']}, {_fmt(dep['agents'])} agents, {len(dep['episodes'])} episodes")
        for e in dep['episodes']:
            row(
                f"Episode {e['episode']}",
                f"E1 {e['e1']:.3f}, E2 {e['e2']:.3f}, fitness {e['fitness']:.3f}, "
                f"{e['stale_frames']} stale frames of {e['frames']}",
            )
    return '\n'.join(lines)
