"""
The FIS as flat ROS parameters (``fis.*``), and the node's handling of them.

ROS parameters are flat and unordered, so the order of the sets is a parameter of its
own::

    fis.input_sets   [NB, NM, ...]          fis.output_sets   [NB, NM, ...]
    fis.input.NB     [-1.5, -1.0, -0.6, -0.3]   (3 floats: triangle, 4: trapezoid)
    fis.output.NB    [...]
    fis.rules        ['Zero:Zero', 'NB:NB', ...]   (input set:output set, in order)
    fis.input_range  [-1.0, 1.0]            fis.output_range  [-1.0, 1.0]
    fis.input_scale  1.0                    fis.defuzzifier   centroid
    fis.allow_unstable  false
    fis.file         ''                     (a MATLAB .fis file to load into the above)

:func:`to_parameters` and :func:`from_parameters` map a
:class:`~tde_fuzzy_controller.fuzzy.config.FisConfig` to and from these; their errors name
the parameter (:func:`parameter_name` turns the path of a
:class:`~tde_fuzzy_controller.fuzzy.errors.FisError` into it). :func:`declare_fis_parameters`,
:func:`file_values` and :func:`mirror_fis_file` are the controller node's part: declaring
the parameters, loading ``fis.file``, showing the loaded values. Only those need rclpy,
and they import it when called, so that the mapping stays importable without ROS
(:mod:`.parameters`, offline tools).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from tde_fuzzy_controller.fuzzy.config import (check_structure, FisConfig, is_set_name,
                                               SET_NAME)
from tde_fuzzy_controller.fuzzy.errors import FisError, PathItem
from tde_fuzzy_controller.fuzzy.membership import is_real
from tde_fuzzy_controller.fuzzy.matlab import read_fis
from tde_ros_utils.parameter_schema import load_schema

__all__ = ['FIS_FILE', 'PREFIX', 'SCHEMA', 'declare_fis_parameters', 'file_values',
           'fis_parameters', 'from_parameters', 'mirror_fis_file', 'parameter_message',
           'parameter_name', 'to_parameters']

#: Namespace of the FIS parameters.
PREFIX = 'fis.'

#: The parameter naming a MATLAB .fis file to load into the fis.* parameters.
FIS_FILE = 'fis.file'

#: The controller's parameter schema: the descriptions of the fis.* parameters.
SCHEMA = load_schema('tde_fuzzy_controller.ros', 'controller_parameters.yaml')


def parameter_name(path: Sequence[PathItem]) -> str:
    """
    Return the ROS parameter of a FisConfig field path.

    ``('input', 'Zero')`` -> ``fis.input.Zero``; ``('rules', 3)`` -> ``fis.rules[3]``;
    ``('input_range',)`` -> ``fis.input_range``; ``()`` (the FIS as a whole) -> ``fis``.
    """
    name = PREFIX.rstrip('.')
    for item in path:
        name += f'[{item}]' if isinstance(item, int) else f'.{item}'
    return name


def parameter_message(error: FisError) -> str:
    """Return the message of ``error`` naming the ROS parameter: ``fis.input.Zero: ...``."""
    return error.describe(parameter_name(error.path))


def fis_parameters(config: FisConfig) -> dict[str, tuple[Any, str, bool]]:
    """Return ``name -> (value, description, read_only)`` of the FIS parameters."""
    out = {}
    for name, value in to_parameters(config).items():
        spec = SCHEMA.spec(name)
        out[name] = (value, spec.description, spec.read_only)
    return out


def to_parameters(config: FisConfig) -> dict[str, Any]:
    """
    Return the flat ROS parameters of ``config`` (names in the module docstring).

    Values are ROS types: lists of float, lists of str, float, str, bool. Raises
    :class:`~tde_fuzzy_controller.fuzzy.errors.FisError` if the config's structure is
    invalid.
    """
    check_structure(config)
    params = {
        'fis.input_sets': [name for name, _ in config.input_sets],
        'fis.output_sets': [name for name, _ in config.output_sets],
    }
    for name, points in config.input_sets:
        params[f'fis.input.{name}'] = [float(v) for v in points]
    for name, points in config.output_sets:
        params[f'fis.output.{name}'] = [float(v) for v in points]
    params['fis.rules'] = [f'{a}:{b}' for a, b in config.rules]
    params['fis.input_range'] = [float(v) for v in config.input_range]
    params['fis.output_range'] = [float(v) for v in config.output_range]
    params['fis.input_scale'] = float(config.input_scale)
    params['fis.defuzzifier'] = config.defuzzifier
    params['fis.allow_unstable'] = config.allow_unstable
    return params


def _is_number(v) -> bool:
    return is_real(v)


def _sequence(name: str, value) -> list:
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, '__iter__'):
        raise ValueError(f'{name}: expected a list, got {value!r}')
    return list(value)


def _floats(name: str, value, lengths: tuple) -> tuple:
    items = _sequence(name, value)
    for v in items:
        if not _is_number(v):
            raise ValueError(f'{name}: {v!r} is not a number')
    if len(items) not in lengths:
        want = ' or '.join(str(n) for n in lengths)
        raise ValueError(f'{name}: expected {want} numbers, got {len(items)}')
    return tuple(float(v) for v in items)


def _strings(name: str, value) -> list:
    items = _sequence(name, value)
    for v in items:
        if not isinstance(v, str):
            raise ValueError(f'{name}: {v!r} is not a string')
    return items


def _sets(kind: str, values: Mapping, paper: tuple) -> tuple:
    list_name = f'fis.{kind}_sets'
    defaults = dict(paper)
    names = (_strings(list_name, values[list_name]) if list_name in values
             else list(defaults))
    prefix = f'fis.{kind}.'
    for key in values:
        if key.startswith(prefix) and key[len(prefix):] not in names:
            raise ValueError(f'{key}: set {key[len(prefix):]!r} is not listed in {list_name} '
                             f'{names}')
    sets = []
    for name in names:
        key = prefix + name
        if not is_set_name(name):
            raise ValueError(f'{list_name}: set name {name!r} must match {SET_NAME}')
        if key in values:
            sets.append((name, _floats(key, values[key], (3, 4))))
        elif name in defaults:
            sets.append((name, defaults[name]))
        else:
            raise ValueError(f'{key}: missing (set {name!r} is listed in {list_name} and is '
                             'not one of the paper\'s)')
    return tuple(sets)


def from_parameters(values: Mapping[str, Any]) -> FisConfig:
    """
    Return the FisConfig of flat ROS parameters; missing ``fis.*`` ones take the paper's.

    Names that do not start with ``fis.`` are ignored; an unknown ``fis.*`` name, a wrong
    type or length, or a structurally invalid result raise ValueError naming the
    parameter. Arrays may be lists, tuples or ``array.array`` (what rclpy returns). The
    stability condition is checked when the config is built
    (:class:`~tde_fuzzy_controller.fuzzy.mamdani.MamdaniFis`).
    """
    known = {'fis.input_sets', 'fis.output_sets', 'fis.rules', 'fis.input_range',
             'fis.output_range', 'fis.input_scale', 'fis.defuzzifier', 'fis.allow_unstable'}
    for key in values:
        if key.startswith(PREFIX) and key not in known and not (
                key.startswith('fis.input.') or key.startswith('fis.output.')):
            raise ValueError(f'{key}: unknown parameter')
    paper = FisConfig.paper()
    input_sets = _sets('input', values, paper.input_sets)
    output_sets = _sets('output', values, paper.output_sets)
    rules = paper.rules
    if 'fis.rules' in values:
        rules = []
        for k, text in enumerate(_strings('fis.rules', values['fis.rules'])):
            parts = text.split(':')
            if len(parts) != 2 or not all(p.strip() for p in parts):
                raise ValueError(f'fis.rules[{k}]: expected \'INPUT_SET:OUTPUT_SET\', '
                                 f'got {text!r}')
            rules.append((parts[0].strip(), parts[1].strip()))
        rules = tuple(rules)
    changes = {}
    for key in ('input_range', 'output_range'):
        if PREFIX + key in values:
            changes[key] = _floats(PREFIX + key, values[PREFIX + key], (2,))
    if 'fis.input_scale' in values:
        scale = values['fis.input_scale']
        if not _is_number(scale):
            raise ValueError(f'fis.input_scale: expected a number, got {scale!r}')
        changes['input_scale'] = float(scale)
    if 'fis.defuzzifier' in values:
        name = values['fis.defuzzifier']
        if not isinstance(name, str):
            raise ValueError(f'fis.defuzzifier: expected a string, got {name!r}')
        changes['defuzzifier'] = name
    if 'fis.allow_unstable' in values:
        flag = values['fis.allow_unstable']
        if not isinstance(flag, bool):
            raise ValueError(f'fis.allow_unstable: expected true or false, got {flag!r}')
        changes['allow_unstable'] = flag
    config = FisConfig(input_sets=input_sets, output_sets=output_sets, rules=rules,
                       **changes)
    try:
        check_structure(config)
    except FisError as error:
        raise ValueError(parameter_message(error)) from None
    return config


def declare_fis_parameters(node) -> None:
    """
    Declare the ``fis.*`` parameters of ``node``: the paper's FIS, or the file ``fis.file``.

    A file given at start-up defines the FIS, set names included, and wins over any
    ``fis.*`` value of the params YAML (logged). Raises what :func:`read_fis` raises for a
    bad file.
    """
    from rclpy.parameter import Parameter
    from tde_ros_utils.ros_parameters import descriptor

    path = node.declare_parameter(FIS_FILE, '', descriptor(SCHEMA.spec(FIS_FILE))).value
    fis = read_fis(path) if path else FisConfig.paper()
    given = fis_parameters(fis)
    paper_sets = fis_parameters(FisConfig.paper())
    for kind in ('input', 'output'):
        list_name = f'fis.{kind}_sets'
        names = node.declare_parameter(list_name, given[list_name][0],
                                       descriptor(SCHEMA.spec(list_name)),
                                       ignore_override=bool(path)).value
        for set_name in names:
            name = f'fis.{kind}.{set_name}'
            known = given.get(name) or paper_sets.get(name)
            # A set the YAML lists but neither the file nor the paper has: no default.
            default = known[0] if known else Parameter.Type.DOUBLE_ARRAY
            node.declare_parameter(name, default, descriptor(SCHEMA.spec(name)),
                                   ignore_override=bool(path))
    for name, (value, _, _) in given.items():
        if not node.has_parameter(name):
            node.declare_parameter(name, value, descriptor(SCHEMA.spec(name)),
                                   ignore_override=bool(path))
    if path:
        node.get_logger().info(f'FIS loaded from {path} (fis.* values of the YAML ignored)')


def file_values(path: str, current: Mapping[str, Any]) -> dict[str, Any]:
    """
    Return the fis.* values of a .fis file whose sets match the running FIS.

    ``current`` holds the running parameter values. Raises ValueError if the file's set
    names differ (they are fixed at start-up), or what :func:`read_fis` raises.
    """
    from_file = {name: v[0] for name, v in fis_parameters(read_fis(path)).items()}
    for list_name in ('fis.input_sets', 'fis.output_sets'):
        if list(from_file[list_name]) != list(current[list_name]):
            raise ValueError(
                f'{FIS_FILE}: {path} has {list_name} {list(from_file[list_name])}, the '
                f'running FIS {list(current[list_name])}; set names are fixed at '
                'start-up (restart the node with fis.file to change them)')
    return from_file


def mirror_fis_file(node, values: Mapping[str, Any]) -> None:
    """
    Show a loaded file's values in the fis.* parameters of ``node``, once this call returns.

    Called from the parameter callback, which cannot set parameters itself: a one-shot
    timer of ``node`` sets them right after (the set lists stay: read-only and equal).
    """
    from rclpy.parameter import Parameter

    changed = [Parameter(name, value=values[name]) for name in values
               if name.startswith(PREFIX) and name != FIS_FILE and
               not name.endswith('_sets')]

    def mirror():
        timer.cancel()
        node.destroy_timer(timer)
        node.set_parameters(changed)
    timer = node.create_timer(0.001, mirror)
