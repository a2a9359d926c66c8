"""config/controller.yaml names every controller parameter, with the node's defaults."""

import pathlib

import yaml

from tde_fuzzy_controller.node import _PARAMETERS

YAML = pathlib.Path(__file__).resolve().parents[1] / 'config' / 'controller.yaml'


def _flatten(tree, prefix=''):
    for key, value in tree.items():
        if isinstance(value, dict):
            yield from _flatten(value, f'{prefix}{key}.')
        else:
            yield f'{prefix}{key}', value


def test_yaml_and_node_defaults_agree():
    with open(YAML) as f:
        params = dict(_flatten(yaml.safe_load(f)['tde_fuzzy_controller']['ros__parameters']))
    assert set(params) == set(_PARAMETERS)
    for name, (default, _, _) in _PARAMETERS.items():
        assert params[name] == default, name
