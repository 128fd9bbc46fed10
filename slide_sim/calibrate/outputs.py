"""The fit's files: ``calibrated.yaml`` (the line with the fitted values) and ``fit.json``.

``calibrated.yaml`` is the line's own params file with the fitted values written in place
(its comments and order kept) and a header naming the rides, so ``slide_sim simulate``,
``slide_sim campaign`` (as ``base:``) and the node take it like any scenario.  It is read
back before it is kept: every fitted value must come back to the bit.
"""

import json
import os
import re

from slide_sim.calibrate.errors import CalibrationError
from slide_sim.core.figures import json_safe
from slide_sim.core.params import ParameterError, Params
from slide_sim.core.params_file import load_params_file


def _header(line: str, rides_files: list[str], rides, result) -> str:
    files = ', '.join(os.path.basename(f) for f in rides_files) or 'the rides given'
    out = [f'# Calibrated by slide_sim calibrate from {len(rides)} measured ride(s) of '
           f'{files}:']
    for r in rides:
        known = ', '.join(f'{k}={v:g}' if isinstance(v, float) else f'{k}={v}'
                          for k, v in r.set.items())
        out.append(f'#   {r.name} ({os.path.basename(r.path)}, {r.n} points'
                   + (f'; {known}' if known else '') + ')')
    out.append('# Fitted (95 % interval):')
    for name in result.names:
        iv = result.intervals[name]
        text = 'no interval' if iv is None else f'[{iv[0]:.6g}, {iv[1]:.6g}]'
        out.append(f'#   {name} = {result.values[name]:.6g} {text}')
    out.append('# residual per ride (rms, m/s): ' + ', '.join(
        f'{r["ride"]} {r["rms_m_s"]:.3f}' for r in result.residuals))
    out.append(f'# The rest is {os.path.basename(line)}, with the fitted values in place; each '
               "ride's own values (mass, wind, temperature) are not in it.")
    return '\n'.join(out) + '\n'


def _edit(text: str, values: dict[str, float]) -> str | None:
    """Write ``values`` into a flat params file's text; None if its layout is not flat."""
    lines = text.splitlines(keepends=True)
    for name, value in values.items():
        pattern = re.compile(r'^(\s+)' + re.escape(name) + r':(\s*)([^#\n]*?)(\s*#.*)?$')
        hits = [i for i, ln in enumerate(lines) if pattern.match(ln.rstrip('\n'))]
        if len(hits) > 1:
            return None
        if hits:
            i = hits[0]
            m = pattern.match(lines[i].rstrip('\n'))
            lines[i] = f'{m.group(1)}{name}: {value!r}{m.group(4) or ""}  # fitted\n'
            continue
        anchor = [i for i, ln in enumerate(lines) if re.match(r'^\s+ros__parameters:\s*$', ln)]
        if len(anchor) != 1 or anchor[0] + 1 >= len(lines):
            return None
        nxt = lines[anchor[0] + 1]
        indent = nxt[:len(nxt) - len(nxt.lstrip())]
        if not indent:
            return None
        lines.insert(anchor[0] + 1, f'{indent}{name}: {value!r}  # fitted\n')
    return ''.join(lines)


def _flat(values: dict) -> str:
    out = ['/**:\n', '  ros__parameters:\n']
    for name, value in values.items():
        out.append(f'    {name}: {json.dumps(value)}\n')
    return ''.join(out)


def write_calibrated(line: str, out_path: str, rides_files: list[str], rides, result) -> str:
    """Write the calibrated line to ``out_path``; check that it reads back; return the path."""
    with open(line, encoding='utf-8') as stream:
        text = stream.read()
    body = _edit(text, result.values)
    if body is None:  # a nested or repeated layout: write every value of the line flat
        body = _flat({**load_params_file(line), **result.values})
    tmp = out_path + '.tmp'
    with open(tmp, 'w', encoding='utf-8') as stream:
        stream.write(_header(line, rides_files, rides, result) + body)
    try:
        back = load_params_file(tmp)
        Params(back)
    except ParameterError as exc:
        os.remove(tmp)
        raise CalibrationError(f'the calibrated line does not validate: {exc}') from None
    wrong = {k: back.get(k) for k, v in result.values.items() if back.get(k) != v}
    if wrong:
        os.remove(tmp)
        raise RuntimeError(f'the calibrated line reads back other values: {wrong}')
    os.replace(tmp, out_path)
    return out_path


def write_fit_json(path: str, line: str, rides_files: list[str], rides, result,
                   settings: dict) -> str:
    """``fit.json``: values, intervals, correlation, residuals, settings and the data used."""
    doc = result.as_dict()
    doc.update({'line': os.path.abspath(line),
                'rides_files': [os.path.abspath(f) for f in rides_files],
                'settings': settings,
                'data': [{**r.describe(), 'x': r.x, 'measured_m_s': r.speed,
                          'simulated_m_s': p, 'rows': r.rows}
                         for r, p in zip(rides, result.predictions, strict=True)]})
    with open(path + '.tmp', 'w', encoding='utf-8') as stream:
        json.dump(json_safe(doc), stream, indent=1, allow_nan=False)
    os.replace(path + '.tmp', path)
    return path
