"""Analysis of recorded runs without ROS: ``load`` a file into arrays and derived figures."""

from slide_sim.analysis.load import Run, load

__all__ = ['Run', 'load']
