"""
Closed loops in this process, without ROS: the simulator's model and the controller core.

The same physics (:class:`puma_sim_bridge.model.PumaModel`, 4 substeps per 2 ms period) and
the same control path as the nodes (planner or the paper's protocol, law, quiet hold),
stepped in one loop: 20-28x faster than real time on the AT2 (README, Performance), so that
a benchmark, a test or the tuner can afford many runs. Trajectories are planned as the node
plans them: at the step they arrive, from the current desired state, the reference being
followed passed on for a future start.

:func:`run_parameters` takes the controller's parameters as the node does (a params YAML's
values on top of the schema's defaults, built by ``build_settings``) and the simulator's
physics as :class:`~puma_sim_bridge.model.RobotParams`, and steps them as the two nodes do
in lockstep: state k out, the node's step, the command held over the next period. With
reference ``paper_protocol`` it gives what ``demo`` measures over DDS (both summarised by
:func:`tde_experiments.analysis.metrics.tracking_summary`); :func:`run_in_process` is the
short form for a law and trajectory commands.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Any, Mapping, Sequence, TYPE_CHECKING

import numpy as np

from tde_fuzzy_controller.core.config import ControllerConfig
from tde_fuzzy_controller.core.joint_trajectory import (JointTrajectory, plan,
                                                        TrajectoryLimits, TrajectoryPoint)
from tde_fuzzy_controller.core.laws import LawSetup, TdeController
from tde_fuzzy_controller.core.rest import RestConfig
from tde_fuzzy_controller.core.stamps import NS, seconds
from tde_fuzzy_controller.core.trajectory import QuinticProfile

if TYPE_CHECKING:   # the model is imported where it is used (as run_in_process does)
    from puma_sim_bridge.model import RobotParams
    from puma_sim_bridge.robots import Robot

__all__ = ['Command', 'InProcessRun', 'PERIOD_NS', 'ProtocolRun', 'controller_values',
           'run_in_process', 'run_parameters', 'run_protocol',
           'simulated_robot', 'simulator_values']

PERIOD_NS = 2_000_000

#: The node name of the controller's section in a params YAML.
CONTROLLER_NODE = 'tde_fuzzy_controller'


@dataclass(frozen=True)
class Command:
    """
    A trajectory that arrives at ``at_ns`` (ns) and starts at ``start_ns`` (0: then).

    ``joint_names``: the points' joints, in their order (None: the controller's joints).
    """

    at_ns: int
    points: Sequence[TrajectoryPoint]
    start_ns: int = 0
    joint_names: Sequence[str] | None = None


@dataclass
class InProcessRun:
    """
    One run's recorded steps (from ``record_from``), one row per control step.

    ``position_error`` is the controller's e (desired minus measured, quantized), as the
    node publishes it; ``stability_measure`` the simulator's ||I - M(q)^-1 Mbar|| with the
    controller's M-bar at each step. ``stopped`` says why a run ended before its duration
    ('' if it did not): the divergence bound was crossed, a torque was not finite, or a
    position jumped further than the node's input supervision accepts (the node would have
    held the torque there, so the run would no longer be the node's).
    """

    t: np.ndarray            # s
    position_desired: np.ndarray
    position_true: np.ndarray
    effort: np.ndarray
    saturated_steps: int
    position_error: np.ndarray | None = None
    sliding_variable: np.ndarray | None = None
    stability_measure: np.ndarray | None = None
    stopped: str = ''


def controller_values(overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """
    Return every controller parameter, ``{dotted.name: value}``, ``overrides`` applied.

    The defaults are the schema's (which ``config/controller.yaml`` holds: a test checks it)
    and the paper's FIS, so nothing needs the installed workspace.
    """
    from tde_fuzzy_controller.fuzzy import FisConfig
    from tde_fuzzy_controller.ros.fis_parameters import to_parameters
    from tde_fuzzy_controller.ros.parameters import PARAMETERS
    values = {name: spec.default for name, spec in PARAMETERS.items()}
    values.update(to_parameters(FisConfig.paper()))
    values.update(overrides or {})
    return values


def simulator_values(overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Return every simulator parameter (the schema's defaults), ``overrides`` applied."""
    from tde_ros_utils.parameter_schema import load_schema
    schema = load_schema('puma_sim_bridge', 'simulator_parameters.yaml')
    values = schema.defaults()
    values.update(overrides or {})
    schema.validate(values)
    return values


def simulated_robot(sim_values: Mapping[str, Any]) -> Robot:
    """
    Return the robot of simulator parameter values, as the simulator node builds it.

    ``sim_values['robot']`` names it (a preset, a robot YAML or a URDF; default the AT2);
    the physical values that are set override its robot YAML. Raises ValueError
    (:class:`~puma_sim_bridge.robots.RobotError`) for a robot that cannot be simulated.
    """
    from puma_sim_bridge.robots import robot_from_parameters
    return robot_from_parameters(sim_values)


def run_parameters(values: Mapping[str, Any], duration: float,
                   commands: Sequence[Command] = (), *, robot=None,
                   record_from: float = 0.0,
                   divergence_limit: float | None = None) -> InProcessRun:
    """
    Run the controller of parameter ``values`` on the simulated arm for ``duration`` s.

    ``values``: every controller parameter (:func:`controller_values`); ``robot``: a
    :class:`~puma_sim_bridge.robots.Robot` (:func:`simulated_robot`: any preset, robot YAML
    or URDF), or RobotParams of the AT2 (default: the simulator's defaults, the AT2 with
    3 kg and friction on). The arm starts at rest at the robot's initial position (the AT2:
    zero), braked, and reports its holding torque, which seeds the TDE
    (``initial_effort``); then the reference (``reference``: ``hold`` with ``commands``,
    or ``paper_protocol``) is followed as the node follows it. ``divergence_limit`` (rad):
    the run stops once |q_d - q_true| exceeds it on a joint (``stopped`` says so).

    Raises ValueError for values the node would refuse, or commands with the protocol;
    TrajectoryError if a command is refused, as the node would log it.
    """
    from tde_fuzzy_controller.ros.parameters import build_settings
    settings = build_settings(values)
    if settings.baseline is not None:
        raise ValueError(f'law {settings.config.law}: a baseline; only the TDE laws run '
                         'in process')
    if settings.reference != 'hold' and commands:
        raise ValueError(f'reference {settings.reference} takes no trajectory commands')
    return _run(settings.setup, duration, commands, robot=robot,
                period_ns=round(settings.period * NS), limits=settings.trajectory_limits,
                protocol=settings.reference == 'paper_protocol', record_from=record_from,
                divergence_limit=divergence_limit,
                seed=settings.initial_effort == 'joint_state',
                supervision=settings.supervision)


def run_in_process(law: str, duration: float, commands: Sequence[Command] = (), *,
                   payload: float = 3.0, kp: Sequence[float] | None = None,
                   rest: RestConfig | None = None, record_from: float = 0.0) -> InProcessRun:
    """
    Run ``law`` for ``duration`` s from rest at zero, the reference holding until commanded.

    ``kp`` overrides the gains, ``rest`` the quiet hold (default: on). Raises
    TrajectoryError if a command is refused, as the node would log it.
    """
    from puma_sim_bridge.model import RobotParams
    config = ControllerConfig(law=law) if kp is None else ControllerConfig(law=law, kp=tuple(kp))
    n = config.n
    limits = TrajectoryLimits(config.joints, (-3.0,) * n, (3.0,) * n, (6.0,) * n)
    return _run(LawSetup(config, rest=rest or RestConfig()), duration, commands,
                robot=RobotParams(payload_mass=payload), period_ns=PERIOD_NS, limits=limits,
                protocol=False, record_from=record_from)


def _run(setup: LawSetup, duration: float, commands: Sequence[Command], *, robot,
         period_ns: int, limits: TrajectoryLimits, protocol: bool, record_from: float,
         divergence_limit: float | None = None, seed: bool = True,
         supervision=None) -> InProcessRun:
    """Step the model and the core as the two nodes do in lockstep; see run_parameters."""
    from puma_sim_bridge.model import PumaModel, RobotParams
    if robot is None or isinstance(robot, RobotParams):
        params = robot or RobotParams()
        model, q0 = PumaModel(params), None
    else:   # a Robot: its URDF and joints, from its initial position, as the node starts it
        params = robot.params()
        model, q0 = robot.model(params), robot.values['initial_positions']
    n_sub = round(period_ns * 1e-9 / params.substep)
    if n_sub < 1 or abs(n_sub * params.substep - period_ns * 1e-9) > 1e-12:
        model.close()
        raise ValueError(f'substep {params.substep} s does not divide the control period '
                         f'{period_ns * 1e-9} s')
    config = setup.config
    if list(model.joint_names) != list(config.joints):
        # The node maps a JointState by name; this loop hands the model's order on as it is.
        model.close()
        raise ValueError(f'the controller\'s joints {", ".join(config.joints)} are not the '
                         f'robot\'s {", ".join(model.joint_names)} (in its order)')
    core = TdeController(setup)
    n = config.n
    dt = seconds(period_ns)   # the interval the node's supervisor computes from the stamps
    q_d, dq_d, ddq_d = np.zeros(n), np.zeros(n), np.zeros(n)
    pending = sorted(commands, key=lambda c: c.at_ns)
    steps = int(round(duration * NS / period_ns)) + 1
    first = min(steps, max(0, math.ceil(record_from * NS / period_ns - 1e-9)))
    rows = steps - first
    rec = {'t': np.zeros(rows), 'qd': np.zeros((rows, n)), 'q': np.zeros((rows, n)),
           'tau': np.zeros((rows, n)), 'e': np.zeros((rows, n)), 's': np.zeros((rows, n)),
           'stab': np.zeros(rows)}
    saturated = 0
    stopped = ''
    m_bar = tuple(config.m_bar)
    # The node's input check of a position jump (its supervision would hold the torque).
    jump = None if supervision is None else (
        np.asarray(supervision.max_joint_velocity) * dt + supervision.tol2)
    count = 0
    with model:
        model.reset(q0)
        q = model.measured_position()
        # The braked arm reports its holding torque, the node seeds tau(t-L) with it (within
        # the limits) and takes the reported velocity (zero) as the history's.
        tau0 = np.clip(model.bias_torque(), setup.neg_limits, setup.limits) if seed else None
        core.reset(q, tau0, np.zeros(n), dt)
        profile = QuinticProfile(config.trajectory, q, 0) if protocol else None
        reference = None if protocol else JointTrajectory.hold(0, q)
        q_prev = q
        for k in range(steps):
            now = k * period_ns
            q = model.measured_position()
            if jump is not None and k and not (np.abs(q - q_prev) <= jump).all():
                stopped = f'position jump at {now / NS:.3f} s beyond the input supervision'
                break
            q_prev = q
            if profile is not None:
                profile.sample_ns(now, q_d, dq_d, ddq_d)
            else:
                while pending and pending[0].at_ns <= now:
                    command = pending.pop(0)
                    reference = plan(command.joint_names or config.joints, command.points,
                                     command.start_ns, now, q_d, dq_d, ddq_d, limits,
                                     previous=reference)
                reference.sample(now, q_d, dq_d, ddq_d)
            tau = core.step(q, dt, q_d, dq_d, ddq_d)
            if not np.isfinite(tau).all():
                stopped = f'non-finite torque at {now / NS:.3f} s'
                break
            saturated += int(core.saturated.any())
            q_true = model.true_position()
            if k >= first:
                i = k - first
                rec['t'][i] = now * 1e-9
                rec['qd'][i] = q_d
                rec['q'][i] = q_true
                rec['tau'][i] = tau
                rec['e'][i] = core.e
                rec['s'][i] = core.s
                rec['stab'][i] = model.stability_measure(m_bar)
                count = i + 1
            if divergence_limit is not None and \
                    np.abs(q_d - q_true).max() > divergence_limit:
                stopped = (f'diverged at {now / NS:.3f} s: |q_d - q| > {divergence_limit:g} '
                           'rad')
                break
            model.advance(tau, n_sub)
    return InProcessRun(t=rec['t'][:count], position_desired=rec['qd'][:count],
                        position_true=rec['q'][:count], effort=rec['tau'][:count],
                        saturated_steps=saturated, position_error=rec['e'][:count],
                        sliding_variable=rec['s'][:count],
                        stability_measure=rec['stab'][:count], stopped=stopped)


@dataclass
class ProtocolRun:
    """One run of the paper's protocol in process: every control step, rows as in a bag."""

    t: np.ndarray             # s, the step's stamp
    q_d: np.ndarray           # rad, the reference
    q: np.ndarray             # rad, measured (what the controller saw)
    q_true: np.ndarray        # rad, the links' true position
    dq_sensed: np.ndarray     # rad/s, the true velocity of the encoder's coordinate
    effort: np.ndarray        # N m, the command (clipped)
    s: np.ndarray             # rad/s, the sliding variable
    injection: np.ndarray     # N m
    compensator: np.ndarray   # N m
    saturated_steps: int


def run_protocol(law: str, params: RobotParams | None = None, *, duration: float = 20.0,
                 config: ControllerConfig | None = None) -> ProtocolRun:
    """
    Run a TDE law (tdc, tde_ivf, tde_tsm, tde_fuzzy) through the paper's protocol.

    What the experiment runs over DDS, in one loop: the simulator's model with ``params``
    (:class:`puma_sim_bridge.model.RobotParams`, default the AT2's), 4 substeps per 2 ms
    period, and the controller as its node steps it for ``reference: paper_protocol``:
    activated on the first state (the arm braked, its holding torque as the seed, at rest),
    the paper's law at rest (``rest.quiet`` false, as the harness sets), the torque clipped.
    ``config`` replaces the controller's parameters (default the paper's).
    """
    from puma_sim_bridge.model import PumaModel, RobotParams
    config = ControllerConfig(law=law) if config is None else config
    core = TdeController(LawSetup(config, rest=RestConfig(quiet=False)))
    n = config.n
    period = PERIOD_NS * 1e-9
    lower, upper = -np.array(config.effort_limits), np.array(config.effort_limits)
    steps = int(round(duration * 1e9 / PERIOD_NS)) + 1
    rows = {name: np.empty((steps, n)) for name in (
        'q_d', 'q', 'q_true', 'dq', 'tau', 's', 'inj', 'comp')}
    q_d, dq_d, ddq_d = np.zeros(n), np.zeros(n), np.zeros(n)
    saturated = 0
    with PumaModel(params or RobotParams()) as model:
        motor = model.params.compliant and model.params.encoder_side == 'motor'
        q0 = model.measured_position()
        # As the node: clipped reported effort (the brake's holding torque), at rest.
        core.reset(q0, np.clip(model.bias_torque(), lower, upper), np.zeros(n), period)
        profile = QuinticProfile(config.trajectory, q0, 0)
        for k in range(steps):
            q = model.measured_position()
            profile.sample_ns(k * PERIOD_NS, q_d, dq_d, ddq_d)
            # dt from integer ns, as the supervisor computes it (the period at activation).
            tau = np.clip(core.step(q, period if k == 0 else PERIOD_NS / 1e9, q_d, dq_d,
                                    ddq_d), lower, upper)
            saturated += int(core.saturated.any())
            rows['q_d'][k] = q_d
            rows['q'][k] = q
            rows['q_true'][k] = model.true_position()
            rows['dq'][k] = model.motor_velocity() if motor else model.true_velocity()
            rows['tau'][k] = tau
            rows['s'][k] = core.s
            rows['inj'][k] = core.injection
            rows['comp'][k] = core.compensator
            model.advance(tau, 4)
    return ProtocolRun(t=np.arange(steps) * period, q_d=rows['q_d'], q=rows['q'],
                       q_true=rows['q_true'], dq_sensed=rows['dq'], effort=rows['tau'],
                       s=rows['s'], injection=rows['inj'], compensator=rows['comp'],
                       saturated_steps=saturated)
