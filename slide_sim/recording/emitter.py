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
    MOTION,
    OBSERVED_UNITS,
    StateMessages,
    observed_values,
    set_observed_values,
)
from slide_sim.messages.topics import STATE_TOPICS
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


class MarkerBytes:
    """The MarkerArray's bytes of each marker step, from a template of the run's layout.

    The layout is fixed for a run (five markers, their strings, the cable's point count), so
    the array is encoded once (:class:`slide_sim.recording.cdr.Template`) and each step
    patches the stamp, the trolley and body poses and, for a cable with weight, the
    catenary's points, instead of a schema walk per message. The bytes
    equal :func:`slide_sim.recording.cdr.encode` of :meth:`CableMarkers.fill`.
    """

    def __init__(self, markers: CableMarkers, state: StateMessages, sim):
        self._sim = sim
        self._points = None
        tp, bp = state.trolley_pose.pose, state.payload_pose.pose
        self._poses = (tp.position, tp.orientation, bp.position, bp.orientation)
        fields = [(o, a) for o in self._poses for a in ('x', 'y', 'z', 'w') if hasattr(o, a)]
        if sim.cable_has_weight:
            markers.fill(state)
            cable = markers.array.markers[1]
            self._points = list(cable.points)  # the template's own points, patched per step
            fields += [(p, a) for p in self._points for a in ('x', 'y', 'z')]

        def fill():
            markers.fill(state)
            if self._points is not None:
                markers.array.markers[1].points = self._points
        self._template = cdr.Template(markers.array, fields, [state.trolley_pose.header.stamp],
                                      fill)

    def encode(self, ns: int, trolley_pose, payload_pose) -> bytes:
        """Return the array's bytes for the poses (7 floats each: position, orientation)."""
        values = [*trolley_pose, *payload_pose]
        if self._points is not None:
            values += self._sim.cable_shape(CableMarkers.SHAPE_POINTS).ravel().tolist()
        sec, nanosec = divmod(ns, 1_000_000_000)
        return self._template.pack(values, sec, nanosec)


class StepEmitter:
    """Fills, encodes and records the messages of each step of one run.

    ``recording`` (a :class:`slide_sim.recording.run_recording.RunRecording`, or None) gets
    every step; ``tf`` asks for the /tf bytes even when they are not recorded (a live /tf
    publisher); ``faults`` applies the run's ``faults.*`` state faults to ``published``
    (the node does; the recording always keeps the truth).
    """

    def __init__(self, run, recording=None, tf: bool = False, faults: bool = False):
        frame = run.params['frame_id']
        self.state = StateMessages(frame)
        self._messages = [msg for _, msg in self.state.items]
        encoder = cdr.StateEncoder(self._messages, [t.state for t in STATE_TOPICS])
        self._slots = self.state.slots(run.sim)
        recorded_tf = recording is not None and recording.tf_channel is not None
        self._tf = TfState(frame) if tf or recorded_tf else None
        # /tf comes out of the same pack as the state, last (its two transforms' floats are
        # read-out slots too).
        self._template = cdr.Template.of_step(
            encoder, self._slots,
            tf=(self._tf.packer, ro.TF_SLOTS) if self._tf is not None else None)
        self._poses = np.array(self._slots['trolley_pose'] + self._slots['payload_pose'])
        self._out = None                 # the last step's read-out (a copy), for ``values``
        self._ns = 0
        self._markers = CableMarkers(frame, run.sim)
        self.markers_every = self._markers.every
        self._marker_bytes = MarkerBytes(self._markers, self.state, run.sim)
        self.recording = recording
        self._faults = StateFaults.from_params(run.params, OBSERVED_UNITS) if faults else None
        if self._faults is not None and self._faults.enabled:
            # The faulted copy has its own messages and encoder.
            self._observed = StateMessages(frame)
            self._observed_messages = [msg for _, msg in self._observed.items]
            self._observed_encoder = cdr.StateEncoder(self._observed_messages)
        else:
            self._faults = None

    @property
    def values(self) -> dict | None:
        """The last step's numbers, as :meth:`StateMessages.read` gives them (None before)."""
        if self._out is None:
            return None
        return self.state.values_from(self._out, self._ns, self._slots)

    def emit(self, run, first: Callable[[list[bytes]], None] | None = None) -> StepBytes:
        """Encode (and record) the state ``run`` is in now; return the bytes.

        One compiled read of the state (:meth:`Simulator.readout`), patched into every state
        message's bytes at once (:meth:`slide_sim.recording.cdr.Template.of_step`); the message
        objects of ``state`` are filled only for the faulted copy.

        ``first``, if given, is called with the bytes of the :data:`MOTION` topics (/clock,
        the trolley's and the body's pose and twist) before /tf, the markers and the
        recording: the node publishes them at once, so that a lockstep controller in another
        process works on the state while the simulator publishes the rest. ``handed_on`` of
        the result says how many went; with state faults none do (the faulted copy is shown).
        """
        sim = run.sim
        out = sim.readout()
        self._out = out.copy()
        ns = self._ns = stamp_ns(sim.t)
        sec, nanosec = divmod(ns, 1_000_000_000)
        data = self._template.pack(out, sec, nanosec)
        tf = data.pop() if self._tf is not None else None
        handed_on = 0
        if first is not None and self._faults is None:
            handed_on = len(MOTION)
            first(data[:handed_on])
        markers = None
        if run.k % self.markers_every == 0:
            poses = out[self._poses].tolist()
            markers = self._marker_bytes.encode(ns, poses[:7], poses[7:])
        if self.recording is not None:
            self.recording.step(ns, run.t, data, tf, markers)
        published = data if self._faults is None else self._faulted(run)
        return StepBytes(ns, data, published, tf, markers, handed_on)

    def _faulted(self, run) -> list[bytes]:
        """Return the state messages as the controller sees them: noisy, late (faults.*)."""
        values = self.values  # the step's one read, not a second
        self.state.set_values(values)
        seen = self._faults.observe(observed_values(self.state))
        self._observed.set_values(values)
        set_observed_values(self._observed, seen)
        return self._observed_encoder.encode(self._observed_messages)
