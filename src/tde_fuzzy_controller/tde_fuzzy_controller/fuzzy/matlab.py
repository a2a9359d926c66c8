"""
:class:`~.config.FisConfig` to and from MATLAB ``.fis`` text.

**.fis files** (MATLAB Fuzzy Logic Toolbox, text format, Version=2.0) in the one form the
controller implements: Type='mamdani', one input, one output, 'trimf'/'trapmf' sets, rules
"input, output (1) : 1", AndMethod='min', OrMethod='max', ImpMethod='min', AggMethod='max',
DefuzzMethod='centroid'. Anything else is rejected with a :class:`~.errors.FisFileError`
naming the line.

*Defuzzifier mapping.* MATLAB has one 'centroid', and what evalfis computes for it is the
discrete centroid on 101 output samples: our 'centroid_101'. The exact centroid has no
MATLAB name. So :func:`write_fis` always writes DefuzzMethod='centroid' (the file stays a
valid MATLAB FIS that MATLAB evaluates its usual way) and records our choice, with the two
other fields MATLAB has no place for, in comment lines, which MATLAB's readfis skips::

    % tde_fuzzy_controller.defuzzifier=centroid
    % tde_fuzzy_controller.input_scale=1
    % tde_fuzzy_controller.allow_unstable=false

:func:`read_fis` uses those lines when present; a file without them (one made in MATLAB)
reads as 'centroid_101', input_scale 1, allow_unstable False -- so it gives the surface its
author saw in MATLAB. Write then read returns the same config for both defuzzifiers.
"""

from __future__ import annotations

import math
import os
import re
from typing import Any, Optional, Union

from tde_fuzzy_controller.fuzzy.config import (check_structure, DEFUZZIFIERS, FisConfig,
                                               is_set_name, SET_NAME)
from tde_fuzzy_controller.fuzzy.errors import FisError, FisFileError, PathItem
from tde_fuzzy_controller.fuzzy.membership import points_error

__all__ = ['read_fis', 'write_fis']

_MARK = 'tde_fuzzy_controller.'
_MF_TYPES = {'trimf': 3, 'trapmf': 4}
_SYSTEM_FIXED = {
    'Type': 'mamdani', 'AndMethod': 'min', 'OrMethod': 'max', 'ImpMethod': 'min',
    'AggMethod': 'max', 'DefuzzMethod': 'centroid',
}
_SYSTEM_KEYS = {'Name', 'Version', 'NumInputs', 'NumOutputs', 'NumRules', *_SYSTEM_FIXED}
_SECTIONS = ('System', 'Input1', 'Output1', 'Rules')


# --------------------------------------------------------------------------------------
# .fis writing
# --------------------------------------------------------------------------------------

def _num(v: float) -> str:
    """Format a float so that float() reads back the same value ('1', '-0.65', '1e-05')."""
    text = repr(float(v))
    return text[:-2] if text.endswith('.0') else text


def _variable(section: str, name: str, universe, sets) -> list[str]:
    lines = [f'[{section}]', f"Name='{name}'",
             f'Range=[{_num(universe[0])} {_num(universe[1])}]', f'NumMFs={len(sets)}']
    for k, (set_name, points) in enumerate(sets, start=1):
        kind = 'trimf' if len(points) == 3 else 'trapmf'
        values = ' '.join(_num(v) for v in points)
        lines.append(f"MF{k}='{set_name}':'{kind}',[{values}]")
    return lines + ['']


def write_fis(config: FisConfig, path: Union[str, os.PathLike, None] = None) -> str:
    """
    Return ``config`` as MATLAB .fis text, and write it to ``path`` if given.

    The config is validated first (:class:`~.errors.FisError`). DefuzzMethod is always
    'centroid'; the defuzzifier, input_scale and allow_unstable go into
    ``% tde_fuzzy_controller.*`` comment lines (see the module docstring). Numbers are
    written so that they read back exactly.
    """
    config.validate()
    in_index = {name: k for k, (name, _) in enumerate(config.input_sets, start=1)}
    out_index = {name: k for k, (name, _) in enumerate(config.output_sets, start=1)}
    lines = [
        '% Mamdani FIS of the TDE-Fuzzy compensator (tde_fuzzy_controller).',
        "% MATLAB's readfis skips these comments; they keep what MATLAB has no field for.",
        '% Without them read_fis takes DefuzzMethod=\'centroid\' as MATLAB computes it,',
        '% on 101 samples (centroid_101).',
        f'% {_MARK}defuzzifier={config.defuzzifier}',
        f'% {_MARK}input_scale={_num(config.input_scale)}',
        f'% {_MARK}allow_unstable={"true" if config.allow_unstable else "false"}',
        '[System]', "Name='tde_fuzzy'", "Type='mamdani'", 'Version=2.0', 'NumInputs=1',
        'NumOutputs=1', f'NumRules={len(config.rules)}', "AndMethod='min'", "OrMethod='max'",
        "ImpMethod='min'", "AggMethod='max'", "DefuzzMethod='centroid'", '',
    ]
    lines += _variable('Input1', 's', config.input_range, config.input_sets)
    lines += _variable('Output1', 'fuzzy', config.output_range, config.output_sets)
    lines.append('[Rules]')
    lines += [f'{in_index[a]}, {out_index[b]} (1) : 1' for a, b in config.rules]
    text = '\n'.join(lines) + '\n'
    if path is not None:
        with open(path, 'w', encoding='utf-8') as f:
            f.write(text)
    return text


# --------------------------------------------------------------------------------------
# .fis reading
# --------------------------------------------------------------------------------------

class _Reader:
    """Line-by-line parser of one .fis text; every error names the line."""

    _SECTION = re.compile(r'\[(\w+)\]\Z')
    _KEY = re.compile(r'(\w+)\s*=\s*(.*?)\Z')
    _MF_KEY = re.compile(r'MF(\d+)\Z')
    _MF = re.compile(r"'([^']*)'\s*:\s*'([^']*)'\s*,\s*\[([^\]]*)\]\Z")
    _RULE = re.compile(r'([-+\d\s,]+)\(([^)]*)\)\s*:\s*(\S+)\Z')
    _MARKER = re.compile(r'%\s*' + re.escape(_MARK) + r'(\w+)\s*=\s*(.*?)\Z')

    def __init__(self, text: str, label: str):
        self.label = label
        self.where = {}        # (section, key) -> line number
        self.values = {s: {} for s in _SECTIONS}
        self.rules = []        # (line, text)
        self.markers = {}      # key -> (line, value)
        self.field_lines = {}  # config field path -> the line that defines it
        section = None
        for n, raw in enumerate(text.splitlines(), start=1):
            line = raw.strip()
            if not line:
                continue
            if line.startswith('%'):
                self._marker(n, line)
                continue
            header = self._SECTION.match(line)
            if header:
                section = self._section(n, header.group(1))
                continue
            if section is None:
                self.fail(n, f'{line!r} before the first [System] section')
            if section == 'Rules':
                self.rules.append((n, line))
                continue
            m = self._KEY.match(line)
            if not m:
                self.fail(n, f'expected Key=value in [{section}], got {line!r}')
            key, value = m.groups()
            if section == 'System' and key not in _SYSTEM_KEYS:
                self.fail(n, f'unknown key {key!r} in [System]')
            if section != 'System' and key not in ('Name', 'Range', 'NumMFs') \
                    and not self._MF_KEY.match(key):
                self.fail(n, f'unknown key {key!r} in [{section}]')
            if key in self.values[section]:
                self.fail(n, f'{key} appears twice in [{section}] (first on line '
                             f'{self.where[section, key]})')
            self.values[section][key] = value
            self.where[section, key] = n
        for s in _SECTIONS:
            if (s, None) not in self.where:
                self.fail(None, f'no [{s}] section')

    def fail(self, line: Optional[int], message: str):
        raise FisFileError(self.label, line, (), message)

    def line_for(self, path: tuple[PathItem, ...]) -> Optional[int]:
        """Return the line that defines the config field ``path``, or the nearest one."""
        while path:
            if path in self.field_lines:
                return self.field_lines[path]
            path = path[:-1]
        return None

    def _marker(self, n: int, line: str) -> None:
        m = self._MARKER.match(line)
        if m is None:
            if re.match(r'%\s*' + re.escape(_MARK), line):
                self.fail(n, f'malformed {_MARK}* comment {line!r}; expected '
                             f'% {_MARK}key=value')
            return                                          # an ordinary comment
        key, value = m.groups()
        if key not in ('defuzzifier', 'input_scale', 'allow_unstable'):
            self.fail(n, f'unknown {_MARK}{key}; expected defuzzifier, input_scale or '
                         'allow_unstable')
        if key in self.markers:
            self.fail(n, f'{_MARK}{key} appears twice')
        self.markers[key] = (n, value)
        self.field_lines[(key,)] = n

    def _section(self, n: int, name: str) -> str:
        if re.fullmatch(r'(Input|Output)\d+', name) and name not in _SECTIONS:
            kind = 'input' if name.startswith('Input') else 'output'
            self.fail(n, f'[{name}]: only one {kind} can be represented (the compensator '
                         f'is single-input single-output)')
        if name not in _SECTIONS:
            self.fail(n, f'unknown section [{name}]')
        if (name, None) in self.where:
            self.fail(n, f'[{name}] appears twice')
        self.where[name, None] = n
        return name

    def line_of(self, section: str, key=None):
        return self.where.get((section, key), self.where.get((section, None)))

    def get(self, section: str, key: str, required: bool = True):
        if key not in self.values[section]:
            if required:
                self.fail(self.line_of(section), f'[{section}] has no {key}=')
            return None
        return self.values[section][key]

    def string(self, section: str, key: str, required: bool = True):
        value = self.get(section, key, required)
        if value is None:
            return None
        if not (len(value) >= 2 and value[0] == value[-1] == "'"):
            self.fail(self.line_of(section, key), f"{key}={value}: expected a quoted 'text'")
        return value[1:-1]

    def integer(self, section: str, key: str) -> int:
        value = self.get(section, key)
        if not re.fullmatch(r'\d+', value):
            self.fail(self.line_of(section, key), f'{key}={value}: expected an integer')
        return int(value)

    def numbers(self, n: int, text: str, what: str) -> list[float]:
        parts = [p for p in re.split(r'[\s,;]+', text.strip()) if p]
        try:
            values = [float(p) for p in parts]
        except ValueError:
            self.fail(n, f'{what}: {text!r} is not a list of numbers')
        return values

    def system(self) -> None:
        for key, expected in _SYSTEM_FIXED.items():
            value = self.string('System', key, required=(key == 'Type'))
            if value is None:
                continue                  # MATLAB's defaults are the values required here
            if value.lower() != expected:
                what = 'type' if key == 'Type' else 'method'
                self.fail(self.line_of('System', key),
                          f"{key}='{value}': {what} not supported (only '{expected}')")
        for key in ('NumInputs', 'NumOutputs'):
            count = self.integer('System', key)
            if count != 1:
                self.fail(self.line_of('System', key),
                          f'{key}={count}: only 1 can be represented (single-input '
                          'single-output compensator)')

    def variable(self, section: str) -> tuple[tuple, tuple]:
        side = 'input' if section == 'Input1' else 'output'   # (kind is the MF type below)
        n_range = self.line_of(section, 'Range')
        self.field_lines[(f'{side}_range',)] = n_range
        self.field_lines[(f'{side}_sets',)] = self.line_of(section)
        universe = self.numbers(n_range, self.get(section, 'Range').strip('[]'), 'Range')
        if len(universe) != 2:
            self.fail(n_range, f'Range: expected [lo hi], got {len(universe)} numbers')
        if not (all(math.isfinite(v) for v in universe) and universe[0] < universe[1]):
            self.fail(n_range, f'Range=[{universe[0]} {universe[1]}]: must be finite, lo < hi')
        count = self.integer(section, 'NumMFs')
        sets, names = [], {}
        for k in range(1, count + 1):
            key = f'MF{k}'
            if key not in self.values[section]:
                self.fail(self.line_of(section, 'NumMFs'),
                          f'NumMFs={count} but [{section}] has no {key}=')
            n = self.line_of(section, key)
            m = self._MF.match(self.values[section][key])
            if m is None:
                self.fail(n, f"{key}: expected 'name':'trimf',[a b c] or "
                             f"'name':'trapmf',[a b c d]")
            name, kind, params = m.groups()
            if kind not in _MF_TYPES:
                self.fail(n, f"{key} '{name}': membership function '{kind}' not supported "
                             "(only 'trimf' and 'trapmf')")
            points = tuple(self.numbers(n, params, key))
            if len(points) != _MF_TYPES[kind]:
                self.fail(n, f"{key} '{name}': '{kind}' takes {_MF_TYPES[kind]} parameters, "
                             f'got {len(points)}')
            if not is_set_name(name):
                self.fail(n, f"{key}: name '{name}' must match {SET_NAME} (it "
                             'becomes a ROS parameter name)')
            if name in names:
                self.fail(n, f"{key}: name '{name}' already used by MF{names[name]}")
            reason = points_error(points)
            if reason:
                self.fail(n, f"{key} '{name}': {reason}")
            names[name] = k
            self.field_lines[side, name] = n
            sets.append((name, points))
        extra = [key for key in self.values[section] if self._MF_KEY.match(key)
                 and not 1 <= int(key[2:]) <= count]
        if extra:
            self.fail(self.line_of(section, extra[0]), f'{extra[0]} but NumMFs={count}')
        return tuple(universe), tuple(sets)

    def rule_list(self, inputs: tuple, outputs: tuple) -> tuple:
        count = self.integer('System', 'NumRules')
        if count != len(self.rules):
            self.fail(self.line_of('System', 'NumRules'),
                      f'NumRules={count} but [Rules] has {len(self.rules)} rules')
        rules, used = [], {}
        self.field_lines[('rules',)] = self.line_of('Rules')
        for k, (n, line) in enumerate(self.rules):
            self.field_lines['rules', k] = n
            m = self._RULE.match(line)
            if m is None:
                self.fail(n, f"rule {line!r}: expected 'input, output (weight) : connective'")
            indices, weight, connective = m.groups()
            sides = indices.split(',')
            tokens = indices.replace(',', ' ').split()
            if len(tokens) != 2 or len(sides) > 2 or (len(sides) == 2 and not all(
                    s.split() for s in sides)):
                self.fail(n, f'rule {line!r}: expected one input and one output index')
            try:
                i, o = (int(t) for t in tokens)
                w = float(weight)
            except ValueError:
                self.fail(n, f'rule {line!r}: indices must be integers, the weight a number')
            if connective not in ('1', '2'):
                self.fail(n, f'rule {line!r}: connective {connective} (only 1 = AND, 2 = OR)')
            if w != 1.0:
                self.fail(n, f'rule {line!r}: weight {weight.strip()} not supported (only 1)')
            for index, sets, kind in ((i, inputs, 'input'), (o, outputs, 'output')):
                if index == 0:
                    self.fail(n, f'rule {line!r}: {kind} index 0 (no {kind} set) cannot be '
                                 'represented')
                if index < 0:
                    self.fail(n, f'rule {line!r}: negated {kind} set (NOT, index {index}) '
                                 'not supported')
                if index > len(sets):
                    self.fail(n, f'rule {line!r}: {kind} index {index} but there are only '
                                 f'{len(sets)} {kind} sets')
            a, b = inputs[i - 1][0], outputs[o - 1][0]
            if a in used:
                self.fail(n, f'rule {line!r}: input set {a!r} already has a rule (line '
                             f'{used[a]})')
            used[a] = n
            rules.append((a, b))
        return tuple(rules)

    def marker(self, key: str, default: Any) -> Any:
        if key not in self.markers:
            return default
        n, value = self.markers[key]
        if key == 'defuzzifier':
            value = value.strip("'")
            if value not in DEFUZZIFIERS:
                self.fail(n, f"{_MARK}defuzzifier={value}: expected centroid or centroid_101")
            return value
        if key == 'input_scale':
            try:
                scale = float(value)
            except ValueError:
                scale = math.nan
            if not (math.isfinite(scale) and scale > 0.0):
                self.fail(n, f'{_MARK}input_scale={value}: expected a number > 0')
            return scale
        if value.lower() not in ('true', 'false'):
            self.fail(n, f'{_MARK}allow_unstable={value}: expected true or false')
        return value.lower() == 'true'


def read_fis(source: Union[str, os.PathLike]) -> FisConfig:
    """
    Return the FisConfig of a MATLAB .fis file (a path) or .fis text (a str with newlines).

    Raises :class:`~.errors.FisFileError` naming the line for anything this single-input
    single-output Mamdani form cannot represent: other types, several inputs or outputs,
    other methods, membership functions other than trimf/trapmf, rule weights other than 1,
    negated or missing sets in rules. DefuzzMethod='centroid' reads as the defuzzifier in
    the ``% tde_fuzzy_controller.defuzzifier`` comment, else as 'centroid_101' (what MATLAB
    computes). The result passes the structural checks of :func:`~.config.check_structure`
    (a fault names the line of the field: ``line 19: input set 'NM': ...``); the stability
    condition is checked when it is built (:class:`~.mamdani.MamdaniFis`).
    """
    if isinstance(source, str) and '\n' in source:
        text, label = source, '.fis text'
    else:
        with open(source, encoding='utf-8') as f:
            text = f.read()
        label = os.fspath(source)
    r = _Reader(text, label)
    r.system()
    input_range, input_sets = r.variable('Input1')
    output_range, output_sets = r.variable('Output1')
    rules = r.rule_list(input_sets, output_sets)
    config = FisConfig(
        input_sets=input_sets, output_sets=output_sets, rules=rules,
        input_range=input_range, output_range=output_range,
        input_scale=r.marker('input_scale', 1.0),
        defuzzifier=r.marker('defuzzifier', 'centroid_101'),
        allow_unstable=r.marker('allow_unstable', False))
    try:
        check_structure(config)
    except FisError as error:
        raise FisFileError(label, r.line_for(error.path), error.path, error.reason,
                           error.subject) from None
    return config
