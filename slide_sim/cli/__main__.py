"""``python -m slide_sim.cli``: the slide_sim program."""

import sys

from slide_sim.cli import program

sys.exit(program())
