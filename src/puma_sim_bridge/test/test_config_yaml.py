"""config/simulator.yaml names every parameter of the schema, with its defaults (the model's)."""

import dataclasses
import pathlib

import pytest
import yaml

from puma_sim_bridge.model import RobotParams
from puma_sim_bridge.node import _SCHEMA

# Tier (README, Tests): needs ROS, the node's parameter declarations (rclpy).
pytestmark = pytest.mark.node

YAML = pathlib.Path(__file__).resolve().parents[1] / 'config' / 'simulator.yaml'


@pytest.fixture(scope='module')
def params():
    with open(YAML) as f:
        return yaml.safe_load(f)['puma_sim']['ros__parameters']


def test_every_robot_parameter_is_in_the_yaml_with_the_default(params):
    defaults = RobotParams()
    for field in dataclasses.fields(RobotParams):
        assert field.name in params, field.name
        expected = getattr(defaults, field.name)
        value = params[field.name]
        if isinstance(expected, tuple):
            assert tuple(value) == pytest.approx(expected, rel=1e-12), field.name
        else:
            assert value == pytest.approx(expected, rel=1e-12), field.name


def test_the_schema_defaults_are_the_models():
    defaults = RobotParams()
    for field in dataclasses.fields(RobotParams):
        expected = getattr(defaults, field.name)
        value = _SCHEMA.defaults()[field.name]
        if isinstance(expected, tuple):
            assert tuple(value) == pytest.approx(expected, rel=1e-12), field.name
        else:
            assert value == pytest.approx(expected, rel=1e-12), field.name


def test_yaml_holds_every_schema_parameter_with_its_default(params):
    assert set(params) == set(_SCHEMA.parameters)
    for name, default in _SCHEMA.defaults().items():
        assert params[name] == default, name
    _SCHEMA.validate(params)   # and nothing the schema refuses
