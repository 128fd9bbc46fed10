"""Headless runs that write MCAP like the node does, and re-runs of a recorded run.

``record_run`` steps the core at ``sim.rate`` exactly as the node steps it (same tick times,
same message filling, same serialisation) and writes every step to an MCAP file, at full
speed, without DDS and without a node.

``reproduce`` re-runs a recording from the file alone: the parameters from its ``slide_sim``
metadata record, and the brake commands and parameter changes at the simulated times at which
they took effect.  It compares the reproduced ``trolley/pose`` of every step with the recorded
values, to the last bit.
"""

from dataclasses import dataclass

from rclpy.parameter import Parameter
from std_msgs.msg import Float64

from slide_sim.core.brake_input import BrakeInput
from slide_sim.core.params import NODE_NAME, Params, in_force
from slide_sim.core.simulator import Simulator
from slide_sim.recording import bag
from slide_sim.recording.run_recording import PARAMETER_EVENTS, RunRecording, qualified_name
from slide_sim.ros import messages as topics
from slide_sim.ros.messages import CableMarkers, StateMessages


@dataclass
class HeadlessResult:
    sim: Simulator
    steps: int
    path: str | None = None
    recording_error: str | None = None
    compared: int = 0          # reproduced steps whose recorded pose was found
    identical: int = 0         # ... and equal to the last bit
    problem: str | None = None  # why the source recording was incomplete, if it was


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


def record_run(params: Params, duration: float | None, out: str | None,
               stop_on_arrival: bool = False, events=(), expected=None,
               writer: str = 'slide_sim simulate', time_mode: str = 'headless',
               namespace: str = '/', relative_names: bool = False) -> HeadlessResult:
    """Step ``params`` for ``duration`` s (or until the events' end), recording to ``out``.

    ``events`` is a time-ordered iterable of ``(ns, kind, payload)`` with kind ``command``
    (a float) or ``parameters`` (a dict), applied before the step that starts at ``ns``.
    ``expected`` maps ns to recorded ``trolley/pose`` values (:func:`pose_values`).
    ``namespace`` names the topics as a node in that namespace would publish them;
    ``relative_names`` writes a file as slide_sim did before fully qualified names (tests).
    """
    rate = params['sim.rate']
    dt = 1.0 / rate
    n_steps = int(round(duration * rate))
    sim = Simulator(params)
    active, pending = params, params
    brake = BrakeInput()
    events = list(events)
    next_event = 0
    state = StateMessages(params['frame_id'])
    markers = CableMarkers(params['frame_id'], sim.packed)
    marker_every = max(1, int(round(rate / topics.MARKER_RATE)))
    recording = (RunRecording(params, time_mode, writer, out, include_diagnostics=False,
                              namespace=namespace, relative_names=relative_names)
                 if out else None)
    result = HeadlessResult(sim, 0, recording.path if recording else None)
    state_msgs = [msg for _, msg in state.items]

    def emit(k):
        ns = state.fill(sim)
        if recording is not None:
            recording.step(ns, sim.t, state_msgs,
                           markers.fill(state) if k % marker_every == 0 else None)
        if expected is not None and ns in expected:
            result.compared += 1
            result.identical += expected[ns] == pose_values(state.trolley_pose.pose)

    emit(0)
    for k in range(n_steps):
        now = topics.stamp_ns(sim.t)
        while next_event < len(events) and events[next_event][0] <= now:
            _, kind, payload = events[next_event]
            next_event += 1
            if kind == 'command':
                brake.offer(payload, sim.t)
                if recording is not None:
                    recording.write(recording.command_channel, now, Float64(data=payload))
            else:
                pending = pending.replace(payload)
                active = in_force(active, pending)
                sim.update(pending)
                if recording is not None:
                    recording.parameters(now, qualified_name(NODE_NAME, namespace), [
                        Parameter(n, value=v) for n, v in payload.items()])
        sim.step((k + 1) * dt - sim.t, brake.effective(sim.t, active))
        emit(k + 1)
        result.steps = k + 1
        if stop_on_arrival and sim.arrived:
            break  # at the end of the step in which it arrived, as the node does
    if recording is not None:
        recording.close()
        result.recording_error = recording.error
    return result


def reproduce(path: str, out: str | None = None) -> HeadlessResult:
    """Re-run the recording at ``path`` headless; see the module docstring."""
    run = bag.RunFile(path)
    events = []
    expected = {}
    last_ns = None
    wanted = {topics.BRAKE_COMMAND, PARAMETER_EVENTS, topics.TROLLEY_POSE}
    for topic, ns, _data, decode in bag.messages(run, wanted):
        if topic == topics.TROLLEY_POSE:
            expected[ns] = pose_values(decode().pose)
            last_ns = ns if last_ns is None else max(last_ns, ns)
        elif topic == topics.BRAKE_COMMAND:
            events.append((ns, 'command', float(decode().data)))
        else:
            changes = {p.name: _parameter_value(p.value) for p in decode().changed_parameters}
            events.append((ns, 'parameters', changes))
    params = Params(run.parameters())
    if last_ns is None:
        raise bag.BagError(f'{path} has no trolley/pose messages to reproduce')
    duration = topics.sim_time(last_ns)
    events.sort(key=lambda e: e[0])  # stable: the file order stays within one step
    result = record_run(params, duration, out, events=events, expected=expected,
                        writer='slide_sim simulate --from-recording', time_mode='reproduced',
                        namespace=run.namespace)
    result.problem = run.problem
    return result
