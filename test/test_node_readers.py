"""A state topic nobody reads is not published; a reader that joins gets every step after.

The node skips the publish of a volatile state topic with no matched reader
(:mod:`slide_sim.ros.outputs`): DDS would deliver it to nobody. What must hold: a reader
that joins mid-run is noticed (its matched event, or the next read of the counts) and from
then on gets every step, in order, to the end of the run.
"""

import threading

from geometry_msgs.msg import Vector3Stamped
from rclpy.node import Node
from rosutil import executor_for, overrides, ros_context, spin_until

from slide_sim.messages import qos
from slide_sim.ros import outputs
from slide_sim.ros.zipline_sim import ZiplineSim
from slide_sim.topic_names import WIND


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def test_a_reader_that_joins_mid_run_gets_every_step_from_soon_after_it_matched():
    with ros_context() as ctx, ros_context() as late_ctx:
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides({
            'sim.time_mode': 'realtime', 'sim.duration': 4.0, 'record.enabled': False}))
        ex = executor_for(ctx, sim)
        wind = sim._out.by_topic[WIND]
        index = sim._out.state.index(wind)
        loop = threading.Thread(target=sim.run, args=(ex,), daemon=True)
        loop.start()
        try:
            late_node = Node('late_reader', context=late_ctx)
            late_ex = executor_for(late_ctx, late_node)
            spin_until(late_ex, lambda: sim.simulation.t > 1.0, timeout=60.0)
            assert sim._out._sends[index] is outputs._unread  # nobody reads it: skipped
            got = []
            late_node.create_subscription(Vector3Stamped, WIND, got.append, qos.state_qos())
            spin_until(late_ex, lambda: wind.get_subscription_count() > 0, timeout=30.0)
            matched_ns = _stamp_of(sim)  # the step out when the reader was matched
            spin_until(late_ex, lambda: not loop.is_alive(), timeout=60.0)
            late_ex.spin_once(timeout_sec=0.2)
            for _ in range(50):  # the last messages in flight
                late_ex.spin_once(timeout_sec=0.02)
        finally:
            sim.request_stop()
            loop.join(timeout=30.0)
        assert not loop.is_alive()
        assert sim._out._sends[index] is not outputs._unread
        stamps = [_ns(m.header.stamp) for m in got]
        assert stamps, 'the reader that joined got nothing'
        dt = 10_000_000  # 100 Hz
        assert stamps == list(range(stamps[0], stamps[-1] + dt, dt))  # every step, in order
        assert stamps[-1] == _stamp_of(sim)  # to the last step of the run
        # Picked up while the run went on (how soon is a timing, measured off CI: the
        # counts are read every outputs.REFRESH_PERIOD and on the matched event).
        assert stamps[0] >= matched_ns and len(stamps) >= 10
        ex.shutdown()
        sim.destroy_node()


def _stamp_of(sim) -> int:
    return sim._step.ns
