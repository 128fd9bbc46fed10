"""The brake controller a line declares (``control.controller``), run in-process each step.

A line whose brake is meant to be commanded names its controller in its parameters::

    control.controller: example        # the example law, slide_sim.control.braking_curve

``slide_sim simulate``, ``slide_sim campaign`` and ``slide_sim calibrate`` then run it by
default, in-process, through the one run loop (:class:`slide_sim.core.run.Run`), as a
campaign's ``controller:`` section does; ``--controller example|module:callable|none``
overrides it.  A controller is a factory ``factory(params, settings) -> law(t, state)`` whose
law returns the brake command in N from the state by name (:class:`slide_sim.core.state.State`).
"""

import importlib
import math
from typing import Any, Callable, Mapping

from slide_sim.core.params import ParameterError

PARAMETER = 'control.controller'
NONE = 'none'
# Short names a line or the flag may use for a shipped controller.
NAMED = {'example': 'slide_sim.control.braking_curve:for_ride'}
ALLOWED = ("'none', 'example' (slide_sim.control.braking_curve) or a factory "
           "'module:callable' called as factory(params, settings) -> law(t, state)")


def callable_path(text: str, where: str = PARAMETER) -> str | None:
    """Return the ``module:callable`` a controller name stands for, or None for 'none'.

    Raises :class:`ParameterError` naming ``where`` (the parameter or the flag).
    """
    if not isinstance(text, str) or not text.strip():
        raise ParameterError(where, text, ALLOWED)
    text = text.strip()
    if text == NONE:
        return None
    if text in NAMED:
        return NAMED[text]
    module, sep, attr = text.partition(':')
    if not sep or not module or not attr:
        raise ParameterError(where, text, ALLOWED)
    return text


def load(text: str, where: str = PARAMETER) -> Callable | None:
    """Import the factory a controller name stands for (None for 'none')."""
    path = callable_path(text, where)
    if path is None:
        return None
    module, _, attr = path.partition(':')
    try:
        obj = importlib.import_module(module)
    except ImportError as exc:
        raise ParameterError(where, text, f'{ALLOWED}; cannot import {module!r} ({exc})'
                             ) from None
    for part in attr.split('.'):
        obj = getattr(obj, part, None)
        if obj is None:
            raise ParameterError(where, text, f'{ALLOWED}; {module!r} has no {attr!r}')
    if not callable(obj):
        raise ParameterError(where, text, f'{ALLOWED}; {path!r} is not callable')
    return obj


def make_brake(factory: Callable | None, params: Mapping[str, Any], settings: Mapping,
               record: list | None = None):
    """Build the run loop's ``brake(t, sim)`` from a controller factory, or None.

    The factory is called as ``factory(params, settings)``; its law sees the state by name
    each step.  A command that is not a finite force >= 0 raises ValueError.  ``record``
    collects ``(t, command)`` when given.
    """
    if factory is None:
        return None
    law = factory(params, dict(settings))

    def brake(t: float, sim) -> float:
        command = float(law(t, sim.state))
        if not (math.isfinite(command) and command >= 0.0):
            raise ValueError(f'the controller commanded {command!r} N at t = {t:.6g} s; '
                             'allowed is a finite force >= 0')
        if record is not None:
            record.append((t, command))
        return command

    return brake


SETTINGS = 'control.settings'


def settings_of(params: Mapping[str, Any]) -> dict[str, Any]:
    """Return the declared controller's settings from ``control.settings`` ('a=1 b=2').

    Each value is read as a YAML scalar (a number, true/false or a word); the controller's
    factory checks the names and values against its own table.
    """
    import yaml
    text = str(params.get(SETTINGS, '') or '')
    out: dict[str, Any] = {}
    for item in text.replace(',', ' ').split():
        name, sep, value = item.partition('=')
        if not sep or not name or not value:
            raise ParameterError(SETTINGS, text, "'name=value' items separated by spaces")
        try:
            out[name] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise ParameterError(SETTINGS, text, f'{name}: a number, true/false or a word'
                                 ) from None
    return out


def chosen(params: Mapping[str, Any], override: str | None = None,
           where: str = '--controller') -> str:
    """Return the controller a run uses: ``override`` (a flag), else the line's own."""
    if override is not None:
        callable_path(override, where)
        return override.strip()
    return str(params[PARAMETER]).strip()


def brake_for(params: Mapping[str, Any], override: str | None = None,
              settings: Mapping | None = None, record: list | None = None
              ) -> tuple[Callable | None, str]:
    """Return ``(brake(t, sim) or None, the controller's name)`` for a run of ``params``."""
    name = chosen(params, override)
    where = '--controller' if override is not None else PARAMETER
    factory = load(name, where)
    if settings is None:
        settings = settings_of(params) if factory is not None else {}
    try:
        return make_brake(factory, params, settings, record), name
    except ParameterError as exc:  # a setting the controller's own table refuses
        raise ParameterError(SETTINGS, params.get(SETTINGS, ''), str(exc)) from None
