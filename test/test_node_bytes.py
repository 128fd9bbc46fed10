"""Per-step bytes: the MarkerArray template gives the schema encoder's bytes, every step.

The emitter encodes the markers from a template of the run's layout, patched in place.
Checked against the schema-driven encoder of mcap-ros2-support on the same
message, byte for byte, at every marker step of a massless ride with devices, a ride on a
cable with weight (a catenary polyline of 49 points) and a pendulum ride; and decoded back
by an independent reader (rosbags) to the state's own numbers.
"""

from conftest import scenario
import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from slide_sim.core.run import Run
from slide_sim.messages.markers import CableMarkers
from slide_sim.messages.state import MOTION
from slide_sim.recording import cdr
from slide_sim.recording.emitter import StepEmitter


@pytest.mark.parametrize('name', ['zipline', 'real_12mm_rope', 'paper_long_pendulum'])
def test_marker_template_bytes_equal_the_schema_encoder_at_every_marker_step(name):
    params = scenario(name, sim__duration=3.0)
    run = Run(params)
    emitter = StepEmitter(run)
    reference = CableMarkers(params['frame_id'], run.sim)  # the message, encoded the slow way
    typestore = get_typestore(Stores.ROS2_JAZZY)
    compared = 0
    while True:
        step = emitter.emit(run)
        emitter.state.set_values(emitter.values)  # emit packs values, fills no message
        if run.k % emitter.markers_every == 0:
            assert step.markers == cdr.encode(reference.fill(emitter.state)), (name, run.k)
            compared += 1
            decoded = typestore.deserialize_cdr(step.markers, 'visualization_msgs/msg/MarkerArray')
            box = decoded.markers[2].pose.position
            trolley = emitter.state.trolley_pose.pose.position
            assert (box.x, box.y, box.z) == (trolley.x, trolley.y, trolley.z)
            assert decoded.markers[0].header.stamp.sec == emitter.state.clock.clock.sec
            if run.sim.cable_has_weight:
                shape = run.sim.cable_shape(CableMarkers.SHAPE_POINTS)
                got = np.array([(p.x, p.y, p.z) for p in decoded.markers[1].points])
                assert np.array_equal(got, shape)
        else:
            assert step.markers is None
        if run.done:
            break
        run.step()
    assert compared == 31  # t = 0, 0.1, ..., 3.0 s


@pytest.mark.parametrize('name, extra', [
    ('zipline', {}), ('real_12mm_rope', {'wind__speed': 8.0, 'wind__direction': 90.0}),
    ('zipline_controlled', {'wind__speed': 6.0, 'wind__direction': 60.0,
                            'wind__turbulence_intensity': 0.1})])
def test_the_state_bytes_packed_from_values_equal_the_message_objects_encoded(name, extra):
    # emit() packs each step's numbers straight into bytes (one read of the state); the
    # same numbers in rclpy message objects, encoded message by message, give the same bytes,
    # and so does /tf. Devices engaged, a 3D ride, a heavy cable.
    from slide_sim.messages.state import StateMessages
    from slide_sim.recording.tf import TfState
    params = scenario(name, sim__duration=40.0, **extra)
    run = Run(params)
    emitter = StepEmitter(run, tf=True)
    objects = StateMessages(params['frame_id'])
    messages = [msg for _, msg in objects.items]
    tf = TfState(params['frame_id'])
    engaged = 0
    while True:
        # Every other step hands the motion on first (the node's way): the same bytes.
        handed = []
        step = emitter.emit(run, first=handed.append if run.k % 2 else None)
        if run.k % 2:
            assert step.handed_on == len(MOTION) and handed == [step.state[:len(MOTION)]]
        else:
            assert step.handed_on == 0
        if run.k % 50 == 0 or run.k % 50 == 1 or run.done:
            objects.fill(run.sim)
            assert step.state == [cdr.encode(m) for m in messages], (name, run.k)
            assert step.tf == tf.encode_state(objects.trolley_pose, objects.payload_pose)
            engaged += any(p > 0.0 for p in objects.devices.position)
        if run.done:
            break
        run.step()
    assert engaged > 0


def test_with_state_faults_nothing_is_handed_on_before_the_whole_state_is_read():
    # The faulted copy a controller is shown needs the whole read; the truth is recorded.
    params = scenario('zipline', sim__duration=1.0, faults__position_noise=0.05)
    run = Run(params)
    emitter = StepEmitter(run, faults=True)
    handed = []
    for _ in range(20):
        step = emitter.emit(run, first=handed.append)
        assert step.handed_on == 0
        assert step.published[1] != step.state[1]  # the noisy trolley pose went out
        run.step()
    assert handed == []


def test_a_template_refuses_a_field_the_message_does_not_hold():
    from geometry_msgs.msg import Point, PoseStamped
    msg = PoseStamped()
    with pytest.raises(ValueError, match='not in the message'):
        cdr.Template(msg, [(Point(), 'x')])
