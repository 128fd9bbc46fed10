"""The cases of a campaign: the grid product times the seeded Monte Carlo draws, each hashed.

Case k of a spec is always the same case: the grid axes vary in spec order (the first
slowest), the draws come from one ``numpy.random.Generator(PCG64(seed))`` in a fixed order
(axis by axis, all cases at once), and each case is identified by a hash of its full
parameter set (every parameter of the table, the controller and its settings, the duration and
the stop rule), so a resumed run recognises the cases it has already done.  An axis
``same_as`` another takes that axis's value in each case (it adds no cases).
"""

from dataclasses import dataclass
import hashlib
import itertools
import json

import numpy as np

from slide_sim.campaign.spec import CONTROLLER_PREFIX, CampaignSpec, SpecError, check_value
from slide_sim.core.params import ParameterError, Params, with_elements

TRUNC_TRIES = 1000  # rounds of redraws for a truncated normal before the spec is refused


@dataclass(frozen=True)
class Case:
    """One ride: its position in the spec, its id and the values of the varied parameters."""

    index: int
    case_id: str
    varied: dict


def split(varied: dict) -> tuple[dict, dict]:
    """Split varied values into (simulator parameters, controller settings)."""
    params = {k: v for k, v in varied.items() if not k.startswith(CONTROLLER_PREFIX)}
    settings = {k[len(CONTROLLER_PREFIX):]: v for k, v in varied.items()
                if k.startswith(CONTROLLER_PREFIX)}
    return params, settings


def case_params(payload: dict, varied: dict) -> tuple[Params, dict]:
    """Return the full Params and controller settings of a case; raise ParameterError."""
    params, settings = split(varied)
    full = Params(with_elements({**payload['base_values'], **payload['overrides'], **params}))
    return full, {**payload['controller_settings'], **settings}


def case_hash(payload: dict, params: Params, settings: dict) -> str:
    """Hash the full parameter set of a case (16 hex digits of SHA-256)."""
    doc = {'params': dict(params), 'controller': payload['controller'],
           'settings': settings, 'duration': payload['duration'],
           'stop_on_arrival': payload['stop_on_arrival']}
    text = json.dumps(doc, sort_keys=True, separators=(',', ':'))  # floats as repr: exact
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _draw(rng: np.random.Generator, axis, n: int) -> np.ndarray:
    if axis.kind == 'uniform':
        return rng.uniform(axis.args[0], axis.args[1], n)
    if axis.kind == 'normal':
        return rng.normal(axis.args[0], axis.args[1], n)
    mean, sd, low, high = axis.args
    out = rng.normal(mean, sd, n)
    for _ in range(TRUNC_TRIES):
        bad = (out < low) | (out > high)
        if not bad.any():
            return out
        out[bad] = rng.normal(mean, sd, int(bad.sum()))
    raise SpecError(f'axes.{axis.name}.truncnormal = {list(axis.args)}: an impossible '
                    f'distribution in practice, [low, high] holds almost none of it')


def generate(spec: CampaignSpec) -> list[Case]:
    """Every case of ``spec``, checked (ranges, joint rules); raise SpecError on the first bad."""
    grids = spec.grid_axes
    points = list(itertools.product(*(a.values for a in grids))) or [()]
    n = len(points) * spec.samples
    draws = {}
    if spec.random_axes:
        rng = np.random.Generator(np.random.PCG64(spec.seed))
        for axis in spec.random_axes:
            draws[axis.name] = _draw(rng, axis, n)
    payload = spec.payload()
    cases = []
    seen = {}
    for index in range(n):
        point = points[index // spec.samples]
        varied = {a.name: v for a, v in zip(grids, point, strict=True)}
        for name, values in draws.items():
            varied[name] = check_value(name, float(values[index]))
        for axis in spec.axes:
            if axis.linked:  # the value of the axis it follows, checked as its own parameter
                try:
                    varied[axis.name] = check_value(axis.name, varied[axis.args[0]])
                except SpecError as exc:
                    raise SpecError(f'case {index}: axes.{axis.name}.same_as '
                                    f'{axis.args[0]!r}: {exc}') from None
        varied = {a.name: varied[a.name] for a in spec.axes}  # spec order
        try:
            params, settings = case_params(payload, varied)
            if payload['controller'] is not None:
                _check_settings(payload['controller'], settings)
        except ParameterError as exc:
            raise SpecError(f'case {index} ({_show(varied)}): {exc}') from None
        case_id = case_hash(payload, params, settings)
        if case_id in seen:
            raise SpecError(f'cases {seen[case_id]} and {index} are the same ride '
                            f'({_show(varied)}): an axis repeats a value')
        seen[case_id] = index
        cases.append(Case(index, case_id, varied))
    return cases


def _check_settings(controller: str, settings: dict) -> None:
    # The example law validates its settings up front; others are checked by the probe run.
    if controller.startswith('slide_sim.control.braking_curve:'):
        from slide_sim.control.braking_curve import validate
        validate({k: v for k, v in settings.items()})


def _show(varied: dict) -> str:
    return ', '.join(f'{k} = {v!r}' for k, v in varied.items())
