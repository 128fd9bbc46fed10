"""Finish a pip install into a virtualenv: the ``ros2 run`` layout, and a warm JIT cache.

``ros2 run slide_sim EXE`` looks for ``<prefix>/lib/slide_sim/EXE`` where ``<prefix>`` is the
package's ament prefix.  colcon puts console scripts there (setup.cfg ``install_scripts``); a
pip install puts them in ``<venv>/bin`` only.  ``--link-executables`` links each of this
distribution's console scripts into ``<venv>/lib/slide_sim/``.  ``--warm-up`` compiles the
numba kernels once, so that the first run (and parallel test processes) load them from cache.

numba caches a kernel next to the module it compiled, so the warm-up must import the
*installed* package: run from the repository root, ``python -m`` puts the current folder
first on ``sys.path`` and the checkout's ``slide_sim/`` would be compiled and cached instead
(the first real run then compiles again). ``--warm-up`` refuses that; the Makefile runs it
from the venv folder.
"""

import argparse
from importlib import metadata
import os
import sys

PACKAGE = 'slide_sim'


def console_scripts() -> list[str]:
    """Names of the console scripts this distribution installs."""
    dist = metadata.distribution(PACKAGE)
    return sorted(ep.name for ep in dist.entry_points if ep.group == 'console_scripts')


def link_executables(prefix: str = sys.prefix) -> list[str]:
    """Link ``<prefix>/lib/slide_sim/<exe>`` to ``<prefix>/bin/<exe>``; return the links."""
    target_dir = os.path.join(prefix, 'lib', PACKAGE)
    os.makedirs(target_dir, exist_ok=True)
    made = []
    for name in console_scripts():
        source = os.path.join(prefix, 'bin', name)
        link = os.path.join(target_dir, name)
        if not os.path.exists(source):
            raise FileNotFoundError(f'console script {source} is missing; reinstall slide_sim')
        if os.path.lexists(link):
            os.remove(link)
        os.symlink(source, link)
        made.append(link)
    return made


def package_dir() -> str:
    """Return the folder of the ``slide_sim`` package this interpreter imports."""
    import slide_sim
    return os.path.dirname(os.path.abspath(slide_sim.__file__))


def is_source_checkout(folder: str) -> bool:
    """Tell whether ``folder`` is the package inside a source tree (setup.py beside it)."""
    return os.path.isfile(os.path.join(os.path.dirname(folder), 'setup.py'))


def warm_up() -> str:
    """Compile (or load from cache) every numba kernel of the installed package; return it.

    Raises RuntimeError when the imported package is a source checkout.
    """
    folder = package_dir()
    if is_source_checkout(folder):
        raise RuntimeError(
            f'the warm-up imported slide_sim from the source tree {folder}, not the installed '
            'package (the current folder comes first on sys.path): its kernels would be '
            'cached there. Run it from another folder, e.g. cd .venv && bin/python -m '
            'slide_sim.venv_setup --warm-up')
    from slide_sim.core.warmup import compile_kernels
    compiled, seconds = compile_kernels()
    print(('compiled' if compiled else 'loaded') + f' the physics kernels in {seconds:.1f} s')
    return folder


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--link-executables', action='store_true')
    parser.add_argument('--warm-up', action='store_true')
    args = parser.parse_args(argv)
    if args.link_executables:
        for link in link_executables():
            print(f'linked {link}')
    if args.warm_up:
        try:
            print(f'compiled the kernels of {warm_up()}')
        except RuntimeError as exc:
            print(f'venv_setup: error: {exc}', file=sys.stderr)
            return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
