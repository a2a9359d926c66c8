"""
The controller's ROS parameters, as plain data: names, defaults, descriptions, validation.

No rclpy here: :func:`build_settings` turns a dict of parameter values into validated
:class:`Settings` (raising ValueError with a reason that names the parameter), so the same
rules apply to a params YAML, to ``ros2 param set`` and to the tests.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Mapping

from tde_fuzzy_controller.core.baselines import ComputedTorqueConfig, PidConfig
from tde_fuzzy_controller.core.config import BASELINES, ControllerConfig, LAWS
from tde_fuzzy_controller.core.laws import LawSetup
from tde_fuzzy_controller.core.supervisor import FAULT_EFFORTS, SupervisorConfig
from tde_fuzzy_controller.core.trajectory import ProfileConfig
from tde_fuzzy_controller.ros.fis_parameters import FIS_FILE, from_parameters

__all__ = ['EXECUTORS', 'INITIAL_EFFORT', 'PARAMETERS', 'Settings', 'build_settings',
           'flatten_parameters']

_DEFAULTS = ControllerConfig()
_PID = PidConfig()
_CTC = ComputedTorqueConfig()
_SUP = SupervisorConfig()
INITIAL_EFFORT = ('joint_state', 'zero')
EXECUTORS = ('events', 'single_threaded')


@dataclass(frozen=True)
class Spec:
    """One parameter: default value, description, constraint text, read-only flag."""

    default: Any
    description: str
    constraints: str = ''
    read_only: bool = False


PARAMETERS: dict[str, Spec] = {
    'joints': Spec(list(_DEFAULTS.joints), 'Joint names: the order of every per-joint '
                   'parameter and of the published efforts.', 'unique names', True),
    'law': Spec(_DEFAULTS.law, 'Control law (pid and ctc are baselines, not model-free).',
                f'one of {", ".join(LAWS + BASELINES)}'),
    'kp': Spec(list(_DEFAULTS.kp), 'KP of the desired error dynamics, 1/s^2, per joint.',
               'one value >= 0 per joint'),
    'kd': Spec(list(_DEFAULTS.kd), 'KD of the desired error dynamics, 1/s, per joint.',
               'one value >= 0 per joint'),
    'm_bar': Spec(list(_DEFAULTS.m_bar), 'Diagonal of the constant inertia M-bar, kg m^2.',
                  'one value > 0 per joint'),
    'effort_limits': Spec(list(_DEFAULTS.effort_limits), 'Symmetric torque limits, N m: '
                          'every published effort is clipped to them.',
                          'one value > 0 per joint'),
    'k': Spec(list(_DEFAULTS.k), 'Compensator gain K, 1/s, per joint: the torque term is '
              'Mbar K c(s).', 'one value >= 0 per joint'),
    'gamma': Spec(list(_DEFAULTS.gamma), 'TDE-TSM exponent: c(s) = |s|^gamma sgn(s).',
                  'one value in (0, 1] per joint'),
    'law_switch_time': Spec(_DEFAULTS.law_switch_time, 'Cross-fade time of the compensator '
                            'torque after a change of law or compensator parameters, s.',
                            '>= 0'),
    'control_rate': Spec(500.0, 'Control rate, Hz (L = 1/rate); a faster joint state stream '
                         'is decimated.', '> 0'),
    'initial_effort': Spec('joint_state', 'Seed of tau(t-L) at every (re-)activation: '
                           'joint_state (the effort the robot reports, so the arm does not '
                           'sag; if absent or not finite, the last published torque) or '
                           'zero.', ' or '.join(INITIAL_EFFORT)),
    'anti_windup': Spec(True, 'TDE laws: conditional integration of e in s while saturated '
                        '(e is not integrated on a joint whose last torque was clipped when '
                        'that pushes further into saturation); false: plain integration.',
                        'true or false'),
    'max_joint_velocity': Spec(list(_SUP.max_joint_velocity), 'Input check: fastest speed '
                               'the arm can physically reach, rad/s, per joint. A joint state '
                               'whose position moved more than max_joint_velocity * dt + 2 '
                               'position_tolerance from the last valid one is rejected.',
                               'one finite value > 0 per joint'),
    'position_tolerance': Spec(_SUP.position_tolerance, 'Input check: allowance for noise '
                               'and quantization of one position sample, rad, in the jump '
                               'bound (the AT2 encoder count is 6.4e-6 rad).', 'finite, >= 0'),
    'hold_steps': Spec(_SUP.hold_steps, 'A rejected joint state is answered by holding the '
                       'last valid torque, for at most this many in a row; the next one '
                       'enters FAULT (0: FAULT at once). 5 = 10 ms at 500 Hz.',
                       'integer >= 0'),
    'fault_effort': Spec(_SUP.fault_effort, 'Torque published in FAULT: zero, or hold (the '
                         'last valid torque). Logged, and status FAULT with the reason in '
                         '~/state.', ' or '.join(FAULT_EFFORTS)),
    'auto_recover': Spec(_SUP.auto_recover, 'Leave FAULT by itself after recovery_samples '
                         'consistent joint states (then re-activation: law reset, reference '
                         'restarted from the current position); false: only the ~/reset '
                         'service re-arms.', 'true or false'),
    'recovery_samples': Spec(_SUP.recovery_samples, 'Valid joint states in a row, each within '
                             'the position-jump bound of the previous one, that end a FAULT '
                             '(auto_recover).', 'integer >= 1'),
    'state_timeout': Spec(_SUP.state_timeout, 'Watchdog: no valid joint state for this long '
                          '(s of steady wall time) while active means FAULT, the safe torque '
                          'repeated at 100 Hz; a stamp gap longer than this is an outage '
                          '(FAULT, then recovery).', 'finite, > 0 s'),
    'executor': Spec('events', 'Executor of the control thread: events (rclpy '
                     'EventsExecutor, the measured fastest) or single_threaded.',
                     ' or '.join(EXECUTORS), True),
    'pid.p': Spec(list(_PID.p), 'BASELINE pid: proportional gain, N m/rad, per joint '
                  '(tuned on the simulated AT2).', '>= 0'),
    'pid.i': Spec(list(_PID.i), 'BASELINE pid: integral gain, N m/(rad s).', '>= 0'),
    'pid.d': Spec(list(_PID.d), 'BASELINE pid: derivative gain, N m s/rad.', '>= 0'),
    'pid.i_clamp': Spec(list(_PID.i_clamp), 'BASELINE pid: bound of the integral term, N m.',
                        '>= 0'),
    'pid.ff_velocity_scale': Spec(list(_PID.ff_velocity_scale), 'BASELINE pid: velocity '
                                  'feed-forward, N m s/rad.', '>= 0'),
    'ctc.payload_mass': Spec(_CTC.payload_mass, 'BASELINE ctc: payload the model assumes, '
                             'kg.', '>= 0'),
    'ctc.armature': Spec(list(_CTC.armature), 'BASELINE ctc: rotor inertia the model assumes, '
                         'kg m^2 (datasheet).', '>= 0'),
    'ctc.model': Spec(_CTC.model, "BASELINE ctc: the arm model's factory, 'module:function' "
                      "(the simulated arm: tde_experiments.arm_model:pybullet_arm_model).",
                      "'module:function'; needed when law is ctc"),
    'trajectory.targets_deg': Spec(list(_DEFAULTS.trajectory.targets_deg),
                                   'Built-in reference: displacements, deg, each visited out '
                                   'and back from the activation position.', 'finite'),
    'trajectory.move_duration': Spec(_DEFAULTS.trajectory.move_duration,
                                     'Built-in reference: duration of each quintic move, s.',
                                     '> 0'),
}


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

    @property
    def config(self) -> ControllerConfig:
        """Return the controller configuration."""
        return self.setup.config


def _floats(values: Mapping[str, Any], name: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in values[name])
    except (TypeError, ValueError):
        raise ValueError(f'{name}: expected a list of numbers, got {values[name]!r}') from None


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


def build_settings(values: Mapping[str, Any], previous: Settings | None = None) -> Settings:
    """
    Return validated settings from parameter values (the FIS tables are built here).

    ``values`` maps every name of :data:`PARAMETERS` and the ``fis.*`` names to their
    values. A baseline controller of ``previous`` is reused when its configuration did not
    change. Raises ValueError naming the parameter that is wrong.
    """
    fis_values = {k: v for k, v in values.items() if k.startswith('fis.') and k != FIS_FILE}
    config = ControllerConfig(
        joints=tuple(values['joints']), law=values['law'], kp=_floats(values, 'kp'),
        kd=_floats(values, 'kd'), m_bar=_floats(values, 'm_bar'),
        effort_limits=_floats(values, 'effort_limits'), k=_floats(values, 'k'),
        gamma=_floats(values, 'gamma'), law_switch_time=float(values['law_switch_time']),
        fis=from_parameters(fis_values),
        trajectory=ProfileConfig(targets_deg=_floats(values, 'trajectory.targets_deg'),
                                 move_duration=float(values['trajectory.move_duration'])))
    rate = float(values['control_rate'])
    if not (math.isfinite(rate) and rate > 0.0):
        raise ValueError(f'control_rate = {rate}: must be a finite number > 0 Hz')
    if values['initial_effort'] not in INITIAL_EFFORT:
        raise ValueError(f'initial_effort = {values["initial_effort"]!r}: choose one of '
                         f'{", ".join(INITIAL_EFFORT)}')
    if values['executor'] not in EXECUTORS:
        raise ValueError(f'executor = {values["executor"]!r}: choose one of '
                         f'{", ".join(EXECUTORS)}')
    if not isinstance(values['anti_windup'], bool):
        raise ValueError(f'anti_windup = {values["anti_windup"]!r}: must be true or false')
    supervision = SupervisorConfig(
        max_joint_velocity=_floats(values, 'max_joint_velocity'),
        position_tolerance=values['position_tolerance'], hold_steps=values['hold_steps'],
        fault_effort=values['fault_effort'], auto_recover=values['auto_recover'],
        recovery_samples=values['recovery_samples'], state_timeout=values['state_timeout'])
    supervision.validate(config.n)
    baseline, baseline_config = (_baseline(config, values, previous)
                                 if config.law in BASELINES else (None, None))
    return Settings(setup=LawSetup(config, anti_windup=values['anti_windup']),
                    period=1.0 / rate, initial_effort=values['initial_effort'],
                    baseline=baseline, baseline_config=baseline_config,
                    supervision=supervision)
