"""MCAP files: writing a run as rosbag2 does, reading it back as a stream, reproducing it."""
