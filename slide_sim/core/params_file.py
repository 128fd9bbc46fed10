"""The one reader of ROS 2 params files and command-line values, as rcl reads them.

Split from :mod:`slide_sim.core.params` (the declaration table and the validated parameter
set), which this module reads into: YAML scalars typed as ``rcl_yaml_param_parser`` types
them, nested namespaces flattened into dotted names, the ``/**`` and node sections of a file,
``--set name=value`` assignments, and regular files only (no FIFO, no folder).
"""

import math
import os
import re
import stat
import sys
from typing import Any, Iterable, Mapping

import yaml

from slide_sim.core.params import (
    NODE_NAME,
    SPEC_BY_NAME,
    ParameterError,
    Params,
)


class ParamsFileError(ParameterError):
    """A params file (or a command-line value) that is not YAML as ROS 2 reads it."""

    def __init__(self, where: str, line: int | None, reason: str):
        self.name, self.value, self.allowed = where, line, reason
        ValueError.__init__(self, f'{where}{f", line {line}" if line else ""}: {reason}')


def flatten(tree: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """Flatten nested YAML mappings into dotted names, the way ROS params files do.

    A name given twice (``body.mass`` and ``body: {mass: ...}`` in one section) is refused,
    as is an empty mapping (a parameter namespace with no parameter in it).
    """
    out: dict[str, Any] = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, Mapping):
            if not value:
                raise ParameterError(name, {}, 'a value, or a mapping of parameters (this one '
                                     'is empty)')
            inner = flatten(value, name + '.')
        else:
            inner = {name: value}
        for dotted, leaf in inner.items():
            if dotted in out:
                raise ParameterError(dotted, leaf, f'given once (it is given twice, also as '
                                     f'{out[dotted]!r}); ROS would silently keep the last')
            out[dotted] = leaf
    return out


# --- the one reader of params YAML: values as rcl_yaml_param_parser reads them ------------
#
# rcl (rcl_yaml_param_parser/src/parse.c, get_value) types an unquoted scalar in this order:
# one of the YAML 1.1 boolean words; else an integer if strtol(value, base 0) takes all of it
# without overflow (so 0x1F is hex and 010 octal); else a double if strtod takes all of it
# without a range error (8.0e1, 1e308, 1e-10, .inf, nan; 1e999 and subnormals like 1e-310 are
# range errors and stay strings); else a string.  Quoted scalars are strings.  An empty value
# is an error ("No value").  PyYAML's own typing (YAML 1.1: 1e-10 is a string, 1:20 is 80,
# 1_0 is 10, 070 is 56) is not used, so the CLI, the campaigns and the node read one file the
# same way, with YAML 1.2's numbers where they and rcl agree.  Where they disagree, the value
# is refused: an integer with a leading zero (070 is 70 in YAML 1.2, octal 56 to rcl's strtol;
# 080 is a double 80.0 to rcl).  Keys are names, never typed (``y:`` is the key 'y', as rcl
# reads it, not YAML 1.1's True).

TRUE_WORDS = frozenset('Y y yes Yes YES true True TRUE on On ON'.split())
FALSE_WORDS = frozenset('N n no No NO false False FALSE off Off OFF'.split())
_RCL_SPECIAL = {'.nan': math.nan, '.NaN': math.nan, '.NAN': math.nan}
for _word in ('.inf', '.Inf', '.INF'):
    _RCL_SPECIAL[_word] = _RCL_SPECIAL['+' + _word] = math.inf
    _RCL_SPECIAL['-' + _word] = -math.inf
# ASCII only: Python's \\d and float() also take other scripts' digits ('.١'), strtod does not.
_STRTOL = re.compile(r'[+-]?(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)', re.ASCII)
_STRTOD = re.compile(r'[+-]?((\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|inf(inity)?|nan(\([0-9A-Za-z_]*\))?'
                     r'|0[xX]([0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)([pP][+-]?\d+)?)',
                     re.IGNORECASE | re.ASCII)
MAX_DEPTH = 32  # nesting of a params file (a namespace per level); rcl's own stack is 64


_LEADING_ZERO = re.compile(r'[+-]?0[0-9]+', re.ASCII)


class LeadingZero(ValueError):
    """An integer written with a leading zero: YAML 1.2 and rcl read it differently."""

    def __init__(self, text: str):
        digits = text.lstrip('+-').lstrip('0') or '0'
        sign = '-' if text.startswith('-') else ''
        rcl = ('octal ' + str(int(sign + text.lstrip('+-'), 8))
               if re.fullmatch(r'[+-]?0[0-7]+', text) else f'the double {float(text)!r}')
        super().__init__(f'{text} has a leading zero, which ROS 2 reads as {rcl} and YAML 1.2 '
                         f'as {sign}{digits}: write {sign}{digits} (or {sign}{digits}.0 for a '
                         'double)')


def rcl_scalar(text: str, quoted: bool = False) -> Any:
    """Type a YAML scalar as rcl does (see above): bool, int, float or str.

    Raises :class:`LeadingZero` for an integer written with a leading zero (``070``).
    """
    if quoted:
        return text
    if _LEADING_ZERO.fullmatch(text):
        raise LeadingZero(text)
    if text in TRUE_WORDS:
        return True
    if text in FALSE_WORDS:
        return False
    m = _STRTOL.fullmatch(text)
    if m:
        digits = m.group(1)
        base = 16 if digits[:2] in ('0x', '0X') else 8 if len(digits) > 1 and digits[0] == '0' \
            else 10
        value = int(text, base) if base == 10 else int(text[0] + digits if text[0] in '+-'
                                                        else digits, base)
        if -2**63 <= value < 2**63:
            return value
    if text in _RCL_SPECIAL:
        return _RCL_SPECIAL[text]
    if _STRTOD.fullmatch(text):
        body = text.lstrip('+-')
        if body[:2] in ('0x', '0X'):
            value = float.fromhex(text)
        elif body[:3].lower() == 'nan':
            value = math.nan
        else:
            value = float(text)
        if body[:3].lower() not in ('inf', 'nan') and _range_error(body, value):
            return text  # strtod's ERANGE: rcl keeps it as a string
        return value
    return text


def _range_error(body: str, value: float) -> bool:
    """Whether strtod would set ERANGE: overflow, a subnormal, or a non-zero that became 0."""
    if math.isinf(value) or 0.0 < abs(value) < sys.float_info.min:
        return True
    hexa = body[:2] in ('0x', '0X')
    mantissa = re.split('[pP]' if hexa else '[eE]', body[2:] if hexa else body)[0]
    return value == 0.0 and any(c not in '0.' for c in mantissa)


def parse_params_text(text: str, where: str, empty: bool = False) -> Any:
    """Read params YAML (one document) as rcl reads it; raise ParameterError with the reason.

    Refused, where PyYAML or rcl would do otherwise: a key given twice in one mapping (rcl and
    PyYAML keep the last), anchors and aliases (rcl cannot read them), tags, a nesting deeper
    than MAX_DEPTH (PyYAML would recurse until RecursionError), an empty value (rcl: "No
    value"), a mapping or list as a key, and more than one document.  ``empty``: read an
    empty value as None instead (campaign specs, which are not ROS files).
    """
    try:
        events = yaml.parse(text, Loader=yaml.SafeLoader)
        stack: list[list] = []  # [container, pending key (mappings), key lines]
        root: list = []
        documents = 0
        for event in events:
            line = event.start_mark.line + 1 if event.start_mark else 0
            if isinstance(event, yaml.DocumentStartEvent):
                documents += 1
                if documents > 1:
                    raise ParamsFileError(where, line, 'a second YAML document (after ---): '
                                         'a params file is one document')
                continue
            if isinstance(event, (yaml.StreamStartEvent, yaml.StreamEndEvent,
                                  yaml.DocumentEndEvent)):
                continue
            if isinstance(event, yaml.AliasEvent) or getattr(event, 'anchor', None):
                raise ParamsFileError(where, line, 'an anchor or alias (&name, *name): '
                                     'ROS 2 cannot read them; write the value out')
            if isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
                done = stack.pop()[0]
                _put(stack, root, done, line, where)
                continue
            if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
                if len(stack) >= MAX_DEPTH:
                    raise ParamsFileError(where, line, f'nested deeper than {MAX_DEPTH} '
                                         'levels')
                if stack and isinstance(stack[-1][0], dict) and stack[-1][1] is _NO_KEY:
                    raise ParamsFileError(where, line, 'a mapping or a list as a key: '
                                         'keys are plain names')
                stack.append([{} if isinstance(event, yaml.MappingStartEvent) else [],
                              _NO_KEY, {}])
                continue
            # A scalar.
            tag = event.tag if event.tag not in (None, '!') else None
            if tag is not None:
                raise ParamsFileError(where, line, f'a tag ({tag}): ROS 2 types values '
                                         'by their text, write the value plain')
            quoted = event.style in ("'", '"')
            if not quoted and event.value == '' and empty:
                _put(stack, root, None, line, where)
                continue
            if not quoted and event.value == '' and stack:
                top = stack[-1]
                if not (isinstance(top[0], dict) and top[1] is _NO_KEY):
                    key = top[1] if isinstance(top[0], dict) else f'item {len(top[0])}'
                    raise ParamsFileError(where, line, f'{key!r} has no value (ROS 2 '
                                         "refuses an empty value; write '' for an empty "
                                         'string)')
            if stack and isinstance(stack[-1][0], dict) and stack[-1][1] is _NO_KEY:
                _put(stack, root, event.value, line, where)  # a key: a name, as rcl reads it
                continue
            try:
                value = rcl_scalar(event.value, quoted)
            except LeadingZero as exc:
                raise ParamsFileError(where, line, str(exc)) from None
            _put(stack, root, value, line, where)
    except yaml.YAMLError as exc:
        raise ParamsFileError(where, None, 'not valid YAML (' + ' '.join(str(exc).split())
                              + ')') from None
    return root[0] if root else None


_NO_KEY = object()


def _put(stack, root, value, line, where) -> None:
    if not stack:
        root.append(value)
        return
    top = stack[-1]
    container = top[0]
    if isinstance(container, list):
        container.append(value)
    elif top[1] is _NO_KEY:
        if isinstance(value, (dict, list)):
            raise ParamsFileError(where, line, 'a mapping or a list as a key: keys are plain '
                                  'names')
        key = str(value) if not isinstance(value, str) else value
        if key in container:
            raise ParamsFileError(where, line, f'{key!r} is given again (first at '
                                 f'line {top[2][key]}); ROS would silently keep the last: '
                                 'give each key once')
        top[1] = key
        top[2][key] = line
    else:
        container[top[1]] = value
        top[1] = _NO_KEY


def _short(text: str) -> str:
    return text if len(text) <= 60 else text[:57] + '...'


def read_yaml_file(path: str, what: str = 'YAML file', empty: bool = True,
                   max_bytes: int | None = None) -> Any:
    """Read any slide_sim YAML input by the params reader's rules; raise ParameterError.

    The one loader of YAML inputs that are not ROS params files (campaign specs, RIDES.yaml):
    the same numbers as the params files and the node (YAML 1.2 where it and rcl agree: no
    octal, no sexagesimal ``1:20``, ``1_0.0`` a string, ``8.0e1`` and ``1.0e6`` numbers, a
    leading zero refused), keys as names, no anchors or aliases (no alias bomb), no tags, a
    nesting of at most MAX_DEPTH, one document, at most ``max_bytes`` (default
    MAX_FILE_BYTES), UTF-8 text, a regular file (a FIFO does not block).  ``empty``: an empty
    value is None (else refused, as ROS does).  The ParameterError names ``what`` and
    ``path``, and the line for a fault in the text.
    """
    return _read_yaml(path, what, empty, MAX_FILE_BYTES if max_bytes is None else max_bytes)


def _read_yaml(path: str, what: str, empty: bool, max_bytes: int) -> Any:
    if not os.path.exists(path):
        raise ParameterError(what, path, 'an existing file (there is no such file or folder; '
                             f'relative paths are read from {os.getcwd()})')
    if os.path.isdir(path):
        raise ParameterError(what, path, 'a YAML file (this is a folder)')
    try:
        with open_regular(path) as stream:
            raw = stream.read(max_bytes + 1)
    except NotRegularFile as exc:
        raise ParameterError(what, path, f'a regular YAML file (this is {exc.kind})') from None
    except OSError as exc:
        raise ParameterError(what, path, f'a readable file ({exc.strerror})') from None
    if len(raw) > max_bytes:
        raise ParameterError(what, path, f'a {what} of at most {max_bytes} bytes')
    try:
        text = raw.decode('utf-8')
    except UnicodeDecodeError as exc:
        raise ParameterError(what, path, 'a UTF-8 YAML text file (byte '
                             f'{exc.start} is not UTF-8: a binary file?)') from None
    if '\0' in text:
        raise ParameterError(what, path, 'a UTF-8 YAML text file (it holds NUL bytes: a binary '
                             'file?)')
    try:
        return parse_params_text(text, f'{what} {path}', empty=empty)
    except ParamsFileError as exc:
        exc.value = path  # the file is what was given; the line is in the message
        raise


def read_params_yaml(path: str) -> Any:
    """Read a params file as rcl reads it; raise ParameterError naming the path and the fault.

    A missing file, a directory or another non-regular file (a FIFO would block), a file that
    is not UTF-8 text (a binary given by mistake) and one that is not YAML, or not YAML as
    ROS 2 reads it (:func:`parse_params_text`), are each refused with the reason, before
    anything else reads them: the headless loader here and, for the node,
    ``ros_params.check_params_files`` (rcl would otherwise raise an RCLError traceback from
    ``rclpy.init``, or take the last of two values given for one name).
    """
    return _read_yaml(path, 'params file', False, MAX_FILE_BYTES)


MAX_FILE_BYTES = 1 << 20  # a params file is a few kB; a larger one is a mistake


class NotRegularFile(OSError):
    """A path that names a FIFO, a socket, a device or a folder, not a regular file."""

    def __init__(self, path: str, kind: str):
        super().__init__(f'{path} is {kind}, not a regular file')
        self.kind = kind


def open_regular(path: str):
    """Open ``path`` for binary reading, refusing anything but a regular file.

    Opened non-blocking first, so that a FIFO without a writer cannot hang the caller, and
    checked with fstat on the open file (no window between the check and the open).  Raises
    :class:`NotRegularFile` (an OSError) naming what it is, or the OSError of the open.
    The one opener of every input slide_sim reads: params files, campaign specs, recordings.
    """
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        kind = ('a folder' if stat.S_ISDIR(mode) else 'a FIFO (named pipe)'
                if stat.S_ISFIFO(mode) else 'a socket' if stat.S_ISSOCK(mode)
                else 'a device' if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else 'not a file')
        raise NotRegularFile(path, kind)
    os.set_blocking(fd, True)
    return os.fdopen(fd, 'rb')


def int_for_double(name: str, value: Any) -> ParameterError:
    """Return the refusal of an integer given for a double, naming the value to write."""
    spec = SPEC_BY_NAME.get(name)
    allowed = spec.allowed() if spec is not None else 'a double'
    return ParameterError(name, value, f'{allowed} (write {float(value)!r}, not {value!r}: '
                          'ROS 2 reads an integer for a double parameter as a type error)')


def params_sections(doc: Any, where: str, node_name: str | None = None) -> list[tuple]:
    """Check the layout of a params file; return its ``(section, parameters)`` pairs.

    The document must map node names (or ``/**``) to a mapping that holds a non-empty
    ``ros__parameters:`` mapping.  ``node_name``: return only the sections that apply to it
    (``/**``, ``name``, ``/name``, in that order of precedence); None: every section.
    """
    if not isinstance(doc, Mapping) or not doc:
        raise ParamsFileError(where, None, f'it holds {_kind(doc)}; a params file is a '
                              'mapping of node names (or /**) to ros__parameters: sections')
    if node_name is None:
        return _all_sections(doc, where, '')
    out = []
    for key in [k for k in ('/**', node_name, '/' + node_name) if k in doc]:
        out.append((key, _parameters_of(doc[key], key, where)))
    return out


def _parameters_of(section: Any, key: str, where: str) -> Mapping:
    if not isinstance(section, Mapping) or 'ros__parameters' not in section:
        raise ParamsFileError(where, None, f'{key}: is {_kind(section)}; it must hold '
                              'ros__parameters:')
    values = section['ros__parameters']
    if not isinstance(values, Mapping) or not values:
        raise ParamsFileError(where, None, f'{key}: ros__parameters: is {_kind(values)}; it '
                              'must be a non-empty mapping of parameter names to values (ROS 2 '
                              'refuses an empty one)')
    return values


def _all_sections(doc: Mapping, where: str, prefix: str) -> list[tuple]:
    """Every node's section, through namespaces (``ns: {node: {ros__parameters: ...}}``)."""
    out = []
    for key, section in doc.items():
        name = f'{prefix}/{key}' if prefix else str(key)
        if (isinstance(section, Mapping) and section and 'ros__parameters' not in section
                and all(isinstance(v, Mapping) for v in section.values())):
            out.extend(_all_sections(section, where, name))
        else:
            out.append((name, _parameters_of(section, name, where)))
    return out


def _kind(value: Any) -> str:
    if value is None:
        return 'empty'
    if isinstance(value, Mapping):
        return 'a mapping' if value else 'an empty mapping'
    if isinstance(value, list):
        return f'a list {_short(repr(value))}'
    return f'the scalar {value!r}'


def load_params_file(path: str, node_name: str = NODE_NAME) -> dict[str, Any]:
    """Read the ``ros__parameters`` for ``node_name`` from a ROS 2 params file.

    Accepts the wildcard ``/**:`` (the shipped configs use it, so that they apply under any
    namespace and node name), ``zipline_sim:`` and ``/zipline_sim:`` sections (the files
    written before, merged in that order of precedence, like ROS), with dotted or nested
    parameter names.  Values are read as the node reads them (:func:`rcl_scalar`): an
    integer for a double parameter (``body.mass: 80``) is refused here as the node refuses it.
    """
    where = f'params file {path}'
    doc = read_params_yaml(path)
    sections = params_sections(doc, where, node_name)
    if not sections:
        raise ParamsFileError(where, None, f'no /**: (or {node_name}:) section with '
                              'ros__parameters:')
    found: dict[str, Any] = {}
    for _, values in sections:
        found.update(flatten(values))
    if node_name == NODE_NAME:
        for name, value in found.items():
            spec = SPEC_BY_NAME.get(name)
            if (spec is not None and spec.kind is float and isinstance(value, int)
                    and not isinstance(value, bool)):
                raise int_for_double(name, value)
    return found


def parse_assignment(text: str) -> tuple[str, Any]:
    """Parse ``name=value`` from the command line; the value is read as a params file value.

    ``1e-10`` and ``8.0e1`` are numbers, ``true`` a bool, ``max`` a string (:func:`rcl_scalar`);
    an integer is taken for a double here (``body.mass=80``), a convenience of the command
    line.  A value that is not YAML, or is empty, is refused with the reason.
    """
    name, sep, raw = text.partition('=')
    name = name.strip()
    if not sep or not name:
        raise ParameterError('--set', text, 'name=value, for example body.mass=80')
    if not raw.strip():
        raise ParameterError('--set', text, f"a value after the '=' ({name}='' for an empty "
                             'string)')
    return name, parse_params_text(raw, f'--set {name}')


def params_from_sources(files: Iterable[str] = (), assignments: Iterable[str] = ()) -> Params:
    """Build a Params from params files and ``name=value`` overrides, later ones winning."""
    values: dict[str, Any] = {}
    for path in files:
        values.update(load_params_file(path))
    for text in assignments:
        name, value = parse_assignment(text)
        values[name] = value
    return Params(values)
