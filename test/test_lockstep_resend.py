"""Lockstep: a reader that matches while the simulator waits gets the pending state at once.

The simulator learns of a new reader from its publishers' matched events
(:mod:`slide_sim.ros.lockstep`), not by counting readers. The test sets ``RESEND_PERIOD``
far beyond its own timeout, so the periodic re-send cannot bring the copy: only the event can.
"""

import threading

from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.node import Node
from rosutil import executor_for, overrides, ros_context, spin_until
from std_msgs.msg import Float64

from slide_sim.core.units import SIM_EPOCH_NS
from slide_sim.messages import qos
from slide_sim.ros import lockstep
from slide_sim.ros.zipline_sim import ZiplineSim
from slide_sim.topic_names import BRAKE_COMMAND, TROLLEY_POSE, TROLLEY_TWIST


def test_a_reader_that_matches_during_the_wait_gets_the_pending_state(monkeypatch):
    monkeypatch.setattr(lockstep, 'RESEND_PERIOD', 3600.0)
    with ros_context() as ctx, ros_context() as late_ctx:
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides({
            'sim.time_mode': 'lockstep', 'sim.lockstep_timeout': 120.0,
            'sim.duration': 1.0, 'record.enabled': False}))
        # A controller that is there (a command publisher, a reader of trolley/twist) and
        # never answers: the simulator waits at state 0.
        silent = Node('silent_controller', context=ctx)
        silent.create_publisher(Float64, BRAKE_COMMAND, qos.command_qos())
        silent.create_subscription(TwistStamped, TROLLEY_TWIST, lambda msg: None,
                                   qos.state_qos())
        ex = executor_for(ctx, sim, silent)
        loop = threading.Thread(target=sim.run, args=(ex,), daemon=True)
        loop.start()
        try:
            late_node = Node('late_reader', context=late_ctx)
            late_ex = executor_for(late_ctx, late_node)
            spin_until(late_ex, lambda: sim._step is not None, timeout=60.0)  # state 0 out
            resent_before = sim.lockstep.resent
            got = []
            late_node.create_subscription(PoseStamped, TROLLEY_POSE, got.append,
                                          qos.state_qos())
            spin_until(late_ex, lambda: got, timeout=30.0)
            stamp = got[0].header.stamp
            assert stamp.sec * 1_000_000_000 + stamp.nanosec == SIM_EPOCH_NS  # state 0
            assert sim.lockstep.resent > resent_before
            assert sim.simulation.k == 0  # nobody answered: no step was taken
        finally:
            sim.request_stop()
            loop.join(timeout=30.0)
        assert not loop.is_alive()
        ex.shutdown()
        sim.destroy_node()
