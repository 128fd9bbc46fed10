"""Where the shipped scenario configs live, and how a name on the command line finds one."""

import os
import sys

PACKAGE = 'slide_sim'


def config_dir() -> str:
    """Return the installed ``share/slide_sim/config`` folder (colcon or pip), else the checkout's.

    The ament index is asked first (colcon installs and sourced workspaces), then the
    interpreter prefix that ``pip install`` writes data_files to, then the checkout.
    """
    candidates = []
    try:
        from ament_index_python.packages import get_package_share_directory
        candidates.append(os.path.join(get_package_share_directory(PACKAGE), 'config'))
    except Exception:  # not on an ament index: a plain pip or source-tree run
        pass
    candidates.append(os.path.join(sys.prefix, 'share', PACKAGE, 'config'))
    candidates.append(os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                   'config'))
    for path in candidates:
        if os.path.isdir(path):
            return path
    raise FileNotFoundError('no slide_sim config folder found; looked in ' + ', '.join(candidates))


def list_scenarios() -> list[tuple[str, str]]:
    """Return ``(name, path)`` of every shipped config, sorted by name."""
    folder = config_dir()
    names = sorted(f for f in os.listdir(folder) if f.endswith('.yaml'))
    return [(name[:-len('.yaml')], os.path.join(folder, name)) for name in names]


def resolve(config: str) -> str:
    """Return a config path as given, or the shipped scenario of that name (``zipline``)."""
    if os.path.exists(config):
        return config
    for name, path in list_scenarios():
        if config in (name, name + '.yaml'):
            return path
    known = ', '.join(name for name, _ in list_scenarios())
    raise FileNotFoundError(f'config {config!r} is neither a file nor a shipped scenario '
                            f'({known})')


def first_line(path: str) -> str:
    """Return the first comment line of a config: its one-line description."""
    with open(path, encoding='utf-8') as stream:
        for line in stream:
            if line.startswith('#'):
                return line.lstrip('#').strip()
    return ''
