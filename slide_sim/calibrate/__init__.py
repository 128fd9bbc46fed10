"""Calibrate a line from its speed tests: fit parameters to measured rides.

``slide_sim calibrate LINE.yaml RIDES.yaml --fit NAME[,NAME...] --out DIR`` and
:func:`calibrate` read measured rides (CSV, GPX, MCAP: :mod:`rides`, :mod:`readers`), fit
the named parameters to all of them together with each ride's own mass, wind and temperature
(:mod:`fit`, driving the core's run loop through :mod:`trace` and :mod:`evaluator`), and write
the calibrated line, the fit and a report (:mod:`outputs`, :mod:`report`).
"""

from slide_sim.calibrate.errors import CalibrationError

__all__ = ['CalibrationError', 'calibrate']


def calibrate(*args, **kwargs):
    """See :func:`slide_sim.calibrate.calibration.calibrate`."""
    from slide_sim.calibrate.calibration import calibrate as run
    return run(*args, **kwargs)
