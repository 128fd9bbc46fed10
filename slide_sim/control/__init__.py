"""Controllers without ROS: laws a node hosts over DDS and a campaign calls in-process."""
