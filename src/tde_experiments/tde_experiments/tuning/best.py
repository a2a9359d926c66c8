"""
best.yaml: the best trial as a params file of the controller (and the simulator's scenario).

The ``tde_fuzzy_controller`` section holds the law, every parameter a search can set (M-bar,
K, KP, KD, gamma per joint and ``fis.input_scale``, whether tuned or not) and the base
parameters the search ran with that differ from what ``demo`` runs by default (a
``--params`` file's); none of them read-only, so that ``ros2 param load
/tde_fuzzy_controller best.yaml`` takes the whole section into a running controller, and
``--params-file best.yaml`` starts one with it. The ``puma_sim`` section is the scenario
(payload, friction, and M-bar for the ground truth's ||I - M^-1 Mbar||); ``demo --params
best.yaml`` reads both and reruns the trial over ROS.
"""

from __future__ import annotations

from typing import Any, Mapping

from tde_experiments.in_process import CONTROLLER_NODE, controller_values, simulator_values
from tde_experiments.params_file import write_params_file
from tde_experiments.tuning.runner import Job, PARAMETER_COLUMNS, SCALAR_COLUMNS
from tde_experiments.tuning.scenario import robot_preset

__all__ = ['SIMULATOR_NODE', 'best_sections', 'write_best']

SIMULATOR_NODE = 'puma_sim'


def _writable(name: str) -> bool:
    from tde_fuzzy_controller.ros.parameters import SCHEMA
    spec = SCHEMA.spec(name)
    return spec is not None and not spec.read_only


def best_sections(job: Job, row: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Return ``{node: {dotted.name: value}}`` of the best trial ``row``."""
    scenario = job.scenario
    preset = robot_preset(scenario.robot)
    # What demo runs when given nothing: the preset, the protocol, the paper's law at rest.
    demo_default = controller_values({**preset.controller, 'reference': 'paper_protocol',
                                      'rest.quiet': False})
    values = dict(scenario.controller, **job.parameters(int(row['trial'])))
    controller: dict[str, Any] = {'law': scenario.law}
    for name in (*PARAMETER_COLUMNS, *SCALAR_COLUMNS):
        value = values[name]
        controller[name] = [float(v) for v in value] if isinstance(value, (list, tuple)) \
            else float(value)
    for name, value in scenario.controller.items():
        if name not in controller and _writable(name) and demo_default.get(name) != value:
            controller[name] = value
    sim_default = simulator_values(preset.simulator)
    simulator = {'payload_mass': float(scenario.simulator['payload_mass']),
                 'friction_enabled': bool(scenario.simulator['friction_enabled'])}
    if scenario.robot != 'at2':   # demo --params takes the robot from here
        simulator['robot'] = scenario.robot
    simulator.update({k: v for k, v in scenario.simulator.items()
                      if k not in simulator and sim_default.get(k) != v})
    simulator['m_bar'] = controller['m_bar']
    return {CONTROLLER_NODE: controller, SIMULATOR_NODE: simulator}


def write_best(path: str, job: Job, row: Mapping[str, Any], trials: int) -> None:
    """Write best.yaml for ``row``, with a header saying what it is and how to use it."""
    s = job.scenario
    joints = s.joints
    ref = 'a trajectory file' if s.commands else s.controller['reference']

    def per_joint(metric: str, fmt: str) -> str:
        return ' / '.join(format(row[f'{metric}.{j}'], fmt) for j in joints)

    header = '\n'.join([
        f'tune: the best of {trials} trials: trial {row["trial"]}, {job.objective.name} = '
        f'{row["objective"]:.6g}',
        f'law {s.law} on {s.robot}, reference {ref}, {s.duration:g} s, payload '
        f'{s.simulator["payload_mass"]:g} kg, friction '
        f'{"on" if s.simulator["friction_enabled"] else "off"}'
        + (', rest.quiet false (the paper\'s law at rest)'
           if not s.controller['rest.quiet'] else ''),
        f'joints {" / ".join(joints)}: RMS error {per_joint("rms_error_deg", ".5f")} deg, '
        f'max error {per_joint("max_error_deg", ".5f")} deg,',
        f'  torque TV {per_joint("effort_tv", ".0f")} N m, max ||I - M^-1 Mbar|| '
        f'{row["stability_max"]:.3f}, saturated steps {row["saturated_steps"]}',
        'Into a running controller: ros2 param load /tde_fuzzy_controller best.yaml',
        'Over ROS, the same run (protocol only): ros2 run tde_experiments demo --params '
        'best.yaml --json F',
    ])
    write_params_file(path, best_sections(job, row), header)
