"""
The controller's ROS parameters, as plain data: names, defaults, descriptions, validation.

All of it comes from the schema ``controller_parameters.yaml`` beside this module
(generate_parameter_library's format, read by :mod:`tde_ros_utils.parameter_schema`). No
rclpy here: :func:`build_settings` turns a dict of parameter values into validated
:class:`Settings` (raising ValueError with a reason that names the parameter), so the same
rules apply to a params YAML, to ``ros2 param set`` and to the tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping

from tde_ros_utils.parameter_schema import load_schema, ParameterSpec

from tde_fuzzy_controller.core.baselines import ComputedTorqueConfig, PidConfig
from tde_fuzzy_controller.core.config import BASELINES, ControllerConfig
from tde_fuzzy_controller.core.joint_trajectory import TrajectoryLimits
from tde_fuzzy_controller.core.laws import LawSetup
from tde_fuzzy_controller.core.rest import RestConfig
from tde_fuzzy_controller.core.supervisor import SupervisorConfig
from tde_fuzzy_controller.core.trajectory import ProfileConfig
from tde_fuzzy_controller.core.trajectory_goal import ToleranceDefaults
from tde_fuzzy_controller.fuzzy.config import FisConfig
from tde_fuzzy_controller.ros.fis_parameters import FIS_FILE, from_parameters

__all__ = ['PARAMETERS', 'SCHEMA', 'Settings', 'build_settings', 'flatten_parameters']

#: Every parameter of the node, the ``fis.*`` ones included.
SCHEMA = load_schema('tde_fuzzy_controller.ros', 'controller_parameters.yaml')

#: The parameters declared as they are; the ``fis.*`` ones follow the FIS (fis_parameters).
PARAMETERS: dict[str, ParameterSpec] = {
    name: spec for name, spec in SCHEMA.parameters.items() if not name.startswith('fis.')}


def flatten_parameters(tree: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """Return a ``ros__parameters`` tree of a YAML file as ``{dotted.name: value}``."""
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            flat.update(flatten_parameters(value, f'{prefix}{key}.'))
        else:
            flat[f'{prefix}{key}'] = value
    return flat


@dataclass(frozen=True)
class Settings:
    """
    Everything the node's control path reads, swapped in as one object.

    ``baseline`` is the baseline controller to run instead of the TDE controller (``law``
    ``pid`` or ``ctc``), built here, off the control path; None for the TDE laws.
    """

    setup: LawSetup
    period: float
    initial_effort: str
    baseline: Any = None
    baseline_config: Any = None
    supervision: SupervisorConfig = SupervisorConfig()
    reference: str = 'hold'
    trajectory_limits: TrajectoryLimits | None = None
    tolerances: ToleranceDefaults | None = None
    feedback_period_ns: int = 50_000_000

    @property
    def config(self) -> ControllerConfig:
        """Return the controller configuration."""
        return self.setup.config


def _floats(values: Mapping[str, Any], name: str) -> tuple[float, ...]:
    return tuple(float(v) for v in values[name])   # checked by the schema already


def _baseline(config: ControllerConfig, values: Mapping[str, Any], previous):
    """Return (controller, its config) of a baseline law, reusing ``previous`` if unchanged."""
    from tde_fuzzy_controller.core.baselines import ComputedTorqueController, PidEffortController
    if config.law == 'pid':
        cfg = PidConfig(joints=config.joints, p=_floats(values, 'pid.p'),
                        i=_floats(values, 'pid.i'), d=_floats(values, 'pid.d'),
                        i_clamp=_floats(values, 'pid.i_clamp'),
                        ff_velocity_scale=_floats(values, 'pid.ff_velocity_scale'),
                        effort_limits=config.effort_limits, sliding_kp=config.kp,
                        sliding_kd=config.kd)
        make = PidEffortController
    else:
        cfg = ComputedTorqueConfig(joints=config.joints, kp=config.kp, kd=config.kd,
                                   payload_mass=float(values['ctc.payload_mass']),
                                   armature=_floats(values, 'ctc.armature'),
                                   robot=values['ctc.robot'],
                                   effort_limits=config.effort_limits,
                                   model=values['ctc.model'])
        make = ComputedTorqueController
    try:
        cfg.validate()
    except ValueError as err:
        raise ValueError(f'{config.law}.{err}') from None
    if previous is not None and previous.baseline_config == cfg:
        return previous.baseline, cfg
    return make(cfg), cfg


def build_settings(values: Mapping[str, Any], previous: Settings | None = None,
                   changed: Iterable[str] | None = None,
                   build_fis: Callable[[FisConfig], None] | None = None) -> Settings:
    """
    Return validated settings from parameter values (the FIS tables are built here).

    ``values`` maps every name of :data:`PARAMETERS` and the ``fis.*`` names to their
    values. A baseline controller of ``previous`` is reused when its configuration did not
    change. ``changed``: the names that differ from the values ``previous`` was built from
    (a live change): only they (and the names whose validators read them) are validated
    again, and the FIS and the law's set-up of ``previous`` are reused when nothing they
    are built from changed, so that a change costs the parameter thread, which holds the
    interpreter the control thread needs, what it changes (README, Live tuning). None:
    everything is checked and built. ``build_fis``: called with a new FIS config before it
    is used, to build its table elsewhere (the node's
    :class:`~tde_fuzzy_controller.fuzzy.build_process.FisBuildProcess`); if it fails, the
    build here raises what it would have raised. Raises ValueError naming the parameter
    that is wrong.
    """
    names = None if previous is None or changed is None else set(changed)
    if names is None:
        SCHEMA.validate(values, strict=False)   # types, ranges, lengths; the rest below
    else:
        why = SCHEMA.reason_changed(values, names, strict=False)
        if why:
            raise ValueError(why)
    if names is not None and not any(n.startswith('fis.') for n in names):
        fis = previous.setup.config.fis
    else:
        fis = from_parameters({k: v for k, v in values.items()
                               if k.startswith('fis.') and k != FIS_FILE})
        if build_fis is not None:
            try:
                build_fis(fis)
            except ValueError:
                pass   # refused below, by the same build here, with the same message
    config = ControllerConfig(
        joints=tuple(values['joints']), law=values['law'], kp=_floats(values, 'kp'),
        kd=_floats(values, 'kd'), m_bar=_floats(values, 'm_bar'),
        effort_limits=_floats(values, 'effort_limits'), k=_floats(values, 'k'),
        gamma=_floats(values, 'gamma'), law_switch_time=float(values['law_switch_time']),
        fis=fis,
        trajectory=ProfileConfig(targets_deg=_floats(values, 'trajectory.targets_deg'),
                                 move_duration=float(values['trajectory.move_duration'])))
    rate = float(values['control_rate'])
    supervision = SupervisorConfig(
        max_joint_velocity=_floats(values, 'max_joint_velocity'),
        position_tolerance=values['position_tolerance'], hold_steps=values['hold_steps'],
        fault_effort=values['fault_effort'], auto_recover=values['auto_recover'],
        recovery_samples=values['recovery_samples'], state_timeout=values['state_timeout'])
    supervision.validate(config.n)
    baseline, baseline_config = (_baseline(config, values, previous)
                                 if config.law in BASELINES else (None, None))
    limits = TrajectoryLimits(
        joints=config.joints, position_lower=_floats(values, 'position_lower'),
        position_upper=_floats(values, 'position_upper'),
        max_joint_velocity=supervision.max_joint_velocity,
        max_start_age_ns=round(float(values['trajectory.max_start_age']) * 1e9))
    limits.validate()
    tolerances = ToleranceDefaults(
        joints=config.joints, path_position=_floats(values, 'constraints.trajectory'),
        goal_position=_floats(values, 'constraints.goal'),
        stopped_velocity=float(values['constraints.stopped_velocity_tolerance']),
        goal_time_ns=round(float(values['constraints.goal_time']) * 1e9))
    tolerances.validate()
    rest = RestConfig(quiet=values['rest.quiet'], deadband=_floats(values, 'rest.deadband'),
                      fade_time=float(values['rest.fade_time']),
                      pull_rate=float(values['rest.pull_rate']),
                      pull_limit=float(values['rest.pull_limit']),
                      stuck_time=float(values['rest.stuck_time']))
    setup = previous.setup if previous is not None and previous.setup.config == config and \
        previous.setup.anti_windup == values['anti_windup'] and previous.setup.rest == rest \
        else LawSetup(config, anti_windup=values['anti_windup'], rest=rest)
    return Settings(setup=setup,
                    period=1.0 / rate, initial_effort=values['initial_effort'],
                    baseline=baseline, baseline_config=baseline_config,
                    supervision=supervision, reference=values['reference'],
                    trajectory_limits=limits, tolerances=tolerances,
                    feedback_period_ns=round(1e9 / float(values['action_monitor_rate'])))
