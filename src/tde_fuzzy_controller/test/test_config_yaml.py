"""config/controller.yaml names every controller parameter, with the node's defaults."""

import pathlib

import yaml

from tde_fuzzy_controller.fuzzy import FisConfig
from tde_fuzzy_controller.ros.fis_parameters import FIS_FILE, fis_parameters
from tde_fuzzy_controller.ros.parameters import flatten_parameters, PARAMETERS

YAML = pathlib.Path(__file__).resolve().parents[1] / 'config' / 'controller.yaml'


def test_yaml_and_node_defaults_agree():
    with open(YAML) as f:
        params = flatten_parameters(yaml.safe_load(f)['tde_fuzzy_controller']['ros__parameters'])
    expected = {name: spec.default for name, spec in PARAMETERS.items()}
    expected.update({name: v[0] for name, v in fis_parameters(FisConfig.paper()).items()})
    expected[FIS_FILE] = ''
    assert set(params) == set(expected)
    for name, default in expected.items():
        assert params[name] == default, name
