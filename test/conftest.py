"""Shared helpers for the slide_sim tests."""

import os
import tempfile

import pytest

from slide_sim.core.params import Params, load_params_file
from slide_sim.core.scenarios import resolve

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def scenario(name: str, **overrides) -> Params:
    """Return the shipped scenario ``name`` with overrides given as ``body__mass=80``."""
    values = load_params_file(resolve(name))
    values.update({k.replace('__', '.'): v for k, v in overrides.items()})
    return Params(values)


@pytest.fixture
def repo() -> str:
    return REPO


# Keep this test session's DDS traffic to itself: its own domain, discovery on loopback.
os.environ.setdefault('ROS_DOMAIN_ID', str(10 + os.getpid() % 80))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
# Recordings with an automatic name land under $ROS_HOME: keep them out of the user's ~/.ros.
os.environ['ROS_HOME'] = tempfile.mkdtemp(prefix='slide_sim_test_ros_home_')
