"""A scripted lockstep brake controller for the tests, run as a separate process.

It answers every ``trolley/twist`` with one ``brake/command`` computed from that state only
(a speed-proportional force with a cap), so the closed loop is deterministic.  On exit it
prints every state it received as hex floats, one line each: ``t u w`` (the velocity).
"""

import sys

from geometry_msgs.msg import TwistStamped
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64


class Scripted(Node):
    def __init__(self, steps):
        super().__init__('scripted_controller')
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.create_publisher(Float64, 'brake/command', qos)
        self.create_subscription(TwistStamped, 'trolley/twist', self.twist_callback, qos)
        self.rows = []
        self.steps = steps

    def twist_callback(self, msg):
        speed = abs(msg.twist.linear.x)
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        self.rows.append((stamp, msg.twist.linear.x, msg.twist.linear.z))
        self.pub.publish(Float64(data=min(40.0 * speed, 900.0)))


def main():
    steps = int(sys.argv[1])
    rclpy.init()
    node = Scripted(steps)
    try:
        while rclpy.ok() and len(node.rows) < steps:
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for row in node.rows:
            print(' '.join(float(v).hex() for v in row))
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
