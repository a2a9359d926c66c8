"""
Run the simulator and the controller as separate processes and collect the run.

Used by the ``demo`` executable, the system tests and the benchmarks. The two nodes are
started from their installed console scripts (the same ones ``ros2 run`` starts), isolated on
their own ``ROS_DOMAIN_ID`` with localhost-only discovery, and this process listens to
/tde_fuzzy_controller/state and /puma_sim/ground_truth until the simulated time reaches the
requested duration.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
import signal
import subprocess
import tempfile
import time
from typing import Mapping

import numpy as np

__all__ = ['RunResult', 'run_closed_loop', 'format_value']


def format_value(value) -> str:
    """Format a parameter value for ``--ros-args -p name:=value``."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ','.join(format_value(v) for v in value) + ']'
    if isinstance(value, float):
        return repr(value)
    return str(value)


@dataclass
class RunResult:
    """What one closed-loop run produced (arrays: one row per control step)."""

    law: str
    joint_names: list[str]
    t: np.ndarray                    # s, stamp of each step
    position_desired: np.ndarray     # rad
    position_error: np.ndarray       # rad, measured (quantized) e
    sliding_variable: np.ndarray
    effort: np.ndarray               # N m
    compute_time: np.ndarray         # s per step
    true_error: np.ndarray           # rad, q_d - true q (ground truth at the same stamp)
    stability_measure: np.ndarray    # ||I - M^-1 Mbar|| at each step
    wall_time: float                 # s from the first to the last step
    startup_time: float              # s from starting the processes to the first step
    logs: dict[str, str] = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Return the simulated time covered, s."""
        return float(self.t[-1] - self.t[0]) if len(self.t) > 1 else 0.0

    @property
    def real_time_factor(self) -> float:
        """Return simulated seconds per wall second."""
        return self.duration / self.wall_time if self.wall_time > 0 else float('nan')

    def rms_error_deg(self) -> np.ndarray:
        """Per-joint RMS of the measured tracking error, deg."""
        return np.degrees(np.sqrt(np.mean(self.position_error ** 2, axis=0)))

    def max_error_deg(self) -> np.ndarray:
        """Per-joint max |tracking error|, deg."""
        return np.degrees(np.max(np.abs(self.position_error), axis=0))


def _executable(package: str, name: str) -> list[str]:
    from ament_index_python.packages import get_package_prefix
    path = os.path.join(get_package_prefix(package), 'lib', package, name)
    if not os.path.exists(path):
        raise FileNotFoundError(f'{path} not found: build the workspace (colcon build) and '
                                'source install/setup.bash')
    return [path]


def _ros_args(params_file: str | None, overrides: Mapping[str, object]) -> list[str]:
    args = ['--ros-args', '--log-level', 'info']
    if params_file:
        args += ['--params-file', params_file]
    for name, value in overrides.items():
        args += ['-p', f'{name}:={format_value(value)}']
    return args


def _share_file(package: str, *parts: str) -> str:
    from ament_index_python.packages import get_package_share_directory
    return os.path.join(get_package_share_directory(package), *parts)


def run_closed_loop(law: str = 'tdc', duration: float = 20.0, *,
                    sim_params: Mapping[str, object] | None = None,
                    controller_params: Mapping[str, object] | None = None,
                    domain_id: int | None = None, wall_timeout: float = 600.0,
                    log_dir: str | None = None) -> RunResult:
    """
    Run simulator and controller in lockstep for ``duration`` s of simulated time.

    ``sim_params`` and ``controller_params`` override the installed config YAMLs. Raises
    RuntimeError (with both processes' logs) when a process dies or the run does not reach
    ``duration`` within ``wall_timeout`` s.
    """
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_srvs.srv import Trigger
    from tde_msgs.msg import ControllerState, GroundTruth

    if domain_id is None:  # a domain of its own (ROS uses 0..101 on Linux; 0 is the default)
        domain_id = 1 + os.getpid() % 100
    log_dir = log_dir or tempfile.mkdtemp(prefix='tde_run_')
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_LOG_DIR=log_dir,
               PYTHONUNBUFFERED='1')
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    # The simulator waits for our start call, so that this monitor sees state 0.
    sim_overrides = {'mode': 'lockstep', 'autostart': False, **(sim_params or {})}
    ctrl_overrides = {'law': law, **(controller_params or {})}
    commands = {
        'sim': _executable('puma_sim_bridge', 'sim') + _ros_args(
            _share_file('puma_sim_bridge', 'config', 'simulator.yaml'), sim_overrides),
        'controller': _executable('tde_fuzzy_controller', 'controller') + _ros_args(
            _share_file('tde_fuzzy_controller', 'config', 'controller.yaml'), ctrl_overrides),
    }
    n_max = int(duration * 500.0 * 1.1) + 1000
    n_joints = 3
    rows = {'t': np.zeros(n_max), 'qd': np.zeros((n_max, n_joints)),
            'e': np.zeros((n_max, n_joints)), 's': np.zeros((n_max, n_joints)),
            'tau': np.zeros((n_max, n_joints)), 'ct': np.zeros(n_max)}
    truth: dict[int, tuple] = {}
    count = [0]
    names: list[str] = []
    first_wall = [0.0]
    last_wall = [0.0]

    def on_state(msg: ControllerState) -> None:
        if msg.status != ControllerState.STATUS_RUNNING or count[0] >= n_max:
            return
        i = count[0]
        if i == 0:
            first_wall[0] = time.monotonic()
            names.extend(msg.joint_names)
        last_wall[0] = time.monotonic()
        rows['t'][i] = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        rows['qd'][i] = msg.position_desired
        rows['e'][i] = msg.position_error
        rows['s'][i] = msg.sliding_variable
        rows['tau'][i] = msg.effort
        rows['ct'][i] = msg.compute_time
        count[0] = i + 1

    def on_truth(msg: GroundTruth) -> None:
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        truth[ns] = (tuple(msg.position), msg.stability_measure)

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = rclpy.create_node('closed_loop_monitor', context=context)
    qos = QoSProfile(depth=2000, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    subs = [node.create_subscription(ControllerState, '/tde_fuzzy_controller/state', on_state,
                                     qos),
            node.create_subscription(GroundTruth, '/puma_sim/ground_truth', on_truth, qos)]
    start = node.create_client(Trigger, '/puma_sim/start')
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    started = time.monotonic()
    logs = {name: open(os.path.join(log_dir, f'{name}.log'), 'w+') for name in commands}
    procs = {name: subprocess.Popen(cmd, env=env, stdout=logs[name], stderr=subprocess.STDOUT)
             for name, cmd in commands.items()}
    failure = None
    start_sent = False
    try:
        while True:
            if not start_sent:
                # Start once both nodes are up and this monitor is matched with them.
                if all(s.get_publisher_count() > 0 for s in subs) and start.service_is_ready():
                    start.call_async(Trigger.Request())
                    start_sent = True
            executor.spin_once(timeout_sec=0.1)
            if count[0] and rows['t'][count[0] - 1] - rows['t'][0] >= duration - 1e-9:
                break
            dead = [n for n, p in procs.items() if p.poll() is not None]
            if dead:
                failure = f'{", ".join(dead)} exited early'
                break
            if time.monotonic() - started > wall_timeout:
                failure = f'run did not reach {duration} s of sim time in {wall_timeout} s'
                break
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in procs.values():
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
    texts = {}
    for name, f in logs.items():
        f.seek(0)
        texts[name] = f.read()
        f.close()
    if failure:
        raise RuntimeError(failure + ''.join(
            f'\n--- {name} log ---\n{text[-4000:]}' for name, text in texts.items()))
    n = count[0]
    t = rows['t'][:n]
    true_err = np.full((n, n_joints), np.nan)
    stab = np.full(n, np.nan)
    for i in range(n):
        ns = int(round(t[i] * 1e9))
        if ns in truth:
            q_true, stab[i] = truth[ns]
            true_err[i] = rows['qd'][i] - np.asarray(q_true)
    return RunResult(law=law, joint_names=names, t=t, position_desired=rows['qd'][:n],
                     position_error=rows['e'][:n], sliding_variable=rows['s'][:n],
                     effort=rows['tau'][:n], compute_time=rows['ct'][:n],
                     true_error=true_err, stability_measure=stab,
                     wall_time=last_wall[0] - first_wall[0],
                     startup_time=first_wall[0] - started, logs=texts)
