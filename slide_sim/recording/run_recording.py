"""What a slide_sim run writes to its MCAP file; shared by the node and the headless CLI.

Channels: every state topic the node publishes (``/clock`` optional), ``markers``,
``/diagnostics`` (node only), ``/tf`` (``<frame_id> -> trolley -> rider``, each step, see
:mod:`slide_sim.recording.tf`), every ``brake/command`` received, and ``/parameter_events``
for each accepted parameter change.  A command or a parameter change is stamped with the
simulated time at which it took effect: the start of the step it was applied to.

Each topic is recorded under the fully qualified name it was published on (namespace and
remaps applied), as rosbag2 records, so ``ros2 bag play --topics /line2/trolley/pose``
finds it.  Readers map the names back through :mod:`slide_sim.recording.bag`.

The metadata record ``slide_sim`` holds every parameter value (JSON text, by dotted name) and
``slide_sim.version``, ``slide_sim.time_mode``, ``slide_sim.start_wall_time`` (UTC, ISO 8601),
``slide_sim.writer``, ``slide_sim.sim_epoch_ns``, ``slide_sim.namespace`` and
``slide_sim.topics`` (JSON: the name in the code -> the recorded name).  With the commands and
the parameter events this is enough to re-run the trajectory
(:mod:`slide_sim.recording.headless`).
"""

import datetime
import json
import re

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import ParameterEvent
from std_msgs.msg import Float64
from visualization_msgs.msg import MarkerArray

from slide_sim import __version__
from slide_sim.core.faults import active_faults
from slide_sim.core.units import METADATA, SIM_EPOCH_NS
from slide_sim.messages import topics
from slide_sim.recording import cdr
from slide_sim.recording.recorder import Recorder
from slide_sim.recording.tf import TF_TOPIC
from slide_sim.topic_names import (
    BRAKE_COMMAND,
    CLOCK,
    DIAGNOSTICS,
    MARKERS,
    PARAMETER_EVENTS,
    rider_name,
    split_rider,
)


def qualified_name(name: str, namespace: str = '/') -> str:
    """Return the fully qualified name of topic ``name`` in ``namespace`` (no remaps)."""
    if name.startswith('/'):
        return name
    return namespace.rstrip('/') + '/' + name


def _namespace_of(topic_names: dict[str, str]) -> str:
    """Return the namespace the relative names were resolved in (a remap does not tell)."""
    for name, full in topic_names.items():
        if not name.startswith('/') and full.endswith('/' + name):
            return full[:-len(name) - 1] or '/'
    return '/'


def selected(params) -> set[str] | None:
    """Return the topics ``record.topics`` asks for (None = all), without leading slashes.

    A name matches a topic by its name in the code or by its fully qualified name.
    """
    names = [n for n in re.split(r'[\s,]+', params['record.topics']) if n]
    return {n.lstrip('/') for n in names} or None


class RunRecording:
    """One run's MCAP file: open it, write the state of each step, close it."""

    def __init__(self, params, time_mode: str, writer: str, path: str | None = None,
                 on_error=None, include_diagnostics: bool = True,
                 topic_names: dict[str, str] | None = None, namespace: str | None = None,
                 relative_names: bool = False):
        """Open the file and write its channels and the ``slide_sim`` metadata.

        ``topic_names`` maps each topic as the code names it to the name it
        is published on (the node passes ``publisher.topic_name``); missing names are
        resolved in ``namespace`` (default: the one ``topic_names`` shows, else ``/``).

        ``relative_names`` writes the names as the code has them, as files before fully
        qualified names did: only for the tests of the readers.
        """
        self.recorder = Recorder(
            path or params['record.path'] or None, params['record.compression'],
            overwrite=params['record.overwrite'], flush_interval=params['record.flush_interval'],
            library=f'slide_sim {__version__}', on_error=on_error)
        self.path = self.recorder.path
        wanted = selected(params)
        topic_names = dict(topic_names or {})
        self.namespace = namespace or _namespace_of(topic_names)
        self.topic_names: dict[str, str] = {}  # the recorded channels: code name -> recorded

        def channel(topic, kind, row=None):
            if topic == CLOCK and not params['record.clock']:
                return None
            full = topic_names.get(topic) or qualified_name(topic, self.namespace)
            # A rider's topic is asked for by its own name or by the one-rider name (every
            # rider's ``trolley/pose``).
            if wanted is not None and not {topic.lstrip('/'), full.lstrip('/'),
                                           split_rider(topic)[1]} & wanted:
                return None
            recorded = topic if relative_names else full
            self.topic_names[topic] = recorded
            return self.recorder.add_channel(recorded, kind, topics.qos_of(row or topic))

        riders = params.get('dispatch.count', 1)
        self.state_channels = [channel(e.name, e.topic.kind, e.topic.name)
                               for e in topics.step_topics(riders)]
        self._state = [c for c in self.state_channels if c is not None]  # recorded ones
        self._all_state = len(self._state) == len(self.state_channels)
        self.markers_channel = channel(MARKERS, MarkerArray)
        # One brake/command channel per trolley (one rider: brake/command as ever).
        self.command_channels = [channel(rider_name(BRAKE_COMMAND, i, riders), Float64,
                                         BRAKE_COMMAND) for i in range(riders)]
        self.command_channel = self.command_channels[0]
        self.parameters_channel = channel(PARAMETER_EVENTS, ParameterEvent)
        self.diagnostics_channel = (channel(DIAGNOSTICS, DiagnosticArray)
                                    if include_diagnostics else None)
        # Files written before /tf existed are what relative_names imitates: no /tf there.
        self.tf_channel = None if relative_names else channel(TF_TOPIC, cdr.TF_TYPE)
        meta = {name: json.dumps(value) for name, value in params.items()}
        meta.update({
            'slide_sim.version': __version__,
            'slide_sim.time_mode': time_mode,
            'slide_sim.start_wall_time': datetime.datetime.now(datetime.timezone.utc).isoformat(),
            'slide_sim.writer': writer,
            'slide_sim.sim_epoch_ns': str(SIM_EPOCH_NS),
            # The controller-facing faults that were on (JSON; {} = none): the recorded
            # state is the truth, what the controller saw is not in the file.
            'slide_sim.faults': json.dumps(active_faults(params), sort_keys=True),
        })
        if not relative_names:
            meta['slide_sim.namespace'] = self.namespace
            meta['slide_sim.topics'] = json.dumps(self.topic_names, sort_keys=True)
        self.recorder.add_metadata(METADATA, meta)
        self.recorder.flush()

    @property
    def error(self) -> str | None:
        return self.recorder.error

    def step(self, ns: int, sim_time: float, state: list[bytes], tf: bytes | None = None,
             markers: bytes | None = None) -> None:
        """Record the encoded messages of one step: state topics, /tf, markers.

        ``state`` is in the order of :func:`slide_sim.messages.topics.step_topics`;
        :class:`slide_sim.recording.emitter.StepEmitter` makes them all.
        """
        if self._all_state:
            channels, datas = self._state, list(state)
        else:
            channels = self._state
            datas = [data for channel, data in zip(self.state_channels, state, strict=True)
                     if channel is not None]
        if tf is not None and self.tf_channel is not None:
            channels = channels + [self.tf_channel]
            datas.append(tf)
        if markers is not None and self.markers_channel is not None:
            channels = channels + [self.markers_channel]
            datas.append(markers)
        self.recorder.write_step(ns, channels, datas)
        self.recorder.tick(sim_time)

    def parameters(self, ns: int, node: str, changes) -> None:
        """Record accepted parameter changes (rclpy Parameters) as a ParameterEvent at ns."""
        event = ParameterEvent(node=node, changed_parameters=[c.to_parameter_msg()
                                                               for c in changes])
        event.stamp.sec, event.stamp.nanosec = divmod(ns, 1_000_000_000)
        self.write(self.parameters_channel, ns, event)

    def write(self, channel: int | None, ns: int, msg) -> bytes:
        """Serialise and record one message on ``channel`` (None: not recorded)."""
        data = cdr.encode(msg)
        if channel is not None:
            self.recorder.write(channel, ns, data)
        return data

    def close(self) -> bool:
        return self.recorder.close()
