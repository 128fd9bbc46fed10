"""The ROS 2 layer: the nodes, their messages, QoS and parameter declarations."""
