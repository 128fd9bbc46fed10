"""What a slide_sim run writes to its MCAP file; shared by the node and the headless CLI.

Channels: every state topic the node publishes (``/clock`` optional), ``markers``,
``/diagnostics`` (node only), every ``brake/command`` received, and ``/parameter_events`` for
each accepted parameter change.  A command or a parameter change is stamped with the
simulated time at which it took effect: the start of the step it was applied to.

The metadata record ``slide_sim`` holds every parameter value (JSON text, by dotted name) and
``slide_sim.version``, ``slide_sim.time_mode``, ``slide_sim.start_wall_time`` (UTC, ISO 8601),
``slide_sim.writer`` and ``slide_sim.sim_epoch_ns``.  With the commands and the parameter
events this is enough to re-run the trajectory (:mod:`slide_sim.recording.headless`).
"""

import datetime
import json
import re

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import ParameterEvent
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64
from visualization_msgs.msg import MarkerArray

from slide_sim import __version__
from slide_sim.core.units import METADATA
from slide_sim.recording.recorder import Recorder, default_path
from slide_sim.ros import messages as topics

PARAMETER_EVENTS = topics.PARAMETER_EVENTS


def _qos_for(topic: str):
    return topics.TOPIC_BY_NAME[topic].qos()


def selected(params) -> set[str] | None:
    """Return the topics ``record.topics`` asks for (None = all), as published."""
    names = [n for n in re.split(r'[\s,]+', params['record.topics']) if n]
    return {n.lstrip('/') for n in names} or None


class RunRecording:
    """One run's MCAP file: open it, write the state of each step, close it."""

    def __init__(self, params, time_mode: str, writer: str, path: str | None = None,
                 on_error=None, include_diagnostics: bool = True):
        self.recorder = Recorder(
            path or params['record.path'] or default_path(), params['record.compression'],
            overwrite=params['record.overwrite'], flush_interval=params['record.flush_interval'],
            library=f'slide_sim {__version__}', on_error=on_error)
        self.path = self.recorder.path
        wanted = selected(params)

        def channel(topic, kind):
            if topic == topics.CLOCK and not params['record.clock']:
                return None
            if wanted is not None and topic.lstrip('/') not in wanted:
                return None
            return self.recorder.add_channel(topic, kind, _qos_for(topic))

        self.state_channels = [channel(t.name, t.kind) for t in topics.STATE_TOPICS]
        self.markers_channel = channel(topics.MARKERS, MarkerArray)
        self.command_channel = channel(topics.BRAKE_COMMAND, Float64)
        self.parameters_channel = channel(PARAMETER_EVENTS, ParameterEvent)
        self.diagnostics_channel = (channel(topics.DIAGNOSTICS, DiagnosticArray)
                                    if include_diagnostics else None)
        meta = {name: json.dumps(value) for name, value in params.items()}
        meta.update({
            'slide_sim.version': __version__,
            'slide_sim.time_mode': time_mode,
            'slide_sim.start_wall_time': datetime.datetime.now(datetime.timezone.utc).isoformat(),
            'slide_sim.writer': writer,
            'slide_sim.sim_epoch_ns': str(topics.SIM_EPOCH_NS),
        })
        self.recorder.add_metadata(METADATA, meta)
        self.recorder.flush()

    @property
    def error(self) -> str | None:
        return self.recorder.error

    def step(self, ns: int, sim_time: float, messages, markers=None
             ) -> tuple[list[bytes], bytes | None]:
        """Serialise and record the state messages (and markers, if given) of one step.

        Returns the bytes, so that the node publishes exactly what it recorded.
        """
        out = []
        write = self.recorder.write
        for channel, msg in zip(self.state_channels, messages, strict=True):
            data = serialize_message(msg)
            if channel is not None:
                write(channel, ns, data)
            out.append(data)
        marker_data = self.write(self.markers_channel, ns, markers) if markers else None
        self.recorder.tick(sim_time)
        return out, marker_data

    def parameters(self, ns: int, node: str, changes) -> None:
        """Record accepted parameter changes (rclpy Parameters) as a ParameterEvent at ns."""
        event = ParameterEvent(node=node, changed_parameters=[c.to_parameter_msg()
                                                               for c in changes])
        event.stamp.sec, event.stamp.nanosec = divmod(ns, 1_000_000_000)
        self.write(self.parameters_channel, ns, event)

    def write(self, channel: int | None, ns: int, msg) -> bytes:
        """Serialise and record one message on ``channel`` (None: not recorded)."""
        data = serialize_message(msg)
        if channel is not None:
            self.recorder.write(channel, ns, data)
        return data

    def close(self) -> bool:
        return self.recorder.close()
