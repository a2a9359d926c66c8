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


def test_yaml_names_only_schema_parameters_with_values_it_accepts():
    from tde_fuzzy_controller.ros.parameters import SCHEMA
    with open(YAML) as f:
        params = flatten_parameters(yaml.safe_load(f)['tde_fuzzy_controller']['ros__parameters'])
    assert all(name in SCHEMA for name in params)
    SCHEMA.validate(params)


def test_schema_defaults_are_the_cores():
    """The schema repeats the dataclass defaults (the core cannot read YAML): kept equal."""
    from tde_fuzzy_controller.core.baselines import ComputedTorqueConfig, PidConfig
    from tde_fuzzy_controller.core.config import ControllerConfig
    from tde_fuzzy_controller.core.rest import RestConfig
    from tde_fuzzy_controller.core.supervisor import SupervisorConfig
    from tde_fuzzy_controller.ros.parameters import SCHEMA
    defaults = SCHEMA.defaults()
    core = ControllerConfig()
    owners = {'': (core, SupervisorConfig()), 'pid': (PidConfig(),),
              'ctc': (ComputedTorqueConfig(),), 'trajectory': (core.trajectory,),
              'rest': (RestConfig(),)}
    checked = 0
    for name, value in defaults.items():
        prefix, _, field = name.rpartition('.')
        for owner in owners.get(prefix, ()):
            if hasattr(owner, field):
                expected = getattr(owner, field)
                assert (list(expected) if isinstance(expected, tuple) else expected) == value, \
                    name
                checked += 1
                break
    # The node's own: control_rate, executor, fis_build_process, initial_effort,
    # anti_windup (LawSetup's), and
    # the trajectory interface's reference, position_lower/upper, trajectory.max_start_age
    # (TrajectoryLimits: in ns, checked below), the action's action_type,
    # action_monitor_rate and constraints.* (ToleranceDefaults, other names: below).
    assert checked == len(PARAMETERS) - 15
    from tde_fuzzy_controller.core.joint_trajectory import TrajectoryLimits
    from tde_fuzzy_controller.core.trajectory_goal import ToleranceDefaults
    assert defaults['trajectory.max_start_age'] * 1e9 == \
        TrajectoryLimits.__dataclass_fields__['max_start_age_ns'].default
    fields = ToleranceDefaults.__dataclass_fields__
    assert defaults['constraints.stopped_velocity_tolerance'] == \
        fields['stopped_velocity'].default
    assert defaults['constraints.goal_time'] * 1e9 == fields['goal_time_ns'].default
    paper = {n: v[0] for n, v in fis_parameters(FisConfig.paper()).items()}
    assert all(defaults[n] == paper[n] for n in paper if n in defaults)
    assert all(n in SCHEMA for n in paper)


ROBOTS = sorted((YAML.parent / 'robots').glob('*.yaml'))


def _layered(robot_yaml: pathlib.Path) -> tuple[dict, dict]:
    with open(YAML) as f:
        params = flatten_parameters(yaml.safe_load(f)['tde_fuzzy_controller']['ros__parameters'])
    with open(robot_yaml) as f:
        robot = flatten_parameters(
            yaml.safe_load(f)['tde_fuzzy_controller']['ros__parameters'])
    return {**params, **robot}, robot


def test_every_robot_yaml_layered_over_controller_yaml_is_valid():
    from tde_fuzzy_controller.ros.parameters import SCHEMA
    assert {p.stem for p in ROBOTS} == {'at2', 'kuka_iiwa', 'panda'}
    for path in ROBOTS:
        params, robot = _layered(path)
        assert all(name in SCHEMA for name in robot), path.name
        # The schema's same_size_as checks refuse a per-joint value left at the AT2's 3.
        SCHEMA.validate(params)


def test_the_at2_robot_yaml_repeats_controller_yaml():
    params, robot = _layered(YAML.parent / 'robots' / 'at2.yaml')
    with open(YAML) as f:
        base = flatten_parameters(yaml.safe_load(f)['tde_fuzzy_controller']['ros__parameters'])
    assert params == base
