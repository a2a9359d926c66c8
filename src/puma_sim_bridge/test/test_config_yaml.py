"""config/simulator.yaml names every physical parameter, with the model's defaults."""

import dataclasses
import pathlib

import pytest
import yaml

from puma_sim_bridge.model import RobotParams
from puma_sim_bridge.node import _NODE_PARAMETERS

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


def test_every_node_parameter_is_in_the_yaml_with_the_default(params):
    for name, (default, _) in _NODE_PARAMETERS.items():
        assert params[name] == default, name
    assert set(params) == {f.name for f in dataclasses.fields(RobotParams)} | \
        set(_NODE_PARAMETERS)
