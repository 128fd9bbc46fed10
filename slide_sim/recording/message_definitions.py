"""Full ``ros2msg`` schema texts of message types, read from the installed ``.msg`` files.

The text is laid out as rosbag2 writes it into MCAP: the type's own ``.msg`` text, then each
dependency once (depth first, dependencies of a file in sorted order), each after a line of
80 ``=`` and a line ``MSG: pkg/Type``.  The heading has no ``msg/``; Foxglove's parser refuses
``MSG: pkg/msg/Type``.  Every text is made to end with a newline before the next separator,
since some installed files lack a final one.  Nothing is typed by hand: the files are found
through the ament index (``<share>/<pkg>/msg/<Type>.msg``).
"""

import json
import os
import re
import sys

PRIMITIVES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
    'uint32', 'int64', 'uint64', 'string', 'wstring'))
SEPARATOR = '=' * 80
_BOUND = re.compile(r'(\[[^\]]*\]|<=\d+)')
# Types recorded where their package may not be installed: the .msg text as the package ships
# it (ros2/geometry2, tf2_msgs/msg/TFMessage.msg, Jazzy).  Its dependencies are read from the
# installed files as usual.
EMBEDDED = {('tf2_msgs', 'TFMessage'): 'geometry_msgs/TransformStamped[] transforms\n'}


def type_name(msg_class) -> str:
    """Return ``pkg/msg/Type`` for a generated message class (``std_msgs.msg.Float64``)."""
    package = msg_class.__module__.split('.')[0]
    return f'{package}/msg/{msg_class.__name__}'


def _share_dir(package: str) -> str:
    try:
        from ament_index_python.packages import get_package_share_directory
        return get_package_share_directory(package)
    except Exception:  # no AMENT_PREFIX_PATH, or a package only the interpreter prefix has
        path = os.path.join(sys.prefix, 'share', package)
        if os.path.isdir(path):
            return path
        raise LookupError(f'message package {package!r} is not installed (looked in the ament '
                          f'index and {path})') from None


def msg_text(package: str, name: str) -> str:
    """Return the text of ``<share>/<package>/msg/<name>.msg`` (or the embedded text)."""
    try:
        share = _share_dir(package)
    except LookupError:
        if (package, name) in EMBEDDED:
            return EMBEDDED[(package, name)]
        raise
    path = os.path.join(share, 'msg', name + '.msg')
    with open(path, encoding='utf-8') as stream:
        return stream.read()


def dependencies(text: str, package: str) -> list[str]:
    """Return the sorted ``pkg/Type`` names of the non-primitive field types in a .msg text."""
    found = set()
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        field_type = _BOUND.sub('', line.split()[0])
        if field_type in PRIMITIVES:
            continue
        found.add(field_type if '/' in field_type else f'{package}/{field_type}')
    return sorted(found)


def full_definition(name: str) -> str:
    """Return the concatenated definition of ``pkg/msg/Type`` (or ``pkg/Type``)."""
    parts = name.split('/')
    package, type_ = parts[0], parts[-1]
    seen: set[str] = set()
    out: list[str] = []

    def add(package: str, type_: str) -> None:
        text = msg_text(package, type_)
        out.append(text if text.endswith('\n') else text + '\n')
        for dep in dependencies(text, package):
            if dep not in seen:
                seen.add(dep)
                out.append(f'{SEPARATOR}\nMSG: {dep}\n')
                dep_package, dep_type = dep.split('/')
                add(dep_package, dep_type)

    add(package, type_)
    return ''.join(out)


def type_hash(name: str) -> str | None:
    """Return the ``RIHS01_...`` type hash of ``pkg/msg/Type``, or None.

    Read from the installed type description (``<share>/<pkg>/msg/<Type>.json``, generated
    with the type support); None where the package or the file is not installed.
    """
    package, type_ = name.split('/')[0], name.split('/')[-1]
    try:
        path = os.path.join(_share_dir(package), 'msg', type_ + '.json')
        with open(path, encoding='utf-8') as stream:
            hashes = json.load(stream)['type_hashes']
    except (LookupError, OSError, ValueError, KeyError):
        return None
    full = f'{package}/msg/{type_}'
    return next((h['hash_string'] for h in hashes if h.get('type_name') == full), None)
