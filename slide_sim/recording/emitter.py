"""One step's bytes for every output: fill the state messages, encode each once, record them.

The node publishes what :meth:`StepEmitter.emit` returns and the headless recorder only
records it, so a live run and a headless run carry the same bytes, and the node publishes
exactly the bytes it recorded.  An emitter belongs to one run (from its start or a reset):
the enabled devices, the marker interval and the faults are fixed for a run.
"""

from typing import Callable, NamedTuple

import numpy as np

from slide_sim.core import readout as ro
from slide_sim.core.faults import StateFaults
from slide_sim.core.units import stamp_ns
from slide_sim.messages.markers import CableMarkers
from slide_sim.messages.state import (
    OBSERVED_UNITS,
    StateMessages,
    observed_values,
    set_observed_values,
)
from slide_sim.messages.topics import motion_count, step_topics
from slide_sim.recording import cdr
from slide_sim.recording.tf import TfState


class StepBytes(NamedTuple):
    """The encoded outputs of one step."""

    ns: int                  # the stamp, ROS time in ns
    state: list[bytes]       # the state topics in STATE_TOPICS order, as recorded
    published: list[bytes]   # what a controller is shown: ``state``, or its faulted copy
    tf: bytes | None         # /tf, when asked for or recorded
    markers: bytes | None    # the MarkerArray, every ``markers_every`` steps
    handed_on: int = 0       # the first ``published`` already given to ``emit``'s ``first``


def rider_count(sim) -> int:
    """Return how many riders ``sim`` carries (a simulator without riders carries one)."""
    return getattr(sim, 'rider_count', 1)


class MarkerBytes:
    """The MarkerArray's bytes of each marker step, from a template of the run's layout.

    The layout is fixed for a run (the markers, their strings, the cable's point count; with
    several riders on a cable with weight it changes when a load comes on or leaves, and the
    template is built again), so the array is encoded once
    (:class:`slide_sim.recording.cdr.Template`) and each step patches the stamp, each
    rider's trolley and body poses, the bends of a massless cable of several riders (the
    trolleys in their order along the line) and, for a cable with weight, the catenary's
    points, instead of a schema walk per message. The bytes
    equal :func:`slide_sim.recording.cdr.encode` of :meth:`CableMarkers.fill`.
    """

    def __init__(self, markers: CableMarkers, state, sim):
        self._markers, self._state = markers, state
        self._build(sim)

    def _build(self, sim) -> None:
        markers, state = self._markers, self._state
        states = state if isinstance(state, (list, tuple)) else [state]
        self._sim = sim
        self._points = None
        self._knots = bool(markers.knots) and not sim.cable_has_weight
        poses = []
        for s in states:
            tp, bp = s.trolley_pose.pose, s.payload_pose.pose
            poses += (tp.position, tp.orientation, bp.position, bp.orientation)
        fields = [(o, a) for o in poses for a in ('x', 'y', 'z', 'w') if hasattr(o, a)]
        if sim.cable_has_weight:
            markers.fill(state)
            cable = markers.array.markers[1]
            self._points = list(cable.points)  # the template's own points, patched per step
            fields += [(p, a) for p in self._points for a in ('x', 'y', 'z')]
        elif self._knots:
            fields += [(p, a) for p in markers.knots for a in ('x', 'y', 'z')]

        def fill():
            markers.fill(state, knots=False)
            if self._points is not None:
                markers.array.markers[1].points = self._points
        self._template = cdr.Template(markers.array, fields,
                                      [states[0].trolley_pose.header.stamp], fill)

    def encode(self, ns: int, trolley_pose, payload_pose=None) -> bytes:
        """Return the array's bytes for the poses (7 floats each: position, orientation).

        One rider: its trolley's and its body's pose. Several: ``trolley_pose`` is the list
        of every rider's 14 floats (trolley, body) and ``payload_pose`` is not given.
        """
        if payload_pose is not None:
            values = [*trolley_pose, *payload_pose]
        else:
            values = [v for rider in trolley_pose for v in rider]
            if self._knots:
                along = sorted(trolley_pose, key=lambda rider: rider[0])
                values += [v for rider in along for v in rider[:3]]
        if self._points is not None:
            shape = self._sim.cable_shape(CableMarkers.SHAPE_POINTS)
            if len(shape) != len(self._points):  # several riders: a load came on or left
                self._build(self._sim)
            values += shape.ravel().tolist()
        sec, nanosec = divmod(ns, 1_000_000_000)
        return self._template.pack(values, sec, nanosec)


class StepEmitter:
    """Fills, encodes and records the messages of each step of one run.

    ``recording`` (a :class:`slide_sim.recording.run_recording.RunRecording`, or None) gets
    every step; ``tf`` asks for the /tf bytes even when they are not recorded (a live /tf
    publisher); ``faults`` applies the run's ``faults.*`` state faults to ``published``
    (the node does; the recording always keeps the truth; several riders: each rider's
    observed state through faults of its own, seeded ``faults.seed + i``).

    Several riders: the messages are those of :func:`slide_sim.messages.topics.step_topics`,
    filled from each rider's read-out (:meth:`Simulator.readout` of rider i, the line's
    topics from rider 0's, but ``cable/tension``: the cable's largest tension, ``sim.tension``),
    one read-out per rider into one array and one pack of it all.
    """

    def __init__(self, run, recording=None, tf: bool = False, faults: bool = False):
        frame = run.params['frame_id']
        self.riders = n = rider_count(run.sim)
        self.layout = step_topics(n)
        self.states = [StateMessages(frame, i) for i in range(n)]
        self.state = self.states[0]
        self._messages = [getattr(self.states[e.rider], e.topic.state) for e in self.layout]
        keys = [self._key(e) for e in self.layout]
        encoder = cdr.StateEncoder(self._messages, keys)
        self._rider_slots = [s.slots(run.sim) for s in self.states]
        self._slots = self._rider_slots[0]
        step_slots = {key: self._shifted(e.topic.state, e.rider)
                      for key, e in zip(keys, self.layout, strict=True)}
        recorded_tf = recording is not None and recording.tf_channel is not None
        self._tf = TfState(frame, n) if tf or recorded_tf else None
        tf_slots = tuple(i * ro.N_OUT + k for i in range(n) for k in ro.TF_SLOTS)
        # /tf comes out of the same pack as the state, last (its transforms' floats are
        # read-out slots too).
        self._template = cdr.Template.of_step(
            encoder, step_slots,
            tf=(self._tf.packer, tf_slots) if self._tf is not None else None)
        pose_slots = self._slots['trolley_pose'] + self._slots['payload_pose']
        self._poses = np.array([i * ro.N_OUT + k for i in range(n) for k in pose_slots])
        self._buffer = np.zeros(n * ro.N_OUT) if n > 1 else None  # every rider's read-out
        self._out = None                 # the last step's read-out (a copy), for ``values``
        self._ns = 0
        self._markers = CableMarkers(frame, run.sim, n)
        self.markers_every = self._markers.every
        self._marker_bytes = MarkerBytes(self._markers, self.states if n > 1 else self.state,
                                         run.sim)
        self.recording = recording
        self.motion = motion_count(n)
        self._faults = StateFaults.from_params(run.params, OBSERVED_UNITS) if faults else None
        if self._faults is not None and self._faults.enabled:
            # The faulted copy has its own messages and encoder (and each rider its faults).
            # Rider i's noise from the seed + i: the riders' noise is not one draw repeated.
            self._rider_faults = [self._faults] + [StateFaults.from_params(
                {**run.params, 'faults.seed': run.params['faults.seed'] + i}, OBSERVED_UNITS)
                for i in range(1, n)]
            self._observed = [StateMessages(frame, i) for i in range(n)]
            self._observed_messages = [getattr(self._observed[e.rider], e.topic.state)
                                       for e in self.layout]
            self._observed_encoder = cdr.StateEncoder(self._observed_messages)
        else:
            self._faults = None

    def _key(self, entry):
        return entry.topic.state if self.riders == 1 else (entry.topic.state, entry.rider)

    def _shifted(self, key: str, rider: int):
        """Rider ``rider``'s slots of ``key``, as indices of the array of every read-out."""
        where = self._rider_slots[rider][key]
        if not rider:
            return where
        shift = rider * ro.N_OUT
        if key == 'devices':
            names, *columns = where
            return (names, *(tuple(shift + k for k in c) for c in columns))
        return tuple(shift + k for k in where)

    @property
    def values(self) -> dict | None:
        """The last step's numbers, as :meth:`StateMessages.read` gives them (None before).

        Rider 0's, with several riders (:meth:`rider_values` for each).
        """
        return self.rider_values(0)

    def rider_values(self, rider: int) -> dict | None:
        """Return the last step's numbers of rider ``rider`` (the line's topics: rider 0's)."""
        if self._out is None:
            return None
        out = self._out[rider * ro.N_OUT:(rider + 1) * ro.N_OUT] if self.riders > 1 \
            else self._out
        return self.states[rider].values_from(out, self._ns, self._rider_slots[rider])

    def _read(self, sim):
        if self._buffer is None:
            return sim.readout()
        buffer, size = self._buffer, ro.N_OUT
        for i in range(self.riders):
            buffer[i * size:(i + 1) * size] = sim.readout(i)
        # The line's cable/tension (read from rider 0's slots): the cable's largest tension.
        buffer[ro.O_TENSION] = sim.tension
        return buffer

    def emit(self, run, first: Callable[[list[bytes]], None] | None = None) -> StepBytes:
        """Encode (and record) the state ``run`` is in now; return the bytes.

        One compiled read of the state (:meth:`Simulator.readout`, one a rider), patched into
        every state message's bytes at once (:meth:`slide_sim.recording.cdr.Template.
        of_step`); the message objects of ``state`` are filled only for the faulted copy.

        ``first``, if given, is called with the bytes of the :data:`MOTION` topics (/clock,
        the trolley's and the body's pose and twist, every rider's) before /tf, the markers
        and the recording: the node publishes them at once, so that a lockstep controller in
        another process works on the state while the simulator publishes the rest.
        ``handed_on`` of the result says how many went; with state faults none do (the
        faulted copy is shown).
        """
        sim = run.sim
        out = self._read(sim)
        self._out = out.copy()
        ns = self._ns = stamp_ns(sim.t)
        sec, nanosec = divmod(ns, 1_000_000_000)
        data = self._template.pack(out, sec, nanosec)
        tf = data.pop() if self._tf is not None else None
        handed_on = 0
        if first is not None and self._faults is None:
            handed_on = self.motion
            first(data[:handed_on])
        markers = None
        if run.k % self.markers_every == 0:
            poses = out[self._poses].tolist()
            if self.riders == 1:
                markers = self._marker_bytes.encode(ns, poses[:7], poses[7:])
            else:
                markers = self._marker_bytes.encode(
                    ns, [poses[14 * i:14 * (i + 1)] for i in range(self.riders)])
        if self.recording is not None:
            self.recording.step(ns, run.t, data, tf, markers)
        published = data if self._faults is None else self._faulted(run)
        return StepBytes(ns, data, published, tf, markers, handed_on)

    def _faulted(self, run) -> list[bytes]:
        """Return the state messages as the controller sees them: noisy, late (faults.*)."""
        for i in range(self.riders):
            values = self.rider_values(i)  # the step's one read, not a second
            state, observed = self.states[i], self._observed[i]
            state.set_values(values)
            seen = self._rider_faults[i].observe(observed_values(state))
            observed.set_values(values)
            set_observed_values(observed, seen)
        return self._observed_encoder.encode(self._observed_messages)
