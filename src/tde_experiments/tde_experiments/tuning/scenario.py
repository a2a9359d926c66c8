"""
What every trial of a search runs: the robot, the law, the base parameters, the reference.

A :class:`Scenario` holds every controller and simulator parameter value of the base (the
robot preset's, a ``--params`` file's, ``--sim`` overrides), the duration and the reference:
the paper's protocol (``reference: paper_protocol`` with the paper's law at rest,
``rest.quiet: false``, as the experiment harness runs it), or one trajectory from a file
(``reference: hold``). It is plain data, sent to the workers as it is.

Robots are the simulator's presets by name (:data:`ROBOTS`: ``at2``, ``kuka_iiwa``,
``panda``): a preset gives the simulator's parameters (its robot YAML's values) and the
controller's per-robot ones (config/robots/<preset>.yaml: joints, M-bar, gains, limits),
as ``demo --robot`` and the launch file's ``robot:=`` layer them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import yaml

from tde_experiments.in_process import (Command, controller_values, run_parameters,
                                        simulated_robot, simulator_values)
from tde_experiments.tuning.errors import TuneError
from tde_fuzzy_controller.core.config import LAWS
from tde_fuzzy_controller.core.joint_trajectory import NS, TrajectoryPoint

__all__ = ['ROBOTS', 'RobotPreset', 'Scenario', 'make_scenario', 'read_trajectory',
           'robot_preset']


@dataclass(frozen=True)
class RobotPreset:
    """A robot by name: its simulator parameters and the controller's per-robot ones."""

    name: str
    simulator: Mapping[str, Any] = field(default_factory=dict)
    controller: Mapping[str, Any] = field(default_factory=dict)


def _preset(name: str) -> RobotPreset:
    """Return a simulator preset with the controller's values for it (RobotError, ValueError)."""
    from puma_sim_bridge.robots import robot_defaults
    if name == 'at2':   # the simulator's and the controller's defaults are the AT2's
        return RobotPreset('at2')
    from tde_experiments.harness import controller_param_files
    from tde_experiments.params_file import read_params_file
    controller: dict[str, Any] = {}
    for path in controller_param_files(name)[1:]:
        controller.update(read_params_file(path))
    return RobotPreset(name, {'robot': name, **robot_defaults(name)}, controller)


#: Robot presets ``--robot`` accepts: the simulator's (puma_sim_bridge.robots.PRESETS).
ROBOTS: tuple[str, ...] = ('at2', 'kuka_iiwa', 'panda')


def robot_preset(name: str) -> RobotPreset:
    """Return the preset ``name`` (TuneError for an unknown one)."""
    if name not in ROBOTS:
        raise TuneError(f'unknown robot {name!r}: choose from {", ".join(ROBOTS)}')
    try:
        return _preset(name)
    except (OSError, ValueError) as err:
        raise TuneError(f'robot {name}: {err}') from None


@dataclass(frozen=True)
class Scenario:
    """
    What one trial runs, less the parameters the search sets.

    ``controller`` and ``simulator`` hold every parameter value; ``commands`` is the
    trajectory of a trajectory file (empty: the controller's ``reference``).
    """

    law: str
    robot: str
    controller: Mapping[str, Any]
    simulator: Mapping[str, Any]
    duration: float
    commands: Sequence[Command] = ()
    divergence_limit: float = 0.05

    @property
    def joints(self) -> list[str]:
        """Return the controller's joint names."""
        return list(self.controller['joints'])

    def run(self, overrides: Mapping[str, Any]):
        """Run the scenario with ``overrides`` on the base controller parameters."""
        values = dict(self.controller, **overrides)
        return run_parameters(values, self.duration, self.commands,
                              robot=simulated_robot(self.simulator),
                              divergence_limit=self.divergence_limit)


def read_trajectory(path: str, joints: Sequence[str]) -> tuple[Command, float]:
    """
    Return the command of a trajectory file and the time its last point is reached, s.

    The file (YAML)::

        joints: [waist, shoulder, elbow]   # optional, default the controller's, any order
        start: 0.5                         # s, when it is sent (default 0)
        points:                            # time_from_start in s; velocities and
          - {positions: [0.5, 0.8, -0.2], time_from_start: 3.0}   # accelerations optional
          - {positions: [0.0, 0.0, 0.0], time_from_start: 6.0}
    """
    try:
        with open(path) as f:
            tree = yaml.safe_load(f)
    except OSError as err:
        raise TuneError(f'--trajectory {path}: {err.strerror or err}') from None
    except yaml.YAMLError as err:
        raise TuneError(f'--trajectory {path}: not YAML: {err}') from None
    if not isinstance(tree, dict) or not isinstance(tree.get('points'), list) or \
            not tree['points']:
        raise TuneError(f'--trajectory {path}: expected a mapping with a non-empty list '
                        '"points"')
    names = tree.get('joints', list(joints))
    start = tree.get('start', 0.0)
    if isinstance(start, bool) or not isinstance(start, (int, float)) or start < 0:
        raise TuneError(f'--trajectory {path}: start must be a number >= 0 s, got {start!r}')
    points = []
    for i, p in enumerate(tree['points']):
        if not isinstance(p, dict) or 'positions' not in p or 'time_from_start' not in p:
            raise TuneError(f'--trajectory {path}: points[{i}] needs positions and '
                            'time_from_start')
        t = p['time_from_start']
        if isinstance(t, bool) or not isinstance(t, (int, float)):
            raise TuneError(f'--trajectory {path}: points[{i}].time_from_start must be a '
                            'number of s')
        points.append(TrajectoryPoint(positions=list(p['positions']),
                                      time_from_start_ns=round(t * NS),
                                      velocities=list(p.get('velocities', ())),
                                      accelerations=list(p.get('accelerations', ()))))
    command = Command(at_ns=round(start * NS), points=points, joint_names=list(names))
    return command, start + points[-1].time_from_start_ns / NS


def make_scenario(law: str, robot: str = 'at2', *, params: Mapping[str, Any] | None = None,
                  sim: Mapping[str, Any] | None = None, duration: float | None = None,
                  trajectory: str | None = None,
                  divergence_limit: float = 0.05) -> Scenario:
    """
    Return the scenario of the command line, checked: TuneError says what is wrong.

    ``params``: controller parameters (a ``--params`` file's) on the preset's; ``sim``:
    simulator parameters; ``duration`` (s): default the protocol's (20 s) or the
    trajectory's end plus 1 s.
    """
    if law not in LAWS:
        raise TuneError(f'unknown law {law!r}: choose from {", ".join(LAWS)} (the baselines '
                        'pid and ctc are not tuned)')
    preset = robot_preset(robot)
    overrides = dict(preset.controller)
    overrides.update(params or {})
    overrides['law'] = law
    if trajectory is None:
        # The paper's protocol keeps the paper's law at rest, as the experiment harness
        # (and so demo) runs it.
        overrides.setdefault('reference', 'paper_protocol')
        if overrides['reference'] == 'paper_protocol':
            overrides.setdefault('rest.quiet', False)
    else:
        overrides['reference'] = 'hold'
    controller = controller_values(overrides)
    try:
        from tde_fuzzy_controller.ros.parameters import build_settings, SCHEMA
        SCHEMA.validate(controller)   # strict: an unknown name is refused too
        settings = build_settings(controller)
    except (ValueError, TypeError) as err:
        raise TuneError(f'controller parameters: {err}') from None
    try:
        simulator = simulator_values({**preset.simulator, **(sim or {})})
        simulated_robot(simulator).params()
    except ValueError as err:
        raise TuneError(f'simulator parameters: {err}') from None
    commands: tuple[Command, ...] = ()
    end = settings.config.trajectory.duration
    if trajectory is not None:
        command, end = read_trajectory(trajectory, settings.config.joints)
        commands = (command,)
        end += 1.0
    if duration is None:
        duration = end
    if not duration > 0:
        raise TuneError(f'--duration must be > 0 s, got {duration!r}')
    if not divergence_limit > 0:
        raise TuneError(f'--divergence-limit must be > 0 rad, got {divergence_limit!r}')
    scenario = Scenario(law, robot, controller, simulator, float(duration), commands,
                        float(divergence_limit))
    if commands:
        _check_plan(scenario)
    return scenario


def _check_plan(scenario: Scenario) -> None:
    """Refuse a trajectory the controller would refuse, before any trial runs."""
    from tde_fuzzy_controller.core.joint_trajectory import TrajectoryError
    try:
        Scenario(scenario.law, scenario.robot, scenario.controller, scenario.simulator,
                 scenario.commands[0].at_ns / NS + 0.004, scenario.commands).run({})
    except (TrajectoryError, ValueError) as err:
        raise TuneError(f'--trajectory: refused by the controller: {err}') from None
