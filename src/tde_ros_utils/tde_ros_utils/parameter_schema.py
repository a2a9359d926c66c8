"""
A node's parameters from one declarative schema in generate_parameter_library's YAML format.

ROS-free (stdlib and yaml): :mod:`.ros_parameters` turns a :class:`ParameterSpec` into an
rclpy descriptor and declares it. A schema file holds one top-level key (the node) and, below
it, nested groups whose leaves have a ``type``; the dotted path is the parameter name::

    node_name:
      kp:
        type: double_array            # bool, int, double, string and their *_array
        default_value: [100.0, 100.0]
        description: KP per joint.
        read_only: false
        additional_constraints: free text shown with the validators' text
        validation:
          gt_eq<>: [0.0]
          tde_ros_utils::same_size_as: [joints]

Validators are generate_parameter_library's (``gt<>``, ``bounds<>``, ``one_of<>``,
``fixed_size<>``, ``element_bounds<>`` ...). Differences: the scalar comparisons apply to each
element of an array, doubles must be finite, custom validators are Python callables in
:data:`CUSTOM` that see every parameter value, ``dynamic_typing: true`` is passed to the
descriptor, and ``__map_<string_array>`` may hold a parameter itself (``fis.input.<SET>``).

``python -m tde_ros_utils.parameter_schema --readme README.md [--check]`` rewrites (or
checks) the tables between ``<!-- parameters: PACKAGE:FILE begin -->`` and ``... end -->``.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import functools
import importlib.resources
import math
import numbers
import re
import sys
from typing import Any, Callable, Iterable, Mapping

import yaml

__all__ = ['CUSTOM', 'ParameterSpec', 'Schema', 'load_schema', 'parse_schema', 'update_readme']

_PHRASE = {'bool': 'true or false', 'int': 'an integer', 'double': 'a number',
           'string': 'a string'}
_ARRAY = ('bool_array', 'int_array', 'double_array', 'string_array')


def _is_type(kind: str, value: Any) -> bool:
    if kind == 'bool':
        return isinstance(value, bool)
    if kind == 'string':
        return isinstance(value, str)
    if isinstance(value, bool):
        return False
    # An integer is a valid double (YAML ``1`` for ``1.0``), as the nodes convert it.
    return isinstance(value, numbers.Integral if kind == 'int' else numbers.Real)


def _fmt(x: Any) -> str:
    return f'{x:g}' if isinstance(x, float) else str(x)


def _show(value: Any) -> str:
    """Return ``value`` as a reason shows it: lists as lists, strings quoted."""
    if isinstance(value, (str, bool, numbers.Number)):
        return repr(value)
    return repr(list(value))


def _compare(op: Callable[[Any, Any], bool], sign: str):
    return (lambda v, x: None if op(v, x) else f'{sign} {_fmt(x)}',
            lambda x: f'{sign} {_fmt(x)}')


# Checks of one number: name -> (check(value, *args) -> failed constraint or None, text).
_ELEMENT = {
    'gt': _compare(lambda v, x: v > x, '>'),
    'gt_eq': _compare(lambda v, x: v >= x, '>='),
    'lt': _compare(lambda v, x: v < x, '<'),
    'lt_eq': _compare(lambda v, x: v <= x, '<='),
    'bounds': (lambda v, lo, hi: None if lo <= v <= hi else f'in [{_fmt(lo)}, {_fmt(hi)}]',
               lambda lo, hi: f'in [{_fmt(lo)}, {_fmt(hi)}]'),
}
_ELEMENT['element_bounds'] = _ELEMENT['bounds']
_ELEMENT['lower_element_bounds'] = _ELEMENT['gt_eq']
_ELEMENT['upper_element_bounds'] = _ELEMENT['lt_eq']


def _one_of(name: str, value: Any, choices: list, what: str = '') -> str | None:
    if value in choices:
        return None
    return (f'{name} = {_show(value)}: unknown {what or name.rsplit(".", 1)[-1]}; choose one '
            f'of {", ".join(map(str, choices))}')


def _size(test: Callable[[int, int], bool], what: str):
    return (lambda name, value, n: None if test(len(value), n) else
            f'{name}: expected {what}{n} values, got {len(value)}',
            lambda n: f'{what}{n} values')


# Checks of a whole value: name -> (check(name, value, *args) -> reason or None, text).
_WHOLE: dict[str, tuple[Callable[..., str | None], Callable[..., str]]] = {
    'one_of': (_one_of, lambda choices: f'one of {", ".join(map(str, choices))}'),
    'subset_of': (lambda name, value, choices: next(
        (_one_of(f'{name}[{i}]', v, choices, 'value') for i, v in enumerate(value)
         if v not in choices), None),
        lambda choices: f'each one of {", ".join(map(str, choices))}'),
    'fixed_size': _size(int.__eq__, ''),
    'size_gt': _size(int.__gt__, 'more than '),
    'size_lt': _size(int.__lt__, 'fewer than '),
    'not_empty': (lambda name, value: None if len(value) else f'{name}: must not be empty',
                  lambda: 'not empty'),
    'unique': (lambda name, value: None if len(set(value)) == len(value) else
               f'{name}: entries must be unique, got {_show(value)}', lambda: 'unique'),
}


def _same_size_as(name: str, value: Any, values: Mapping[str, Any], other: str) -> str | None:
    n = len(values[other])
    return None if len(value) == n else \
        f'{name}: expected {n} values (one per entry of {other}), got {len(value)}'


#: Custom validators: name -> (check(name, value, all values, *args), text(*args)).
CUSTOM: dict[str, tuple[Callable[..., str | None], Callable[..., str]]] = {
    'tde_ros_utils::same_size_as': (_same_size_as, lambda other: f'one per entry of {other}'),
}


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter of a schema; ``map_key``: the string_array naming a mapped one's copies."""

    name: str
    type: str
    default: Any
    description: str
    read_only: bool
    dynamic_typing: bool
    validation: tuple[tuple[str, tuple], ...]
    additional_constraints: str = ''
    map_key: str = ''

    @property
    def is_array(self) -> bool:
        """Return whether the parameter holds a list."""
        return self.type in _ARRAY

    def _texts(self) -> list[str]:
        out = []
        for rule, args in self.validation:
            key = rule.removesuffix('<>')
            if key in _ELEMENT:
                text = _ELEMENT[key][1](*args)
                out.append(f'each {text}' if self.is_array else text)
            else:
                out.append((_WHOLE.get(key) or CUSTOM[rule])[1](*args))
        return out

    @property
    def constraints(self) -> str:
        """Return the validators' text and the free-text constraints, for humans."""
        parts = self._texts() + ([self.additional_constraints]
                                 if self.additional_constraints else [])
        return '; '.join(parts) or ('true or false' if self.type == 'bool' else '')

    def reason(self, value: Any, values: Mapping[str, Any], name: str = '') -> str | None:
        """Return why ``value`` is refused (naming the parameter), None if it is valid."""
        name = name or self.name
        # What one number must be, added to a type or finiteness failure of one.
        rules = ', '.join(_ELEMENT[r.removesuffix('<>')][1](*a) for r, a in self.validation
                          if r.removesuffix('<>') in _ELEMENT)
        element = self.type.removesuffix('_array')
        if self.is_array:
            if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
                return f'{name} = {_show(value)}: expected a list of {element}s'
            items = [(f'{name}[{i}]', v) for i, v in enumerate(value)]
        else:
            items = [(name, value)]
        for label, v in items:
            if not _is_type(element, v):
                suffix = f' ({rules})' if rules and element != 'string' else ''
                return f'{label} = {_show(v)}: expected {_PHRASE[element]}{suffix}'
            if element == 'double' and not math.isfinite(v):
                return f'{label} = {v}: must be finite' + (f', {rules}' if rules else '')
        for rule, args in self.validation:
            key = rule.removesuffix('<>')
            if key in _ELEMENT:
                for label, v in items:
                    failed = _ELEMENT[key][0](v, *args)
                    if failed:
                        return f'{label} = {_show(v)}: must be {failed}'
                continue
            why = (_WHOLE[key][0](name, value, *args) if key in _WHOLE else
                   CUSTOM[rule][0](name, value, values, *args))
            if why:
                return why
        return None


class Schema:
    """The parameters of one node: fixed ones by name, mapped ones by their prefix."""

    def __init__(self, node: str, specs: Iterable[ParameterSpec]):
        self.node = node
        specs = list(specs)
        self.parameters = {s.name: s for s in specs if not s.map_key}
        self.mapped = {s.name: s for s in specs if s.map_key}   # name: the prefix
        # name -> the names whose custom validators read it (same_size_as: joints ...).
        self._readers: dict[str, set[str]] = {}
        for spec in specs:
            for rule, args in spec.validation:
                if rule in CUSTOM and args:
                    self._readers.setdefault(str(args[0]), set()).add(spec.name)
        self._defaults = self.defaults()

    def __contains__(self, name: str) -> bool:
        return self.spec(name) is not None

    def spec(self, name: str) -> ParameterSpec | None:
        """Return the spec of ``name`` (a mapped one for ``PREFIX.KEY``), None if unknown."""
        if name in self.parameters:
            return self.parameters[name]
        prefix, _, key = name.rpartition('.')
        return self.mapped.get(prefix) if key else None

    def defaults(self) -> dict[str, Any]:
        """Return ``{name: default}`` of the fixed parameters."""
        return {name: spec.default for name, spec in self.parameters.items()}

    def reason(self, values: Mapping[str, Any], *, strict: bool = True) -> str | None:
        """
        Return why ``values`` are refused, None if each is valid (the first failure).

        Cross-parameter validators read missing names' defaults. ``strict``: an unknown name
        is a failure; otherwise it is not checked (a node's own ``use_sim_time``).
        """
        return self._reason(values, values, strict)

    def reason_changed(self, values: Mapping[str, Any], changed: Iterable[str], *,
                       strict: bool = True) -> str | None:
        """
        Return why ``values`` are refused, given that only the names ``changed`` differ.

        For a change to values that were valid: the changed names are checked, and so is
        every name whose validator reads one of them (a per-joint list when ``joints``
        changes); the others cannot have become invalid. The same answer as
        :meth:`reason` then, at the cost of the names checked (a live change of one
        parameter checks one instead of the node's ~70).
        """
        names = set(changed)
        for name in list(names):
            names |= self._readers.get(name, set())
        return self._reason({n: values[n] for n in names if n in values}, values, strict)

    def _reason(self, check: Mapping[str, Any], values: Mapping[str, Any],
                strict: bool) -> str | None:
        """Return why a name of ``check`` is refused, in the context of ``values``."""
        merged = {**self._defaults, **values}
        for name, value in check.items():
            spec = self.spec(name)
            if spec is None:
                if strict:
                    return f'unknown parameter {name!r} of {self.node}'
                continue
            why = spec.reason(value, merged, name)
            if why:
                return why
        return None

    def validate(self, values: Mapping[str, Any], *, strict: bool = True) -> None:
        """Raise ValueError with :meth:`reason` unless ``values`` are valid."""
        why = self.reason(values, strict=strict)
        if why:
            raise ValueError(why)

    def markdown(self) -> str:
        """Return the parameters as a Markdown table, in the schema's order."""
        rows = ['| parameter | type | default | read-only | constraints | description |',
                '|---|---|---|---|---|---|']
        for spec in [*self.parameters.values(), *self.mapped.values()]:
            name = f'{spec.name}.<{spec.map_key}[i]>' if spec.map_key else spec.name
            default = '' if spec.map_key else f'`{_flow(spec.default)}`'
            cells = [f'`{name}`', spec.type, default, 'yes' if spec.read_only else '',
                     spec.constraints, spec.description]
            rows.append('| ' + ' | '.join(c.replace('|', '\\|') for c in cells) + ' |')
        return '\n'.join(rows) + '\n'


def _flow(value: Any) -> str:
    """Return ``value`` in YAML flow style, as a params file would write it."""
    return yaml.safe_dump(value, default_flow_style=True, width=10**6).strip() \
        .removesuffix('...').strip()


def _specs(tree: Mapping[str, Any], prefix: str = '') -> Iterable[ParameterSpec]:
    for key, entry in tree.items():
        if key.startswith('__map_'):
            # Without a leaf type the mapped entries are groups; here one is a parameter.
            yield _spec(prefix.rstrip('.'), entry, key.removeprefix('__map_'))
        elif 'type' in entry:
            yield _spec(prefix + key, entry)
        else:
            yield from _specs(entry, f'{prefix}{key}.')


def _float(x: Any) -> Any:
    return float(x) if isinstance(x, int) and not isinstance(x, bool) else x


def _spec(name: str, entry: Mapping[str, Any], map_key: str = '') -> ParameterSpec:
    unknown = set(entry) - {'type', 'default_value', 'description', 'read_only', 'validation',
                            'additional_constraints', 'dynamic_typing'}
    if unknown or entry['type'] not in (*_PHRASE, *_ARRAY):
        raise ValueError(f'schema entry {name}: bad type or keys {sorted(unknown)}')
    validation = []
    for rule, args in (entry.get('validation') or {}).items():
        builtin = rule.endswith('<>') and rule[:-2] in (*_ELEMENT, *_WHOLE)
        if not builtin and rule not in CUSTOM:
            raise ValueError(f'schema entry {name}: unknown validator {rule}')
        validation.append((rule, tuple(args or ())))
    default = entry.get('default_value')
    if entry['type'].startswith('double') and default is not None:
        # YAML writes 0 for 0.0: declared as an int, the parameter would refuse 0.5.
        default = ([_float(x) for x in default] if entry['type'] == 'double_array' else
                   _float(default))
    return ParameterSpec(name, entry['type'], default,
                         ' '.join(str(entry.get('description', '')).split()),
                         bool(entry.get('read_only', False)),
                         bool(entry.get('dynamic_typing', False)), tuple(validation),
                         ' '.join(str(entry.get('additional_constraints', '')).split()),
                         map_key)


def parse_schema(text: str, where: str = 'schema') -> Schema:
    """Return the schema of a YAML text; ValueError if an entry or a default is invalid."""
    (node, tree), = yaml.safe_load(text).items()
    schema = Schema(node, _specs(tree))
    for spec in schema.parameters.values():   # a default names the others' defaults
        why = spec.reason(spec.default, schema.defaults())
        if why:
            raise ValueError(f'{where}: default of {why}')
    return schema


@functools.lru_cache(maxsize=None)
def load_schema(package: str, resource: str) -> Schema:
    """Load the schema ``resource`` shipped in the Python package ``package`` (once)."""
    text = importlib.resources.files(package).joinpath(resource).read_text()
    return parse_schema(text, f'{package}/{resource}')


_MARKER = re.compile(r'(<!-- parameters: (\S+):(\S+) begin -->\n).*?'
                     r'(<!-- parameters: \2:\3 end -->)', re.S)


def update_readme(text: str) -> str:
    """Return ``text`` with every marked parameter table rendered from its schema."""
    return _MARKER.sub(lambda m: m[1] + '\n' + load_schema(m[2], m[3]).markdown() + '\n' +
                       m[4], text)


def main(argv: list[str] | None = None) -> int:
    """Rewrite, or with ``--check`` verify, the parameter tables of a Markdown file."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument('--readme', required=True, help='the Markdown file')
    parser.add_argument('--check', action='store_true', help='exit 1 if it is out of date')
    args = parser.parse_args(argv)
    with open(args.readme) as f:
        text = f.read()
    new = update_readme(text)
    if args.check:
        if new != text:
            print(f'{args.readme}: parameter tables differ from the schemas; run '
                  'make parameter-docs', file=sys.stderr)
        return int(new != text)
    with open(args.readme, 'w') as f:
        f.write(new)
    return 0


if __name__ == '__main__':
    sys.exit(main())
