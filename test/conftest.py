"""Shared helpers for the slide_sim tests, and the watchdog that keeps the suite from hanging."""

import faulthandler
import os
import tempfile

import pytest

from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.core.scenarios import resolve
from slide_sim.ros.domains import free_domain

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def bin_dir() -> str:
    """Return the folder with the installed executables, ``<prefix>/lib/slide_sim``.

    The ament index gives the package prefix on both routes: a colcon workspace
    (``install/slide_sim``, where console scripts go to ``lib/slide_sim``) and the venv
    (``make setup`` links them there, the ``ros2 run`` layout). ``sys.executable``'s folder
    holds them only in the venv.
    """
    from ament_index_python.packages import get_package_prefix
    return os.path.join(get_package_prefix('slide_sim'), 'lib', 'slide_sim')


def executable(name: str) -> str:
    """Return the path of the installed executable ``name`` (slide_sim, zipline_sim, ...)."""
    return os.path.join(bin_dir(), name)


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


def killable_env() -> dict:
    """Environment for a node a test will SIGKILL: a DDS domain of its own.

    A killed participant leaves its shared-memory ports and its discovery entries behind
    (until their lease runs out), and with pid_max at 32768 its pid comes back soon; on the
    domain every later test uses that can leave a new process's service replies unmatched
    (seen as ~/pause calls that were never answered, in full clean-clone runs only). Nothing
    in these tests talks to the killed node over DDS, so it runs where nobody else does: a
    free domain in 100..232 (Fast DDS refuses more), never this session's own
    (:func:`slide_sim.ros.domains.free_domain`).
    """
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(free_domain())
    return env


# --- no test may hang -------------------------------------------------------------------
# pytest-timeout (setup.cfg: timeout, method signal) fails a test that runs too long and goes
# on with the next. A signal cannot interrupt a thread stuck inside C, such as a Fast DDS
# lock-order deadlock in rclpy.try_shutdown; for that case faulthandler's own C
# watchdog dumps every thread's stack and ends the run, WATCHDOG_GRACE s after the timeout.
# Nodes that tests kill or flood run in processes of their own, so that this last resort is
# not needed for them.
WATCHDOG_GRACE = 120.0
# pytest captures sys.stderr (its file descriptor too), and a capture dies with the process
# the watchdog ends: the dump goes to a file of its own, named in the session's header, and
# removed at the end of a session that did not need it.
WATCHDOG_FILE = os.path.join(tempfile.gettempdir(), f'slide_sim-watchdog-{os.getpid()}.txt')
_watchdog_stream = None


def _watchdog_dump():
    global _watchdog_stream
    if _watchdog_stream is None:
        _watchdog_stream = open(WATCHDOG_FILE, 'w', encoding='utf-8')  # noqa: SIM115
    return _watchdog_stream


def pytest_report_header(config):
    return f'watchdog: a run it ends leaves the stack of every thread in {WATCHDOG_FILE}'


def pytest_sessionfinish(session, exitstatus):
    if _watchdog_stream is not None:
        _watchdog_stream.close()
        if os.path.getsize(WATCHDOG_FILE) == 0:
            os.remove(WATCHDOG_FILE)


def _timeout_of(item) -> float:
    mark = item.get_closest_marker('timeout')
    if mark is not None and mark.args:
        return float(mark.args[0])
    return float(item.config.getini('timeout') or 0.0)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    timeout = _timeout_of(item)
    if timeout > 0:
        faulthandler.dump_traceback_later(timeout + WATCHDOG_GRACE, exit=True,
                                          file=_watchdog_dump())
    try:
        yield
    finally:
        if timeout > 0:
            faulthandler.cancel_dump_traceback_later()
