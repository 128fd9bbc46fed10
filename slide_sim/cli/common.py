"""What every ``slide_sim`` command shares: output checks made before any work, JSON output."""

import json
import os
import tempfile

from slide_sim.core.figures import json_safe
from slide_sim.core.params import ParameterError


def refuse_same_file(out: str | None, inputs) -> None:
    """Refuse an output path that names one of the inputs (never overwrite an input)."""
    if not out:
        return
    for source in inputs:
        try:
            same = os.path.exists(out) and os.path.samefile(out, source)
        except OSError:
            same = False
        if same:
            raise ParameterError('--out', out, f'a new file, not the input {source} (an input '
                                 'is never overwritten)')


def json_line(summary: dict) -> str:
    """One JSON object; a non-finite number (no JSON token) is written as null."""
    return json.dumps(json_safe(summary), allow_nan=False)


def writable_folder(flag: str, folder: str) -> None:
    """Refuse a folder that cannot take new files, before any work is done."""
    folder = folder or '.'
    if not os.path.isdir(folder):
        what = 'a file' if os.path.exists(folder) else 'missing'
        raise ParameterError(flag, folder, f'a folder that exists or can be made (this is {what})')
    try:  # a real try: root passes os.access() on a read-only file system
        fd, probe = tempfile.mkstemp(dir=folder, prefix='.slide_sim-probe-')
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ParameterError(flag, folder, f'a folder you can write to ({exc.strerror})'
                             ) from None


def output_folder(folder: str, flag: str, what: str = 'the output files') -> None:
    """Make the output folder ``folder`` if needed and check that it takes new files."""
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise ParameterError(flag, folder, f'a folder for {what} (this is a file)')
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as exc:
        raise ParameterError(flag, folder, f'a folder that can be made ({exc.strerror})'
                             ) from None
    writable_folder(flag, folder)
