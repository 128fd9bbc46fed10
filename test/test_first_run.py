"""The warm-up compiles the installed package's kernels, so the first run loads them."""

import json
import os
import subprocess
import sys

from conftest import REPO

PROBE = """
import json
from slide_sim import venv_setup
from slide_sim.core import dynamics, integrator
from slide_sim.core.params import Params
from slide_sim.core.run import run
run(Params(), 0.05, 100.0)
print(json.dumps({'package': venv_setup.package_dir(),
                  'misses': sum(f.stats.cache_misses.total() for f in (integrator.tick,
                                                                       dynamics.rhs)),
                  'hits': sum(f.stats.cache_hits.total() for f in (integrator.tick,
                                                                   dynamics.rhs))}))
"""


def _python(args, cwd, cache):
    return subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True,
                          timeout=600, env=dict(os.environ, NUMBA_CACHE_DIR=str(cache)))


def test_the_warm_up_refuses_to_compile_a_source_checkout(tmp_path):
    # From the repository root `python -m` imports the checkout's slide_sim/: refused, since
    # its cache would not serve the installed package the nodes run.
    out = _python(['-m', 'slide_sim.venv_setup', '--warm-up'], REPO, tmp_path / 'cache')
    assert out.returncode == 2, out.stdout + out.stderr
    assert 'source tree' in out.stderr and os.path.join(REPO, 'slide_sim') in out.stderr
    assert not (tmp_path / 'cache').exists()  # nothing was compiled


def test_after_the_warm_up_a_new_process_compiles_nothing(tmp_path):
    cache = tmp_path / 'cache'
    out = _python(['-m', 'slide_sim.venv_setup', '--warm-up'], tmp_path, cache)
    assert out.returncode == 0, out.stderr
    installed = out.stdout.strip().rsplit(' ', 1)[-1]
    assert not os.path.isfile(os.path.join(os.path.dirname(installed), 'setup.py'))
    probe = _python(['-c', PROBE], tmp_path, cache)
    assert probe.returncode == 0, probe.stderr
    seen = json.loads(probe.stdout.strip().splitlines()[-1])
    assert seen['package'] == installed
    assert seen['misses'] == 0 and seen['hits'] >= 2, seen
