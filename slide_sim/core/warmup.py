"""Compile (or load from the cache) every physics kernel before simulated time starts.

The first use of the numba kernels after an install compiles them (a minute or more); a
realtime run that did that inside its first step would start seconds behind
its schedule.  Every entry point that keeps a schedule calls :func:`compile_kernels` first.
"""

import time

from slide_sim.core import _jit

# What a first compile takes on a 2-core machine (a fresh colcon install: about 95 s), for the
# message said before it starts; a loaded machine takes longer.
FIRST_COMPILE_S = 90


def is_cached() -> bool:
    """Say whether the kernels are on disk (False: the next use compiles them)."""
    return _jit.is_cached()


def compile_kernels(say=None) -> tuple[bool, float]:
    """Run a short ride that reaches every kernel; return (whether it compiled, seconds).

    ``say(text)``, if given, is told before a compile starts (with how long it takes) and
    when it is done; a load from the cache says nothing.
    """
    if say is not None and not is_cached():
        say(f'compiling the physics kernels (once after an install, about {FIRST_COMPILE_S} s;'
            ' cached from then on)')
        compiled, seconds = compile_kernels()
        say(f'compiled the physics kernels in {seconds:.1f} s')
        return compiled, seconds
    from slide_sim.core.params import Params
    from slide_sim.core.run import run
    from slide_sim.core.simulator import Simulator

    cached = _jit.is_cached()
    start = time.perf_counter()
    # A pendulum under a lagged brake, to the arrival: rhs, tick, the arrival search,
    # the extremes and the energy are all used.
    run(Params({'body.pendulum_length': 1.0, 'body.radius_of_gyration': 1.0,
                'brake.time_constant': 0.1}),
        0.05, 100.0, stop_on_arrival=True, brake=lambda t, sim: 10.0)
    Simulator(Params({})).readout()  # the per-step read-out of the node's messages
    return (not cached), time.perf_counter() - start
