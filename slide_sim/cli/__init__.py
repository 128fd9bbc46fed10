"""The ``slide_sim`` command: one module per subcommand, each with its parser and its output.

``simulate``, ``report``, ``recover``, ``scenarios``, ``campaign``, ``design`` and
``calibrate``; this
module builds the parser from theirs and turns the errors a user can act on into one line and
exit status 2 (:data:`slide_sim.core.units.EXIT_BAD_INPUT`).
"""

import argparse
import gc
import os
import sys

from slide_sim.cli import calibrate, campaign, design, recover, report, scenarios, simulate
from slide_sim.core.initial_conditions import InitialConditionError
from slide_sim.core.params import ParameterError
from slide_sim.core.units import EXIT_BAD_INPUT, EXIT_FAILED
from slide_sim.recording.bag import BagError
from slide_sim.recording.recorder import RecordingError

COMMANDS = (simulate, report, recover, scenarios, campaign, design, calibrate)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='slide_sim', description='The slide_sim command: simulate, report, recover, '
        'scenarios, campaign, design, calibrate.')
    sub = parser.add_subparsers(dest='command', required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except BrokenPipeError:
        # The reader went away (| head): what it wanted was written; say nothing more.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except (ParameterError, InitialConditionError, FileNotFoundError, RecordingError,
            BagError) as exc:
        print(f'slide_sim: error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    except RuntimeError as exc:  # IntegrationError, or matplotlib missing for --plot
        print(f'slide_sim: error: {exc}', file=sys.stderr)
        return EXIT_FAILED


def program() -> int:
    """Run the ``slide_sim`` program: :func:`main`, in a process that ends when it returns.

    Python's last act is a cyclic collection over every object still alive: with numba's
    kernels loaded (any command that rides), a large share of a campaign command's time, to
    free memory the process is about to give back whole. ``gc.freeze()`` takes what is alive
    out of it. Objects freed by their reference count (an output file, closed when its writer
    returns) are not affected; ``main`` itself, called by tests that go on, does not freeze.
    """
    try:
        return main()
    finally:
        gc.freeze()


