"""The example brake controller node: safe force on SIGINT/SIGTERM, live parameters.

The controller runs as its own process (``brake_controller``, the console script); a listener
node in this process hears its ``brake/command`` and talks to its parameter services, as
``ros2 param set`` does.  Real rclpy, real DDS.
"""

import contextlib
import signal

import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.node import Node
from rosutil import executor_for, ros_context, spin_until, start
from std_msgs.msg import Float64

from slide_sim.control.braking_curve import DECELERATION_LIMIT_G
from slide_sim.core.units import STANDARD_GRAVITY
from slide_sim.messages import qos


def _double(name, value):
    return ParameterMsg(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                        double_value=value))


class Listener:
    def __init__(self, ctx):
        self.node = Node('brake_controller_listener', context=ctx)
        self.commands = []
        self.node.create_subscription(Float64, '/brake/command',
                                      lambda m: self.commands.append(m.data), qos.command_qos())
        self.set = self.node.create_client(SetParameters, '/brake_controller/set_parameters')
        self.get = self.node.create_client(GetParameters, '/brake_controller/get_parameters')
        self.ex = executor_for(ctx, self.node)

    def wait_connected(self, sub_timeout=30.0):
        spin_until(self.ex, lambda: self.node.count_publishers('/brake/command') > 0
                   and self.set.service_is_ready(), sub_timeout)
        # A publisher is matched only once discovery finished both ways.
        spin_until(self.ex, lambda: self.node.get_subscriptions_info_by_topic('/brake/command')
                   and self.node.get_publishers_info_by_topic('/brake/command'), 10.0)
        for _ in range(50):
            self.ex.spin_once(timeout_sec=0.01)

    def call(self, client, request):
        future = client.call_async(request)
        spin_until(self.ex, future.done, 10.0)
        return future.result()

    def set_doubles(self, **values):
        req = SetParameters.Request(parameters=[_double(k.replace('__', '.'), v)
                                                for k, v in values.items()])
        return self.call(self.set, req).results

    def get_double(self, name):
        return self.call(self.get, GetParameters.Request(names=[name])).values[0].double_value

    def state_publishers(self):
        """Publish trolley/pose and trolley/twist from here; wait until both are matched."""
        from geometry_msgs.msg import PoseStamped, TwistStamped
        self.pose_pub = self.node.create_publisher(PoseStamped, '/trolley/pose',
                                                   qos.state_qos())
        self.twist_pub = self.node.create_publisher(TwistStamped, '/trolley/twist',
                                                    qos.state_qos())
        spin_until(self.ex, lambda: self.pose_pub.get_subscription_count() > 0
                   and self.twist_pub.get_subscription_count() > 0, 30.0)

    def send_state(self, sec, x, vx, vz=0.0, frame=''):
        """Publish one state: the pose (x) and the twist (vx, vz) of stamp ``sec``."""
        from geometry_msgs.msg import PoseStamped, TwistStamped
        pose, twist = PoseStamped(), TwistStamped()
        pose.header.frame_id = twist.header.frame_id = frame
        pose.header.stamp.sec = twist.header.stamp.sec = sec
        pose.pose.position.x = x
        twist.twist.linear.x, twist.twist.linear.z = vx, vz
        self.pose_pub.publish(pose)
        self.twist_pub.publish(twist)


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_a_signal_publishes_the_safe_force_before_the_context_goes(signum):
    with ros_context() as ctx:
        listener = Listener(ctx)
        proc = start('brake_controller')
        try:
            listener.wait_connected()
            proc.send_signal(signum)
            spin_until(listener.ex, lambda: listener.commands, 10.0)
            out, err = proc.communicate(timeout=10.0)
        finally:
            if proc.poll() is None:
                proc.kill()
            listener.node.destroy_node()
    assert proc.returncode == 0, err
    # Default rider.mass 85 kg braking at the default limit 0.6 g.
    assert listener.commands == [85.0 * (DECELERATION_LIMIT_G * STANDARD_GRAVITY)]
    assert 'context is invalid' not in err + out
    assert signal.Signals(signum).name in err + out


def test_param_set_applies_live_and_a_bad_one_is_refused_with_its_reason():
    with ros_context() as ctx:
        listener = Listener(ctx)
        proc = start('brake_controller')
        try:
            listener.wait_connected()
            ok, = listener.set_doubles(rider__mass=100.0)
            assert ok.successful, ok.reason
            # Out of range (rclpy's declared range) and a joint rule (the law's own check).
            bad, = listener.set_doubles(rider__mass=-3.0)
            assert not bad.successful and bad.reason
            joint, = listener.set_doubles(zone__stop=100.0)
            assert not joint.successful and 'zone.start' in joint.reason
            assert listener.get_double('zone.stop') == 560.0   # refused: not in force
            assert listener.get_double('rider.mass') == 100.0
            # The accepted change is live in the law: the safe force follows the new mass.
            proc.send_signal(signal.SIGTERM)
            spin_until(listener.ex, lambda: listener.commands, 10.0)
            out, err = proc.communicate(timeout=10.0)
        finally:
            if proc.poll() is None:
                proc.kill()
            listener.node.destroy_node()
    assert listener.commands == [100.0 * (DECELERATION_LIMIT_G * STANDARD_GRAVITY)]
    assert 'applied rider.mass' in err + out


def test_a_state_sent_again_is_not_answered_twice():
    # The simulator re-sends the pending state (same stamp) while it waits in lockstep; a
    # second answer would be taken for the next step's and break the one-to-one pairing.
    with ros_context() as ctx:
        listener = Listener(ctx)
        proc = start('brake_controller', '--ros-args', '-p', 'zone.start:=0.0',
                     '-p', 'use_sim_time:=true')  # no /clock: the watchdog stays quiet
        try:
            listener.wait_connected()
            listener.state_publishers()
            send = listener.send_state
            # Sent again until answered, as the simulator does: the controller's readers may
            # match the listener's writers a moment after the listener saw them (volatile).
            for _ in range(20):
                send(1, 400.0, 20.0)
                with contextlib.suppress(AssertionError):
                    spin_until(listener.ex, lambda: len(listener.commands) == 1, 0.5)
                    break
            assert listener.commands, 'state 1 never answered'
            send(1, 400.0, 20.0)            # the same state again, twice
            send(1, 400.0, 20.0)
            send(2, 400.2, 19.9)            # then the next one
            spin_until(listener.ex, lambda: len(listener.commands) >= 2, 10.0)
            for _ in range(100):            # anything late would arrive now
                listener.ex.spin_once(timeout_sec=0.01)
            answers = list(listener.commands)
            proc.send_signal(signal.SIGTERM)
            proc.communicate(timeout=10.0)
        finally:
            if proc.poll() is None:
                proc.kill()
            listener.node.destroy_node()
    assert len(answers) == 2, answers  # one per stamp


def test_each_answer_is_the_laws_own_for_the_state_sent_whatever_the_frame_id():
    # The node takes its inputs raw (CDR bytes, slide_sim.messages.stamped): each answer is
    # what the law itself gives for the same stamp, x, vx and vz, in order (the law keeps
    # an integrator), with frame ids of several lengths moving the floats' alignment.
    from rclpy.parameter import Parameter

    from slide_sim.control.braking_curve import BrakingCurve
    from slide_sim.ros.brake_controller import BrakeController

    states = [(k + 1, frame, 540.0 + 3.0 * k, 15.0 - k, -2.0 + 0.6 * k)
              for k, frame in enumerate(['', 'w', 'world', 'map_frame', 'abcdefgh'])]
    with ros_context() as ctx:
        ctl = BrakeController(context=ctx, parameter_overrides=[
            Parameter('use_sim_time', value=True), Parameter('zone.start', value=0.0)])
        listener = Listener(ctx)
        listener.ex.add_node(ctl)
        listener.wait_connected()
        listener.state_publishers()
        for i, (sec, frame, x, vx, vz) in enumerate(states):
            listener.send_state(sec, x, vx, vz, frame)
            spin_until(listener.ex, lambda n=i + 1: len(listener.commands) == n, 10.0)
        law = BrakingCurve(dict(ctl.law.p))
        expected = [law.command_ns(sec * 1_000_000_000, x, vx, vz)
                    for sec, _, x, vx, vz in states]
        ctl.destroy_node()
        listener.node.destroy_node()
    assert listener.commands == expected
    assert len(set(expected)) == len(expected)  # the states differ enough to tell apart
