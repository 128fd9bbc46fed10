"""One ride of a campaign, headless and in-process: the ONE place a case is run.

It drives the core's run loop (:class:`slide_sim.core.run.Run`), the one ``slide_sim
simulate`` and the node drive, so a case's summary is the one a single run gives.
"""

import math
from typing import Any, Callable

from slide_sim.control import declared
from slide_sim.core.criteria import flatten
from slide_sim.core.params import Params
from slide_sim.core.run import Run
from slide_sim.core.simulator import IntegrationError

# The line's own verdicts: a campaign judges its spec's criteria instead (one column each).
LINE_VERDICTS = ('criteria', 'criteria_pass', 'criteria_failed')


def flat_summary(summary: dict[str, Any]) -> dict[str, Any]:
    """Return a run summary as one flat row: dotted keys for the nested parts.

    ``{'devices': {'ead': {'max_stroke_m': 3.1}}}`` becomes ``{'devices.ead.max_stroke_m':
    3.1}``: one results column per figure, and a criterion can name any of them.  The line's
    own verdicts are left out: the campaign's criteria judge the row.
    """
    return flatten({k: v for k, v in summary.items() if k not in LINE_VERDICTS})


# What the cut of a ride into integrator calls changes by its nature: the integrator's own
# step counts and its error measure (docs/model.md, "Open-loop runs need no ticks").
CUT_DEPENDENT = frozenset({'integrator_steps', 'rejected_steps', 'energy_drift_rel',
                           'criteria.energy_balance.value'})


def same_ride(a: dict[str, Any], b: dict[str, Any], rel: float = 1e-6) -> bool:
    """Tell whether two flat summaries are one ride's: the same figures, each within ``rel``.

    An open-loop campaign ride is integrated in stretches and its recording (``--rerun``)
    tick by tick: their figures agree to the integrator's accuracy, not to the bit; the
    counts and the error measure in ``CUT_DEPENDENT`` are left out.
    """
    if a.keys() != b.keys():
        return False
    for key, x in a.items():
        y = b[key]
        if key in CUT_DEPENDENT or x == y:
            continue
        if not (isinstance(x, float) and isinstance(y, float)):
            return False
        if not (abs(x - y) <= rel * max(abs(x), abs(y)) or (math.isnan(x) and math.isnan(y))):
            return False
    return True


class CaseError(RuntimeError):
    """A case that could not run to its end (integration failure, a bad command)."""


def make_brake(controller: Callable | None, params: Params, settings: dict,
               record: list | None = None):
    """Build ``brake(t, sim)`` from a controller factory, or None for no controller.

    The one builder, :func:`slide_sim.control.declared.make_brake`, that ``slide_sim
    simulate`` uses for a line's declared controller; a bad command is a :class:`CaseError`.
    """
    brake = declared.make_brake(controller, params, settings, record)
    if brake is None:
        return None

    def checked(t: float, sim) -> float:
        try:
            return brake(t, sim)
        except ValueError as exc:
            raise CaseError(str(exc)) from None

    return checked


def run_case(params: Params, duration: float, stop_on_arrival: bool,
             controller: Callable | None = None, settings: dict | None = None,
             record: list | None = None) -> dict[str, Any]:
    """Run one ride as ``slide_sim simulate`` does (at ``sim.rate``); return its summary.

    Raises :class:`CaseError` when the ride cannot be completed.
    """
    brake = make_brake(controller, params, settings or {}, record)
    try:
        params = params.replace({'sim.duration': duration,
                                 'sim.stop_on_arrival': stop_on_arrival})
        run = Run(params, controller=brake).run_to_end()
    except (IntegrationError, ValueError) as exc:
        raise CaseError(str(exc)) from None
    return flat_summary(run.summary())
