"""Flood brake/command at a given rate for a given time, then send one final known value.

Usage: flooder.py RATE_HZ SECONDS FINAL_N [mixed|invalid].  RATE_HZ 0 publishes as fast as
rclpy can.  ``mixed`` (the default): every tenth value is invalid (NaN, -1, inf), so the last
*valid* value is what the simulator must hold at the end; each valid value is the sender's
``time.perf_counter()`` (CLOCK_MONOTONIC, the same clock in every process here), so the
taker can tell how long a command took to reach a step.  ``invalid``: only invalid values,
so another publisher's valid commands stay recognisable.  Prints two lines: what was sent,
and ``window START END`` (perf_counter s) of the flood.
"""

import math
import sys
import time

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64


def main():
    rate, seconds, final = float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
    mode = sys.argv[4] if len(sys.argv) > 4 else 'mixed'
    if mode not in ('mixed', 'invalid'):
        sys.exit(f'flooder.py: mode {mode!r}: mixed or invalid')
    rclpy.init()
    node = rclpy.create_node('flooder')
    pub = node.create_publisher(Float64, 'brake/command',
                                QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    # Matched, not only discovered: what is published before the match is lost (volatile),
    # and on a loaded machine the match can come seconds after the graph shows the reader.
    while pub.get_subscription_count() == 0:
        time.sleep(0.01)
    bad = (math.nan, -1.0, math.inf)
    period = 1.0 / rate if rate > 0.0 else 0.0
    start = time.perf_counter()
    sent = 0
    msg = Float64()
    while True:
        now = time.perf_counter()
        if now - start >= seconds:
            break
        if period and now < start + sent * period:
            continue  # busy pacing: sleep() cannot hold 100 us
        if mode == 'invalid' or sent % 10 == 9:
            msg.data = bad[sent // 10 % 3]
        else:
            msg.data = now
        pub.publish(msg)
        sent += 1
    end = time.perf_counter()
    msg.data = final
    pub.publish(msg)
    time.sleep(0.5)
    print(f'sent {sent} in {end - start:.3f} s, then {final}', flush=True)
    print(f'window {start:.6f} {end:.6f}', flush=True)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
