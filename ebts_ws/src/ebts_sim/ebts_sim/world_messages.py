"""The messages of one frame of a live arena: what the world node publishes and ``replay`` records.

For frame k (stamp t_k = k x frame_seconds): ``/clock``; each agent's sensor
topics (encoded by the agents' own codec), its ground-truth ``odom``; the
object's pose ``/world/object``; and ``/world/markers``. Topic names are
absolute (``/robot1/ir_front``...).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ebts_ga.core.tasks import CollectiveParams, TaskParams
from ebts_ga.ros import topic_names
from ebts_ga.ros.convert import clock_msg, odometry_msg
from ebts_ga.ros.sensor_codec import Codec, agent_namespace, codec_for

from .live_arena import SensedFrame
from .world_markers import world_markers


@dataclass(frozen=True)
class AgentFrame:
    """Who an agent is in a live world: namespace, frame and codec."""

    name: str  # namespace, e.g. /robot1
    frame_id: str
    codec: Codec

    @classmethod
    def of(cls, params: TaskParams, index: int) -> 'AgentFrame':
        """Agent ``index`` (0-based) of a task: /robot<i> with base_link, or /finger<i> with fingertip."""
        name = agent_namespace(params, index)
        frame_id = name.strip('/') + ('/base_link' if isinstance(params, CollectiveParams) else '/fingertip')
        return cls(name, frame_id, codec_for(params, index))


def frame_messages(
    task: str, params: TaskParams, agents: list[AgentFrame], sensed: SensedFrame, stamp: Any, markers: bool = True
) -> list[tuple[str, Any]]:
    """(topic, message) of everything the world publishes for one frame, clock first."""
    out: list[tuple[str, Any]] = [(topic_names.CLOCK, clock_msg(stamp))]
    for i, agent in enumerate(agents):
        raw = {k: v[i] for k, v in sensed.raw.items()}
        for topic, msg in agent.codec.encode(sensed.bits[i], raw, stamp, agent.frame_id).items():
            out.append((f'{agent.name}/{topic}', msg))
    state, s = sensed.state, float(params.metres_per_px)
    for i, agent in enumerate(agents):
        if 'robots' in state:
            (x, y), yaw = state['robots'][i], float(state['heading'][i])
        else:
            (x, y), yaw = state['tips'][i], float(state['distal'][i])
        out.append((f'{agent.name}/odom', odometry_msg(stamp, agent.frame_id, x * s, y * s, yaw)))
    ox, oy = state['object']
    out.append((topic_names.WORLD_OBJECT, odometry_msg(stamp, 'object', ox * s, oy * s, 0.0)))
    if markers:
        out.append((topic_names.WORLD_MARKERS, world_markers(task, params, state, sensed.bits, stamp)))
    return out
