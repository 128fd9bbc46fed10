"""Headless runs that write MCAP like the node does, and re-runs of a recorded run.

``record_run`` steps the core at ``sim.rate`` exactly as the node steps it (same tick times,
same message filling, same serialisation) and writes every step to an MCAP file, at full
speed, without DDS and without a node.

``reproduce`` re-runs a recording from the file alone: the parameters from its ``slide_sim``
metadata record, and the brake commands and parameter changes at the simulated times at which
they took effect.  It compares the reproduced ``trolley/pose`` of every step with the recorded
values, to the last bit.
"""

from dataclasses import dataclass, field
import math

from rclpy.parameter import Parameter
from std_msgs.msg import Float64

from slide_sim.core.params import NODE_NAME, SPEC_BY_NAME, Params
from slide_sim.core.run import Event, Run
from slide_sim.core.units import sim_time
from slide_sim.recording import bag
from slide_sim.recording.emitter import StepEmitter
from slide_sim.recording.riders_run import make_run
from slide_sim.recording.run_recording import RunRecording, qualified_name
from slide_sim.topic_names import (
    BRAKE_COMMAND,
    PARAMETER_EVENTS,
    TROLLEY_POSE,
    every_rider_name,
    rider_name,
)


@dataclass
class HeadlessResult:
    run: Run
    path: str | None = None
    recording_error: str | None = None
    compared: int = 0          # reproduced steps whose recorded pose was found
    identical: int = 0         # ... and equal to the last bit
    problem: str | None = None  # why the source recording was incomplete, if it was
    states: int = 0            # states the reproduction produced (the start and each step)
    recorded: int = 0          # trolley/pose states the recording holds (readable ones)
    lost: int = 0              # trolley/pose messages in damaged chunks of the recording
    first_difference: float | None = None  # simulated time of the first differing state
    notes: list = field(default_factory=list)  # what bounded the reproduction, if anything

    @property
    def matches(self) -> bool:
        """Whether the reproduction is the recorded run: every state, no more, no fewer."""
        return (self.recorded > 0 and not self.lost and self.identical == self.compared
                == self.recorded == self.states)

    def mismatch(self) -> list[str]:
        """Say why the reproduction does not match the recording (empty when it does)."""
        why = []
        if self.lost:
            why.append(f'the recording lost {self.lost} trolley/pose messages in damaged '
                       'chunks: those states could not be compared')
        held = self.recorded + self.lost
        if self.states != held:
            side = 'past' if self.states > held else 'short of'
            why.append(f'the reproduction ran {side} the recording: {self.states} states '
                       f'against {held} recorded')
        if self.compared != min(self.states, self.recorded):
            why.append(f'{self.compared} of the reproduced states fall on recorded stamps')
        if self.identical != self.compared:
            why.append(f'{self.compared - self.identical} of {self.compared} compared states '
                       f'differ (the first at t = {self.first_difference:.6f} s)')
        return why

    @property
    def sim(self):
        return self.run.sim

    @property
    def steps(self) -> int:
        return self.run.k


def pose_values(pose) -> tuple[float, ...]:
    """Position and orientation of a geometry_msgs/Pose, for exact comparison.

    Compared by value: the recorded bytes are deterministic (:mod:`slide_sim.recording.cdr`),
    but files written with rclpy's serialisation have uninitialised padding bytes.
    """
    p, q = pose.position, pose.orientation
    return (p.x, p.y, p.z, q.x, q.y, q.z, q.w)


def _parameter_value(value) -> object:
    """Python value of a decoded rcl_interfaces/ParameterValue."""
    return {1: value.bool_value, 2: value.integer_value, 3: value.double_value,
            4: value.string_value}.get(value.type)


def record_run(params: Params, out: str | None, events=(), expected=None,
               writer: str = 'slide_sim simulate', time_mode: str = 'headless',
               namespace: str = '/', relative_names: bool = False) -> HeadlessResult:
    """Run ``params`` to its end (:class:`slide_sim.core.run.Run`), recording to ``out``.

    ``events`` (:class:`slide_sim.core.run.Event`) are replayed before the steps that start
    at their stamps, and recorded as the node records them.  ``expected`` maps ns to
    recorded ``trolley/pose`` values (:func:`pose_values`; several riders: a tuple of
    every rider's).
    ``namespace`` names the topics as a node in that namespace would publish them;
    ``relative_names`` writes a file as slide_sim did before fully qualified names (tests).
    """
    run = make_run(params)
    run.schedule(events)
    recording = (RunRecording(params, time_mode, writer, out, include_diagnostics=False,
                              namespace=namespace, relative_names=relative_names)
                 if out else None)
    result = HeadlessResult(run, recording.path if recording else None)
    # The node's own emitter: the same messages, the same bytes (without a node, it only
    # records, so nothing is encoded for a run without a file).
    emitter = StepEmitter(run, recording)

    def record_event(event):
        if event.kind == 'command':
            rider, value = event.payload if isinstance(event.payload, tuple) else (
                0, event.payload)  # several riders: (trolley, value)
            recording.write(recording.command_channels[rider], event.ns, Float64(data=value))
        else:
            recording.parameters(event.ns, qualified_name(NODE_NAME, namespace), [
                Parameter(n, value=v) for n, v in event.payload.items()])

    def emit(run):
        result.states += 1
        if recording is not None:
            ns = emitter.emit(run).ns
            poses = [emitter.rider_values(i)['trolley_pose'] for i in range(emitter.riders)]
        else:
            read = [s.read(run.sim) for s in emitter.states]
            ns, poses = read[0]['ns'], [values['trolley_pose'] for values in read]
        pose = tuple(poses[0]) if len(poses) == 1 else tuple(tuple(p) for p in poses)
        if expected is not None and ns in expected:
            result.compared += 1
            same = expected[ns] == pose
            result.identical += same
            if not same and result.first_difference is None:
                result.first_difference = run.t

    if recording is not None:
        run.on_event = record_event
    run.run_to_end(emit)
    if recording is not None:
        recording.close()
        result.recording_error = recording.error
    return result


def reproduce(path: str, out: str | None = None) -> HeadlessResult:
    """Re-run the recording at ``path`` headless; see the module docstring.

    It runs by the recorded stop rules, and never past the recording: to its last recorded
    state (a run stopped from outside), bounded by the recorded ``sim.duration`` and by the
    number of states the file holds (a damaged stamp cannot make it run for ever; the reader
    skips stamps after the recorded end, :func:`slide_sim.recording.bag.messages`).
    """
    run = bag.RunFile(path)
    events = []
    expected = {}
    last_ns = None
    # The rider count is in the metadata, which the reader meets with the messages: every
    # name a rider may have is asked for, and the count read with the first message.
    most = int(SPEC_BY_NAME['dispatch.count'].high)
    wanted = {PARAMETER_EVENTS, *every_rider_name(TROLLEY_POSE, most),
              *every_rider_name(BRAKE_COMMAND, most)}
    riders = poses = commands = None
    several = {}  # ns -> every rider's pose so far (several riders)
    for topic, ns, _data, decode in bag.messages(run, wanted):
        if riders is None:
            riders = _recorded_riders(run)
            poses = {rider_name(TROLLEY_POSE, i, riders): i for i in range(riders)}
            commands = {rider_name(BRAKE_COMMAND, i, riders): i for i in range(riders)}
        try:
            msg = decode()
            if topic in poses:
                if riders == 1:
                    expected[ns] = pose_values(msg.pose)
                else:
                    several.setdefault(ns, [None] * riders)[poses[topic]] = pose_values(
                        msg.pose)
                    if poses[topic] == 0:
                        expected[ns] = None  # counted by rider 0's pose, filled below
                last_ns = ns if last_ns is None else max(last_ns, ns)
            elif topic in commands:
                if riders == 1:
                    events.append(Event(ns, 'command', float(msg.data)))
                else:
                    events.append(Event(ns, 'command', (commands[topic], float(msg.data))))
            else:
                changes = {p.name: _parameter_value(p.value) for p in msg.changed_parameters}
                events.append(Event(ns, 'parameters', changes))
        except (AttributeError, TypeError, ValueError, IndexError) as exc:
            raise bag.BagError(f'{path}: the {topic} message at t = {sim_time(ns):.3f} s is '
                               f'not of the type slide_sim records ({type(exc).__name__}: '
                               f'{exc}); the channel is {_channel_type(run, topic)}') from None
    riders = riders or _recorded_riders(run)
    for ns in expected if riders > 1 else ():
        expected[ns] = tuple(several[ns])
    try:
        params = Params(run.parameters())
    except ValueError as exc:  # ParameterError
        raise bag.BagError(f'{path}: the slide_sim metadata record is unusable: {exc}') from None
    if last_ns is None:
        raise bag.BagError(f'{path} has no trolley/pose messages to reproduce')
    rate = params['sim.rate']
    lost = run.lost_messages(rider_name(TROLLEY_POSE, 0, riders), late=True)
    # As many steps as the recorded run took: its sim.duration (a stop on arrival or at a
    # position ends it earlier by itself), or for a run stopped from outside (sim.duration
    # = 0) its last recorded state (rounded up: a stop on arrival ends inside a step); never
    # more steps than the states the file held, read or damaged, allow.
    recorded_duration = params['sim.duration']
    to_last = math.ceil(sim_time(last_ns) * rate - 1e-6)
    steps = round(recorded_duration * rate) if recorded_duration > 0.0 else to_last
    notes = []
    limit = len(expected) + lost - 1
    if to_last > limit:
        notes.append(f'the last recorded state is stamped t = {sim_time(last_ns):.6g} s, but '
                     f'the file holds {len(expected) + lost} states: reproduced {limit} steps')
    steps = min(steps, limit)
    # The recorded record.* settings were the recorded run's: the reproduction's output is
    # only ever a new file (record.overwrite=true in the source must not replace anything).
    params = params.replace({'sim.duration': max(steps, 1) / rate, 'record.overwrite': False,
                             'record.path': ''})
    result = record_run(params, out, events=events, expected=expected,
                        writer='slide_sim simulate --from-recording', time_mode='reproduced',
                        namespace=run.namespace)
    result.problem = run.problem
    result.recorded = len(expected)
    result.lost = lost
    result.notes = notes
    return result


def _recorded_riders(run: bag.RunFile) -> int:
    """Return the riders a recording carries (its ``dispatch.count``; 1 before riders)."""
    try:
        return max(1, int(run.parameters().get('dispatch.count', 1)))
    except (bag.BagError, ValueError, TypeError, AttributeError):
        return 1  # an unusable metadata record is refused where the parameters are read


def _channel_type(run: bag.RunFile, topic: str) -> str:
    for channel in run.channels.values():
        if run.topic_of(channel) == topic:
            schema = run.schemas.get(channel.schema_id)
            return f'{channel.topic} of type {schema.name if schema else "unknown"}'
    return 'unknown'
