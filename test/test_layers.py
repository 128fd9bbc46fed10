"""The package's layers hold their import direction, and its import graph has no cycle.

Read from the source: every import statement (module level and inside functions), relative
ones resolved, and ``importlib.import_module`` / ``__import__`` with a constant name. Then for
the core by importing it in a fresh interpreter where rclpy, mcap and matplotlib cannot load.

Layers, lowest first (a layer imports only those before it, and itself):

    topic_names                 names, no imports
    core                        physics, no ROS
    summary_text                the text of a run summary (over core's figures)
    control                     braking laws, no ROS (the node and campaigns run them)
    messages                    message building: topic table, QoS, state messages, markers
    recording                   MCAP writing and reading, the step emitter, headless runs
    analysis                    recorded runs as arrays and summaries
    campaign                    design campaigns
    calibrate                   calibration of a line from recorded rides
    design                      design search over campaigns
    ros                         the nodes
    cli, testing, venv_setup    the tools on top
"""

import ast
import os
import subprocess
import sys

import pytest

import slide_sim

PACKAGE = os.path.dirname(os.path.abspath(slide_sim.__file__))
ROOT = 'slide_sim'

# Per layer: the layers of slide_sim it may import (besides itself).
ALLOWED = {
    'package': {'core'},                      # slide_sim/__init__.py
    'topic_names': set(),
    'summary_text': {'core'},               # reads nested figures with core's flatten
    'core': {'package'},
    'control': {'package', 'core'},
    'messages': {'package', 'core', 'topic_names'},
    'recording': {'package', 'core', 'messages', 'topic_names'},
    'analysis': {'package', 'core', 'recording', 'topic_names'},
    'campaign': {'package', 'core', 'control', 'recording', 'analysis', 'summary_text',
                 'topic_names'},
    'ros': {'package', 'core', 'control', 'messages', 'recording', 'topic_names',
            'summary_text'},
    # Calibration drives the core, reads files through recording.bag and may use the
    # campaign's process pool; never a node (FORBIDDEN keeps it off the recorder).
    'calibrate': {'package', 'core', 'control', 'recording', 'campaign', 'topic_names'},
    # The design search runs its envelopes as campaigns; never a node.
    'design': {'package', 'core', 'campaign'},
    'cli': {'package', 'core', 'control', 'recording', 'analysis', 'campaign', 'calibrate',
            'design', 'summary_text', 'topic_names'},
    'testing': {'package', 'core', 'analysis', 'recording', 'messages', 'ros', 'topic_names'},
    'venv_setup': {'package', 'core'},
}

# Per layer: outside modules it must never import.
FORBIDDEN = {
    'core': ('rclpy', 'mcap', 'mcap_ros2', 'matplotlib', 'rosidl_runtime_py',
             'std_msgs', 'geometry_msgs'),
    'control': ('rclpy', 'mcap', 'std_msgs', 'geometry_msgs'),
    # Message building: message types and QoS profiles, never a node or an executor.
    'messages': ('rclpy.node', 'rclpy.executors', 'mcap', 'mcap_ros2'),
    # The recording layer writes and reads files; it may use message types, never a node.
    'recording': ('rclpy.node', 'rclpy.executors'),
    'analysis': ('rclpy',),
    'campaign': ('rclpy.node', 'rclpy.executors'),
    'calibrate': ('rclpy', 'slide_sim.recording.recorder'),
    'design': ('rclpy',),
}

# Cycles still to break, listed only while they are there (test_known_cycles_are_still_there
# says when to delete an entry). None left: core dynamics <-> catenary and calibrate's
# rides <-> readers were broken.
KNOWN_CYCLES: list[set] = []


def modules_of(root: str) -> dict[str, str]:
    """Every module of the package folder ``root`` (named ``slide_sim``): dotted name -> path."""
    found = {}
    for folder, _, files in os.walk(root):
        rel = os.path.relpath(folder, os.path.dirname(root)).replace(os.sep, '.')
        for name in files:
            if name.endswith('.py'):
                module = rel if name == '__init__.py' else f'{rel}.{name[:-3]}'
                found[module] = os.path.join(folder, name)
    return found


def _constant(node) -> str | None:
    return node.value if isinstance(node, ast.Constant) and isinstance(node.value, str) else None


def imports_of(path: str, module: str, known=()) -> set[str]:
    """Every module an import in ``path`` (the module ``module``) names, as absolute names.

    ``from a import b`` names ``a.b`` when that is a module in ``known``, else ``a`` (and
    ``a.b``, for the bans on outside modules). Relative imports are resolved against the
    module's package; ``importlib.import_module`` and ``__import__`` with constant names count.
    """
    tree = ast.parse(open(path, encoding='utf-8').read(), path)
    is_package = os.path.basename(path) == '__init__.py'
    package = module if is_package else module.rpartition('.')[0]
    found = set()

    def resolve(name: str, level: int) -> str:
        if not level:
            return name
        base = package.split('.')
        if level > 1:
            base = base[:-(level - 1)]
        return '.'.join(base + ([name] if name else []))

    def add_from(base: str, names) -> None:
        for alias in names:
            full = f'{base}.{alias}'
            if full in known:
                found.add(full)
            else:
                found.add(base)
                if not base.startswith(ROOT):
                    found.add(full)

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            add_from(resolve(node.module or '', node.level), [a.name for a in node.names])
        elif isinstance(node, ast.Call):
            func = node.func
            name = getattr(func, 'attr', None) or getattr(func, 'id', None)
            if name not in ('import_module', '__import__') or not node.args:
                continue
            target = _constant(node.args[0])
            if target is None:
                continue
            anchor = _constant(node.args[1]) if len(node.args) > 1 else None
            for kw in node.keywords:
                if kw.arg == 'package':
                    anchor = _constant(kw.value)
            if target.startswith('.'):
                level = len(target) - len(target.lstrip('.'))
                base = (anchor or package).split('.')
                base = base[:len(base) - level + 1]
                target = '.'.join(base + [target.lstrip('.')]).rstrip('.')
            found.add(target)
    return found


def layer_of(module: str) -> str:
    parts = module.split('.')
    return 'package' if len(parts) == 1 else parts[1]


def graph(root: str = PACKAGE) -> dict[str, set[str]]:
    """Return the package's import graph: module -> the package's modules it imports."""
    modules = modules_of(root)
    edges = {}
    for module, path in modules.items():
        names = imports_of(path, module, modules)
        edges[module] = {n for n in names if n in modules and n != module}
    return edges


def cycles(edges: dict[str, set[str]]) -> list[set[str]]:
    """Return the strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(component)

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def upward(edges: dict[str, set[str]]) -> list[str]:
    """Every import of a layer that its layer may not import, as 'a imports b'."""
    bad = []
    for module, targets in sorted(edges.items()):
        mine = layer_of(module)
        for target in sorted(targets):
            theirs = layer_of(target)
            if theirs != mine and theirs not in ALLOWED[mine]:
                bad.append(f'{module} ({mine}) imports {target} ({theirs})')
    return bad


def test_every_module_belongs_to_a_layer():
    assert sorted({layer_of(m) for m in modules_of(PACKAGE)} - set(ALLOWED)) == []


def test_no_layer_imports_an_upper_one():
    assert upward(graph()) == []


def test_the_import_graph_has_no_cycle():
    found = cycles(graph())
    assert [c for c in found if c not in KNOWN_CYCLES] == []


def test_known_cycles_are_still_there():
    # Once a known cycle is broken, its entry must go, so that it cannot come back unseen.
    found = cycles(graph())
    assert [c for c in KNOWN_CYCLES if c not in found] == []


@pytest.mark.parametrize('layer', sorted(FORBIDDEN))
def test_each_layer_imports_no_forbidden_outside_module(layer):
    modules = {m: p for m, p in modules_of(PACKAGE).items() if layer_of(m) == layer}
    assert modules, f'no modules in slide_sim/{layer}'
    broken = []
    for module, path in modules.items():
        for name in imports_of(path, module):
            for banned in FORBIDDEN[layer]:
                if name == banned or name.startswith(banned + '.'):
                    broken.append(f'{module} imports {name}')
    assert broken == []


def test_the_core_runs_where_ros_mcap_and_matplotlib_cannot_load():
    modules = sorted(m for m in modules_of(PACKAGE)
                     if layer_of(m) in ('core', 'control') and not m.endswith('__init__'))
    code = ('import sys\n'
            'for banned in ("rclpy", "mcap", "mcap_ros2", "matplotlib"):\n'
            '    sys.modules[banned] = None\n'
            + ''.join(f'import {m}\n' for m in modules)
            + 'from slide_sim.core.params import Params\n'
              'from slide_sim.core.run import Run\n'
              'run = Run(Params({"sim.duration": 0.1})).run_to_end()\n'
              'print(run.k, run.stop_reason)\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ['10', 'duration']


# --- the checks can fail --------------------------------------------------------------------
def _tree(tmp_path, files: dict[str, str]) -> str:
    root = tmp_path / ROOT
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    for folder in {p.parent for p in root.rglob('*.py')} | {root}:
        (folder / '__init__.py').touch()
    return str(root)


def test_the_checks_see_relative_importlib_and_function_level_back_imports(tmp_path):
    # The back-arrows a plain `from slide_sim.x import` scan missed.
    root = _tree(tmp_path, {
        'ros/zipline_sim.py': 'X = 1\n',
        'recording/a.py': 'from ..ros import zipline_sim\n',
        'recording/b.py': 'from . import a\ndef f():\n    from ..ros.zipline_sim import X\n',
        'recording/c.py': 'import importlib\nM = importlib.import_module("slide_sim.ros")\n',
        'core/d.py': 'def g():\n    return __import__("slide_sim.recording.a")\n',
    })
    bad = upward(graph(root))
    assert 'slide_sim.recording.a (recording) imports slide_sim.ros.zipline_sim (ros)' in bad
    assert 'slide_sim.recording.b (recording) imports slide_sim.ros.zipline_sim (ros)' in bad
    assert 'slide_sim.recording.c (recording) imports slide_sim.ros (ros)' in bad
    assert 'slide_sim.core.d (core) imports slide_sim.recording.a (recording)' in bad
    assert not any(line.startswith('slide_sim.recording.b') and 'recording.a' in line
                   for line in bad)  # within a layer is fine


def test_the_checks_see_a_cycle_through_a_function_level_import(tmp_path):
    root = _tree(tmp_path, {
        'core/x.py': 'from slide_sim.core import y\n',
        'core/y.py': 'def f():\n    from .x import something\n',
        'core/z.py': 'from slide_sim.core import x\n',
    })
    assert cycles(graph(root)) == [{'slide_sim.core.x', 'slide_sim.core.y'}]


def test_the_node_is_a_wiring_file_of_at_most_300_lines():
    # Issue 19: each concern in its module (lockstep, schedule, diagnostics, recordings,
    # outputs, serve), the node only wires them.
    with open(os.path.join(PACKAGE, 'ros', 'zipline_sim.py'), encoding='utf-8') as stream:
        assert len(stream.read().splitlines()) <= 300
