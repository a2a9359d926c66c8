"""The schema interpreter without ROS: each validator, reasons, defaults, Markdown, README."""

import array
import math

import pytest

from tde_ros_utils import parameter_schema
from tde_ros_utils.parameter_schema import parse_schema, update_readme

SCHEMA = """
demo_node:
  joints:
    type: string_array
    default_value: [a, b]
    description: Joint names.
    read_only: true
    validation:
      not_empty<>: []
      unique<>: []
  gains:
    type: double_array
    default_value: [1.0, 2]
    description: One gain | per joint.
    validation:
      gt<>: [0.0]
      lt_eq<>: [10.0]
      tde_ros_utils::same_size_as: [joints]
  mode:
    type: string
    default_value: fast
    description: How.
    validation:
      one_of<>: [[fast, slow]]
  count:
    type: int
    default_value: 3
    description: How many.
    validation:
      gt_eq<>: [1]
      lt<>: [5]
  rate:
    type: double
    default_value: 2
    description: A rate.
    dynamic_typing: true
    additional_constraints: divides 1 kHz
    validation:
      bounds<>: [0.5, 100.0]
  flag:
    type: bool
    default_value: false
    description: A flag.
  group:
    pair:
      type: double_array
      default_value: [-1.0, 1.0]
      description: Two numbers.
      validation:
        fixed_size<>: [2]
        element_bounds<>: [-2.0, 2.0]
    tags:
      type: string_array
      default_value: [x]
      description: Tags.
      validation:
        subset_of<>: [[x, y]]
        size_lt<>: [3]
    limits:
      type: int_array
      default_value: [1, 2, 3]
      description: Limits.
      validation:
        size_gt<>: [2]
        lower_element_bounds<>: [0]
        upper_element_bounds<>: [9]
  sets:
    type: string_array
    default_value: [P, N]
    description: Set names.
  set:
    __map_sets:
      type: double_array
      description: One set.
      validation:
        size_gt<>: [2]
"""


@pytest.fixture(scope='module')
def schema():
    return parse_schema(SCHEMA)


def test_names_defaults_and_descriptor_fields(schema):
    assert schema.node == 'demo_node'
    assert list(schema.parameters) == ['joints', 'gains', 'mode', 'count', 'rate', 'flag',
                                       'group.pair', 'group.tags', 'group.limits', 'sets']
    defaults = schema.defaults()
    assert defaults['rate'] == 2.0 and isinstance(defaults['rate'], float)   # 2 -> 2.0
    assert defaults['gains'] == [1.0, 2.0] and isinstance(defaults['gains'][1], float)
    rate = schema.spec('rate')
    assert rate.dynamic_typing and not rate.read_only
    assert rate.constraints == 'in [0.5, 100]; divides 1 kHz'
    assert schema.spec('joints').read_only
    assert schema.spec('gains').constraints == 'each > 0; each <= 10; one per entry of joints'
    assert schema.spec('flag').constraints == 'true or false'


def test_mapped_parameters_resolve_by_prefix(schema):
    spec = schema.spec('set.P')
    assert spec is schema.spec('set.Anything') and spec.map_key == 'sets'
    assert 'set.P' in schema and 'set' not in schema and 'other.P' not in schema
    assert schema.reason({'set.P': [0.0, 1.0]}) == 'set.P: expected more than 2 values, got 2'


@pytest.mark.parametrize('values, reason', [
    ({'gains': [1.0, 0.0]}, 'gains[1] = 0.0: must be > 0'),
    ({'gains': [11.0, 1.0]}, 'gains[0] = 11.0: must be <= 10'),
    ({'gains': [1.0]}, 'gains: expected 2 values (one per entry of joints), got 1'),
    ({'joints': ['a', 'b', 'c'], 'gains': [1.0, 1.0]}, 'gains: expected 3 values'),
    ({'gains': [1.0, math.nan]}, 'gains[1] = nan: must be finite, > 0, <= 10'),
    ({'gains': 'ab'}, "gains = 'ab': expected a list of doubles"),
    ({'gains': [1.0, 'x']}, "gains[1] = 'x': expected a number (> 0, <= 10)"),
    ({'gains': [1.0, True]}, 'gains[1] = True: expected a number'),
    ({'joints': []}, 'joints: must not be empty'),
    ({'joints': ['a', 'a']}, "joints: entries must be unique, got ['a', 'a']"),
    ({'mode': 'slowest'}, "mode = 'slowest': unknown mode; choose one of fast, slow"),
    ({'mode': 3}, 'mode = 3: expected a string'),
    ({'count': 0}, 'count = 0: must be >= 1'),
    ({'count': 5}, 'count = 5: must be < 5'),
    ({'count': 2.5}, 'count = 2.5: expected an integer (>= 1, < 5)'),
    ({'count': True}, 'count = True: expected an integer'),
    ({'rate': 0.25}, 'rate = 0.25: must be in [0.5, 100]'),
    ({'rate': math.inf}, 'rate = inf: must be finite, in [0.5, 100]'),
    ({'rate': 'soon'}, "rate = 'soon': expected a number (in [0.5, 100])"),
    ({'flag': 1}, 'flag = 1: expected true or false'),
    ({'group.pair': [0.0]}, 'group.pair: expected 2 values, got 1'),
    ({'group.pair': [0.0, 3.0]}, 'group.pair[1] = 3.0: must be in [-2, 2]'),
    ({'group.tags': ['x', 'z']}, "group.tags[1] = 'z': unknown value; choose one of x, y"),
    ({'group.tags': ['x', 'x', 'y']}, 'group.tags: expected fewer than 3 values, got 3'),
    ({'group.limits': [1, 2]}, 'group.limits: expected more than 2 values, got 2'),
    ({'group.limits': [1, -1, 2]}, 'group.limits[1] = -1: must be >= 0'),
    ({'group.limits': [1, 10, 2]}, 'group.limits[1] = 10: must be <= 9'),
    ({'group.limits': [1, 2.0, 2]}, 'group.limits[1] = 2.0: expected an integer'),
    ({'spare': 1}, "unknown parameter 'spare' of demo_node"),
], ids=lambda x: str(x)[:40])
def test_each_validator_refuses_with_a_reason_naming_the_parameter(schema, values, reason):
    why = schema.reason(values)
    assert why is not None and why.startswith(reason), why
    with pytest.raises(ValueError, match='^' + reason.replace('[', r'\[').replace('(', r'\(')
                       .replace(')', r'\)').replace(']', r'\]')):
        schema.validate(values)


def test_valid_values_pass_in_every_container_ros_uses(schema):
    assert schema.reason(schema.defaults()) is None
    assert schema.reason({'gains': array.array('d', [1.0, 10.0]), 'count': 4, 'rate': 100,
                          'group.pair': (-2.0, 2.0), 'group.tags': ['y']}) is None
    assert schema.reason({'use_sim_time': True}, strict=False) is None


def test_bad_schemas_are_refused():
    with pytest.raises(ValueError, match='unknown validator'):
        parse_schema('n: {x: {type: int, default_value: 1, validation: {gt: [0]}}}')
    with pytest.raises(ValueError, match='bad type or keys'):
        parse_schema('n: {x: {type: float, default_value: 1.0}}')
    with pytest.raises(ValueError, match='bad type or keys'):
        parse_schema('n: {x: {type: int, default_value: 1, unit: s}}')
    with pytest.raises(ValueError, match=r'default of x = 0: must be >= 1'):
        parse_schema('n: {x: {type: int, default_value: 0, validation: {gt_eq<>: [1]}}}')


def test_markdown_table(schema):
    lines = schema.markdown().splitlines()
    assert lines[0] == '| parameter | type | default | read-only | constraints | description |'
    assert lines[2] == ('| `joints` | string_array | `[a, b]` | yes | not empty; unique | '
                        'Joint names. |')
    assert lines[3] == ('| `gains` | double_array | `[1.0, 2.0]` |  | each > 0; each <= 10; '
                        'one per entry of joints | One gain \\| per joint. |')
    assert '| `flag` | bool | `false` |  | true or false | A flag. |' in lines
    assert '| `group.tags` | string_array | `[x]` |  | each one of x, y; fewer than 3 values ' \
           '| Tags. |' in lines
    assert lines[-1] == ('| `set.<sets[i]>` | double_array |  |  | more than 2 values | '
                         'One set. |')
    assert len(lines) == 2 + 11


def test_readme_tables_are_rendered_between_markers(monkeypatch, schema):
    monkeypatch.setattr(parameter_schema, 'load_schema', lambda package, resource: schema)
    text = ('# Title\n<!-- parameters: pkg:demo.yaml begin -->\nstale\n'
            '<!-- parameters: pkg:demo.yaml end -->\nafter\n')
    new = update_readme(text)
    assert new == ('# Title\n<!-- parameters: pkg:demo.yaml begin -->\n\n' + schema.markdown() +
                   '\n<!-- parameters: pkg:demo.yaml end -->\nafter\n')
    assert update_readme(new) == new


@pytest.mark.node  # builds an rcl_interfaces ParameterDescriptor
def test_descriptor_carries_the_schema_fields(schema):
    from tde_ros_utils.ros_parameters import descriptor
    d = descriptor(schema.spec('rate'))
    assert (d.description, d.additional_constraints, d.read_only, d.dynamic_typing) == \
        ('A rate.', 'in [0.5, 100]; divides 1 kHz', False, True)
    assert descriptor(schema.spec('joints')).read_only


def test_a_change_checks_the_changed_names_and_their_readers_only(schema):
    valid = schema.defaults()
    # A changed name is checked as reason() checks it.
    assert schema.reason_changed({**valid, 'count': 0}, ['count']).startswith('count = 0')
    # A name that did not change is not checked again (it was valid before the change).
    assert schema.reason_changed({**valid, 'count': 0}, ['rate']) is None
    # A change of joints checks what is sized by it.
    three = {**valid, 'joints': ['a', 'b', 'c']}
    assert schema.reason_changed(three, ['joints']).startswith('gains: expected 3 values')
    assert schema.reason_changed({**three, 'gains': [1.0, 1.0, 1.0]}, ['joints']) is None
    assert schema.reason_changed({**valid, 'spare': 1}, ['spare']).startswith(
        "unknown parameter 'spare'")
    assert schema.reason_changed({**valid, 'spare': 1}, ['spare'], strict=False) is None
