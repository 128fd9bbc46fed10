"""Shared helpers for the slide_sim tests, and the watchdog that keeps the suite from hanging."""

import faulthandler
import os
import subprocess
import sys
import tempfile

# The ROS wheels find their packages through the ament index. Where the caller did not say
# where it is (pytest run from an activated venv, without make), it is the running
# interpreter's prefix, if slide_sim is registered there.
if not os.environ.get('AMENT_PREFIX_PATH') and os.path.exists(os.path.join(
        sys.prefix, 'share', 'ament_index', 'resource_index', 'packages', 'slide_sim')):
    os.environ['AMENT_PREFIX_PATH'] = sys.prefix

import pytest  # noqa: E402

from slide_sim.core.params import Params  # noqa: E402
from slide_sim.core.params_file import load_params_file  # noqa: E402
from slide_sim.core.scenarios import resolve  # noqa: E402
from slide_sim.ros.domains import free_domain, own_domain  # noqa: E402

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


def slide_sim_cli(*args, timeout: float = 120, **kwargs) -> subprocess.CompletedProcess:
    """Run the installed ``slide_sim`` with ``args`` (made strings); text output captured."""
    return subprocess.run([executable('slide_sim'), *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, **kwargs)


@pytest.fixture(scope='session')
def short_recording(tmp_path_factory):
    """Return a 5 s headless recording of the default ride, a chunk every 0.5 s simulated.

    About ten chunks: enough for the file tests to damage one and read the others. Tests copy
    it before they change anything.
    """
    path = tmp_path_factory.mktemp('rec') / 'run.mcap'
    out = slide_sim_cli('simulate', os.path.join(REPO, 'config', 'zipline.yaml'),
                        '--duration', '5', '--out', path, '--set', 'record.flush_interval=0.5')
    assert out.returncode == 0, out.stderr
    return path


# Keep this test session's DDS traffic to itself: its own domain, discovery on loopback.
# Low ids (10..99): free_domain hands out 100..232 for nodes a test kills.
os.environ.setdefault('ROS_DOMAIN_ID', str(10 + os.getpid() % 90))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
# Recordings with an automatic name land under $ROS_HOME: keep them out of the user's ~/.ros.
os.environ['ROS_HOME'] = tempfile.mkdtemp(prefix='slide_sim_test_ros_home_')


def worker_domain(own: int, index: int) -> int:
    """Return the DDS domain of pytest-xdist worker ``index`` in a run on domain ``own``.

    Worker 0 keeps the run's domain; the others take the next ones in 10..99 (wrapping), so
    that no two workers' nodes, services and topics ever see each other, and none is in the
    100..232 that free_domain hands out for killed nodes.
    """
    if index == 0:
        return own
    low = own - 10 if 10 <= own < 100 else own
    return 10 + (low + index) % 90


def pytest_configure(config):
    workerinput = getattr(config, 'workerinput', None)  # set in a pytest-xdist worker only
    if workerinput is not None:
        index = int(workerinput['workerid'].removeprefix('gw'))
        os.environ['ROS_DOMAIN_ID'] = str(worker_domain(own_domain(), index))
    config.addinivalue_line('markers', 'check: starts no process and no ROS context (make check)')
    _guard_check_tests()
    if not config.pluginmanager.hasplugin('xdist'):
        config.addinivalue_line('markers', 'xdist_group(name): run on one xdist worker')
    if not config.pluginmanager.hasplugin('timeout'):
        config.addinivalue_line('markers', 'timeout(seconds): the time limit of this test (kept '
                                'by the watchdog where pytest-timeout is not installed)')


@pytest.hookimpl(tryfirst=True)  # before pytest-xdist's, which starts the workers
def pytest_sessionstart(session):
    """Compile the physics kernels once before any test, where the install has not.

    The pip route's ``make setup`` compiles them; a colcon install compiles at the first use,
    and without this every test's first node (in each worker at once) would spend its time
    limit compiling.
    """
    if getattr(session.config, 'workerinput', None) is not None:
        return  # a pytest-xdist worker: the controller compiled before it started them
    from slide_sim.core import warmup
    if not warmup.is_cached():
        warmup.compile_kernels(say=lambda text: print(f'slide_sim tests: {text}',
                                                      file=sys.stderr, flush=True))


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


# --- make check: the tests that start no process ---------------------------------------
# The test files none of whose tests starts a process (a node, a subprocess, a Dask worker, a
# fork) or an rclpy context: `make check` runs them alone (pytest -m check). While one of
# them runs, starting either fails it with the reason, so that this list stays true.
CHECK_FILES = frozenset({
    'test_catenary.py', 'test_devices.py', 'test_faults.py',
    'test_figures.py', 'test_mcap_writer.py', 'test_paper.py',
    'test_params.py', 'test_physics.py', 'test_readout.py', 'test_rider_figures.py',
    'test_run.py', 'test_sampling.py',
})
_PROCESS_EVENTS = frozenset({'subprocess.Popen', 'os.fork', 'os.forkpty', 'os.posix_spawn',
                             'os.exec', 'os.spawn', 'os.system', 'pty.spawn'})
_check_item = None  # the check test running now, if any


def _not_in_check(what: str):
    if _check_item is not None:
        raise RuntimeError(
            f'{_check_item} started {what}, and its file is in CHECK_FILES (test/conftest.py): '
            'a `make check` test starts no process and no ROS context; move the test or take '
            'its file off the list')


def _guard_check_tests():
    def audit(event, args):
        if event in _PROCESS_EVENTS:
            _not_in_check(f'a process ({event} {args[0] if args else ""})')

    sys.addaudithook(audit)
    # Process.start of the spawn and forkserver methods runs no audited call; rclpy.init and
    # every Node need Context.init.
    import multiprocessing.process

    import rclpy.context
    for cls, name in ((multiprocessing.process.BaseProcess, 'start'),
                      (rclpy.context.Context, 'init')):
        original = getattr(cls, name)

        def guarded(self, *args, _original=original, _what=f'{cls.__name__}.{name}', **kwargs):
            _not_in_check(_what)
            return _original(self, *args, **kwargs)

        setattr(cls, name, guarded)


# The tests that compile every kernel from scratch (a minute or two of one core each): in
# one pytest-xdist group (make test: --dist loadgroup), so that they run one after another
# on one worker and never make each other run past their timeouts.
COMPILE_TESTS = frozenset({
    'test_after_the_warm_up_a_new_process_compiles_nothing',
    'test_the_first_run_compiles_its_kernels_before_simulated_time_starts',
    'test_a_new_device_is_one_table_entry',
})


@pytest.hookimpl(tryfirst=True)  # before xdist's, which reads the groups
def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.name in CHECK_FILES:
            item.add_marker(pytest.mark.check)
        if item.name in COMPILE_TESTS:
            item.add_marker(pytest.mark.xdist_group('compile'))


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


# Where pytest-timeout is not installed (colcon test on a system without it), setup.cfg's
# timeout and the tests' timeout marks are still read, and the watchdog alone guards each
# test: at its timeout it dumps the stacks and ends the run (nothing else would stop a hang).
TIMEOUT_OPTIONS = ('timeout', 'timeout_method')


def pytest_addoption(parser, pluginmanager):
    if not pluginmanager.hasplugin('timeout'):
        for name in TIMEOUT_OPTIONS:
            parser.addini(name, f'{name} of pytest-timeout (read by the watchdog)')


def _timeout_of(item) -> float:
    mark = item.get_closest_marker('timeout')
    if mark is not None and mark.args:
        return float(mark.args[0])
    return float(item.config.getini('timeout') or 0.0)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    timeout = _timeout_of(item)
    if timeout > 0:
        grace = WATCHDOG_GRACE if item.config.pluginmanager.hasplugin('timeout') else 0.0
        faulthandler.dump_traceback_later(timeout + grace, exit=True, file=_watchdog_dump())
    global _check_item
    _check_item = item.nodeid if item.get_closest_marker('check') else None
    try:
        yield
    finally:
        _check_item = None
        if timeout > 0:
            faulthandler.cancel_dump_traceback_later()
