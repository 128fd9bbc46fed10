"""The physics core: parameters, equations of motion, integrator and the run loop (no ROS)."""
